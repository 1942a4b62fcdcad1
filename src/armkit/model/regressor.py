r"""Linear parametrizations :math:`u = Y(q, \dot q, \ddot q)\,\theta` and their base parameters.

A :class:`ParameterColumns` is the torque written as regressor times parameters: the
dynamic coefficients :math:`a_i` of :mod:`armkit.model.coefficients` (:func:`from_coefficients`),
friction coefficients (:func:`friction_columns`) or any torque term linear in its own
parameters (:func:`linear_columns`, the hook through which drive-train and friction terms
of a model join the regressor); :func:`joined` puts them side by side.

:func:`base_parameters` finds, *symbolically*, the linear relations between the columns
of :math:`Y` as functions of the state and regroups the parameters into base
(identifiable) combinations :math:`\beta = a_B + K a_D` with :math:`Y_D = Y_B K`, so that
:math:`u = Y_B(q, \dot q, \ddot q)\,\beta` with :math:`Y_B` of full column rank
(Gautier & Khalil 1990; Siciliano et al., Sec. 7.2.3; De Luca's Robotics 2 slides,
"Identification"). Each entry is rewritten in :math:`s_i = \sin q_i`, :math:`c_i = \cos q_i`
with :math:`s_i^2 \to 1 - c_i^2`, after which the monomials in
:math:`s_i, c_i, \dot q, \ddot q` (and prismatic joint variables) are linearly independent
functions; the relations are the null space of the exact coefficient matrix.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Sequence

import sympy as sp

from armkit.model.coefficients import DynamicCoefficients
from armkit.model.robot import Robot
from armkit.symbolic.types import IM

Method = Literal["symbolic", "numeric"]


@dataclass(frozen=True, eq=False)
class ParameterColumns:
    r"""A torque written as :math:`u = Y\,\theta`: parameters and their regressor columns.

    Attributes
    ----------
    symbols : tuple of sympy.Symbol, length p
        The parameters :math:`\theta` (``a1 .. ap``, ``Fv1``, ...).
    definitions : tuple of sympy.Expr, length p
        Each parameter in terms of the model's physical parameters (a friction
        coefficient is its own definition).
    regressor : ImmutableMatrix, shape (n, p)
        :math:`Y(q, \dot q, \ddot q)`.
    """

    symbols: tuple[sp.Symbol, ...]
    definitions: tuple[sp.Expr, ...]
    regressor: IM

    @property
    def count(self) -> int:
        """Number of parameters p."""
        return len(self.symbols)


def from_coefficients(coefficients: DynamicCoefficients) -> ParameterColumns:
    """Return the dynamic coefficients :math:`a_i` and the regressor of :math:`u = Y a`."""
    return ParameterColumns(coefficients.symbols, coefficients.definitions,
                            coefficients.regressor)


def linear_columns(torque: sp.MatrixBase, parameters: Sequence[sp.Symbol],
                   definitions: Sequence[sp.Expr] | None = None) -> ParameterColumns:
    r"""Write a torque term linear in ``parameters`` as regressor columns.

    The hook for terms beside :math:`M\ddot q + c + g`: a model's friction or drive-train
    torque (``F_v \dot q + F_s \operatorname{sign}\dot q``) with its coefficients as symbols.

    Raises
    ------
    ValueError
        When ``torque`` is not linear (without offset) in ``parameters``.

    Examples
    --------
    >>> Fv1, dq1 = sp.symbols("Fv1 dq1")
    >>> linear_columns(sp.Matrix([Fv1 * dq1]), [Fv1]).regressor
    Matrix([[dq1]])
    """
    torque = sp.Matrix(torque)
    Y = sp.Matrix(torque.rows, len(parameters),
                  lambda i, j: sp.expand(sp.diff(torque[i], parameters[j])))
    rest = sp.expand(torque - Y * sp.Matrix(parameters))
    if Y.free_symbols & set(parameters) or any(e != 0 for e in rest):
        raise ValueError("the torque term must be linear in its parameters, without offset")
    defs = tuple(parameters) if definitions is None else tuple(definitions)
    return ParameterColumns(tuple(parameters), defs, IM(Y))


def friction_symbols(n: int, prefix: str) -> tuple[sp.Symbol, ...]:
    """``(Fv1, ..., Fvn)`` for ``prefix="Fv"`` (real symbols)."""
    return tuple(sp.Symbol(f"{prefix}{i}", real=True) for i in range(1, n + 1))


def friction_columns(robot: Robot, joints: Sequence[int], *, viscous: bool = True,
                     coulomb: bool = False) -> ParameterColumns:
    r"""Return the friction columns :math:`\dot q_i` and :math:`\operatorname{sign}\dot q_i`.

    Parameters
    ----------
    robot : Robot
    joints : sequence of int
        Zero-based indices of the joints with friction.
    viscous, coulomb : bool
        Which terms: :math:`F_{v,i}\dot q_i` and :math:`F_{s,i}\operatorname{sign}\dot q_i`.
    """
    n, dq = robot.n, robot.dq
    fv, fs = friction_symbols(n, "Fv"), friction_symbols(n, "Fs")
    torque = sp.zeros(n, 1)
    symbols: list[sp.Symbol] = []
    for i in joints:
        if viscous:
            torque[i] += fv[i] * dq[i]
            symbols.append(fv[i])
        if coulomb:
            torque[i] += fs[i] * sp.sign(dq[i])
            symbols.append(fs[i])
    return linear_columns(torque, symbols)


def friction_parameters(torque: sp.MatrixBase, robot: Robot) -> ParameterColumns:
    r"""Write a model's joint friction torque as identification parameters and columns.

    The hook between a drive-train model and identification: each joint's entry of
    ``torque`` (e.g. ``0.5*dq1 + 0.2*sign(dq1)``, numbers or symbols) is split into
    :math:`F_{v,i}\dot q_i + F_{s,i}\operatorname{sign}\dot q_i
    + F_{o,i}|\operatorname{sign}\dot q_i|`
    (the last term for asymmetric Coulomb friction); each nonzero coefficient becomes a
    parameter ``Fv_i``, ``Fs_i``, ``Fo_i`` whose definition is the model's value.

    Raises
    ------
    ValueError
        When an entry has another form.

    Examples
    --------
    >>> from armkit.model import planar_chain, PlanarLink
    >>> arm = planar_chain([PlanarLink("R", 1, sp.Rational(1, 2), 1, 0)])
    >>> dq1 = arm.dq[0]
    >>> part = friction_parameters(sp.Matrix([sp.Rational(1, 2) * dq1 + 3 * sp.sign(dq1)]), arm)
    >>> part.symbols, part.definitions, part.regressor
    ((Fv1, Fs1), (1/2, 3), Matrix([[dq1, sign(dq1)]]))
    """
    torque = sp.Matrix(torque)
    n = robot.n
    names = {"Fv": friction_symbols(n, "Fv"), "Fs": friction_symbols(n, "Fs"),
             "Fo": friction_symbols(n, "Fo")}
    symbols: list[sp.Symbol] = []
    definitions: list[sp.Expr] = []
    Y = sp.zeros(n, 0)
    for i, dqi in enumerate(robot.dq):
        entry = sp.expand(torque[i])
        for key, function in (("Fv", dqi), ("Fs", sp.sign(dqi)), ("Fo", sp.Abs(sp.sign(dqi)))):
            value = sp.expand(entry.coeff(function)) if entry.has(function) else sp.Integer(0)
            if key == "Fs" and entry.has(sp.Abs(sp.sign(dqi))):
                value = sp.expand(value.subs(sp.Abs(sp.sign(dqi)), 0))
            if value != 0:
                column = sp.zeros(n, 1)
                column[i] = function
                Y = Y.row_join(column)
                symbols.append(names[key][i])
                definitions.append(value)
        rest = sp.expand(entry - sum((d * Y[i, j] for j, d in enumerate(definitions)
                                      if Y[i, j] != 0), sp.Integer(0)))
        if rest != 0 or any(v.has(*robot.q, *robot.dq, *robot.ddq) for v in definitions):
            raise ValueError(f"the friction of joint {i + 1} must read Fv*dq + Fs*sign(dq) "
                             f"(+ Fo*|sign(dq)|), got {torque[i]}")
    return ParameterColumns(tuple(symbols), tuple(definitions), IM(Y))


def joined(*parts: ParameterColumns) -> ParameterColumns:
    """Return the parametrizations side by side (parameters in order, columns joined)."""
    symbols = tuple(s for p in parts for s in p.symbols)
    if len(set(symbols)) != len(symbols):
        raise ValueError("the parametrizations share a parameter symbol")
    Y = sp.Matrix.hstack(*(sp.Matrix(p.regressor) for p in parts))
    return ParameterColumns(symbols, tuple(d for p in parts for d in p.definitions), IM(Y))


@dataclass(frozen=True, eq=False)
class BaseParameters:
    r"""The base (identifiable) parameters :math:`\beta = a_B + K a_D` of a parametrization.

    Attributes
    ----------
    columns : ParameterColumns
        The full parametrization :math:`u = Y\theta` (p parameters).
    independent : tuple of int
        Indices B of the columns kept (the first independent ones, in order).
    dependent : tuple of int
        Indices D of the other columns.
    K : ImmutableMatrix, shape (r, p - r)
        :math:`Y_D = Y_B K` (exact when ``method == "symbolic"``).
    symbols : tuple of sympy.Symbol, length r
        Names of the base parameters: the coefficient names when every column is
        independent, else ``b1 .. br``.
    combinations : tuple of sympy.Expr
        :math:`\beta_k` in terms of the parameters :math:`\theta`.
    definitions : tuple of sympy.Expr
        :math:`\beta_k` in terms of the physical parameters.
    regressor : ImmutableMatrix, shape (n, r)
        :math:`Y_B`.
    method : {"symbolic", "numeric"}
        How the relations were found: exact null space of the coefficient matrix, or
        (floating-point data, non-polynomial entries) its singular values.
    """

    columns: ParameterColumns
    independent: tuple[int, ...]
    dependent: tuple[int, ...]
    K: IM
    symbols: tuple[sp.Symbol, ...]
    combinations: tuple[sp.Expr, ...]
    definitions: tuple[sp.Expr, ...]
    regressor: IM
    method: Method

    @property
    def rank(self) -> int:
        """Number of base parameters r (the structural rank of Y)."""
        return len(self.independent)

    def relations(self) -> tuple[tuple[int, sp.Expr], ...]:
        r"""Return ``(d, y_d)`` per dependent column, :math:`y_d = \sum_k K_{kd} y_{B_k}`."""
        names = [sp.Symbol(f"y_{{{i + 1}}}") for i in range(self.columns.count)]
        found = []
        for col, d in enumerate(self.dependent):
            combo = sum((self.K[k, col] * names[b] for k, b in enumerate(self.independent)),
                        sp.Integer(0))
            found.append((d, combo))
        return tuple(found)


def _kinematic(robot: Robot) -> tuple[dict[sp.Expr, sp.Symbol], list[sp.Symbol]]:
    """Return the substitutions ``sin q_i -> s_i``, ``cos q_i -> c_i``, ... and the generators."""
    subs: dict[sp.Expr, sp.Symbol] = {}
    gens: list[sp.Symbol] = []
    for i, (qi, dqi) in enumerate(zip(robot.q, robot.dq, strict=True), start=1):
        s, c, sg = sp.symbols(f"_s{i} _c{i} _sg{i}")
        subs[sp.sin(qi)] = s
        subs[sp.cos(qi)] = c
        subs[sp.sign(dqi)] = sg
        subs[sp.Abs(sp.sign(dqi))] = sp.Symbol(f"_ab{i}")
        gens += [s, c, sg, subs[sp.Abs(sp.sign(dqi))]]
        if robot.joint_types[i - 1] != "R":
            gens.append(qi)
    gens += [*robot.dq, *robot.ddq]
    return subs, gens


def _monomials(expr: sp.Expr, subs: dict, gens: list[sp.Symbol],
               squares: dict[sp.Symbol, sp.Symbol]) -> dict[tuple, sp.Expr]:
    """Return ``{monomial: coefficient}`` of ``expr`` with ``s_i^2 -> 1 - c_i^2``."""
    rewritten = sp.expand(sp.expand_trig(sp.expand(expr))).xreplace(subs)
    poly = sp.Poly(rewritten, *gens)
    out = sp.Integer(0)
    for monom, coeff in poly.terms():
        term = coeff
        for gen, power in zip(gens, monom, strict=True):
            if gen in squares and power >= 2:
                term *= gen ** (power % 2) * (1 - squares[gen] ** 2) ** (power // 2)
            else:
                term *= gen ** power
        out += term
    return dict(sp.Poly(sp.expand(out), *gens).terms())


def coefficient_matrix(columns: ParameterColumns, robot: Robot) -> sp.Matrix:
    """Return C with ``Y(x) θ ≡ 0  ⟺  C θ = 0``: one row per (entry, independent monomial).

    Raises
    ------
    sympy.PolynomialError
        When an entry is not a polynomial in ``sin q_i, cos q_i``, the velocities and
        accelerations (and prismatic joint variables).
    """
    subs, gens = _kinematic(robot)
    squares = {subs[sp.sin(qi)]: subs[sp.cos(qi)]
               for qi, kind in zip(robot.q, robot.joint_types, strict=True) if kind == "R"}
    rows: dict[tuple, dict[int, sp.Expr]] = {}
    Y = columns.regressor
    for i in range(Y.rows):
        for j in range(Y.cols):
            for monom, coeff in _monomials(Y[i, j], subs, gens, squares).items():
                rows.setdefault((i, monom), {})[j] = coeff
    keys = sorted(rows, key=str)
    return sp.Matrix(len(keys), Y.cols, lambda r, j: rows[keys[r]].get(j, 0))


def _exact_relations(C: sp.Matrix) -> tuple[list[int], sp.Matrix]:
    """Pivot columns and the reduced rows of ``C`` (exact rational or symbolic arithmetic)."""
    R, pivots = C.rref(simplify=True)
    return list(pivots), R[: len(pivots), :]


def numeric_relations(C: sp.Matrix, rtol: float = 1e-10) -> tuple[list[int], sp.Matrix]:
    """Return the same from floating-point data (greedy rank test, then least squares)."""
    import numpy as np

    A = np.array(C.evalf(), dtype=float)
    scale = max(1.0, float(np.abs(A).max(initial=0.0)))
    kept: list[int] = []
    for j in range(A.shape[1]):
        trial = A[:, kept + [j]]
        sv = np.linalg.svd(trial, compute_uv=False)
        if sv.size and sv.min() > rtol * scale:
            kept.append(j)
    coeffs = np.linalg.lstsq(A[:, kept], A, rcond=None)[0] if kept else np.zeros((0, A.shape[1]))
    exact = sp.Matrix(coeffs.shape[0], coeffs.shape[1],
                      lambda r, c: sp.nsimplify(round(float(coeffs[r, c]), 12), rational=True))
    return kept, exact


def base_parameters(columns: ParameterColumns, robot: Robot) -> BaseParameters:
    r"""Find the base parameters :math:`\beta = \theta_B + K\theta_D` with :math:`u = Y_B\beta`.

    The columns are taken in order; a column that is a combination of earlier ones is
    dependent (so the base parameters keep the lowest-numbered coefficients).

    Examples
    --------
    >>> from armkit.model import planar_chain, PlanarLink, derive_dynamics
    >>> from armkit.model.coefficients import dynamic_coefficients
    >>> l1, d1, d2, m1, m2, I1, I2, g0 = sp.symbols("l1 d1 d2 m1 m2 I1 I2 g0", positive=True)
    >>> arm = planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("R", 1, d2, m2, I2)],
    ...                    gravity=(0, -g0))
    >>> base = base_parameters(from_coefficients(dynamic_coefficients(derive_dynamics(arm))), arm)
    >>> base.rank, base.method, base.symbols[:2]
    (5, 'symbolic', (a1, a2))
    """
    method: Method = "symbolic"
    try:
        C = coefficient_matrix(columns, robot)
        if any(isinstance(a, sp.Float) for a in C.atoms(sp.Number)):
            raise sp.PolynomialError("floating-point coefficients")
        pivots, R = _exact_relations(C)
    except sp.PolynomialError:
        method = "numeric"
        pivots, R = numeric_relations(_sampled_columns(columns, robot))
    p = columns.count
    dependent = [j for j in range(p) if j not in pivots]
    K = sp.Matrix(len(pivots), len(dependent), lambda k, d: R[k, dependent[d]])
    theta = columns.symbols
    combos = tuple(theta[b] + sum((K[k, d] * theta[dd] for d, dd in enumerate(dependent)),
                                  sp.Integer(0)) for k, b in enumerate(pivots))
    values = dict(zip(theta, columns.definitions, strict=True))
    definitions = tuple(sp.factor(sp.expand(c.xreplace(values))) for c in combos)
    names = (tuple(theta[b] for b in pivots) if not dependent else
             tuple(sp.Symbol(f"b{k + 1}", real=True) for k in range(len(pivots))))
    Y = sp.Matrix(columns.regressor)
    return BaseParameters(columns, tuple(pivots), tuple(dependent), IM(K), names, combos,
                          definitions, IM(Y.extract(list(range(Y.rows)), pivots)), method)


def _sampled_columns(columns: ParameterColumns, robot: Robot, samples: int = 40) -> sp.Matrix:
    """Stack ``Y`` at seeded random states (the numeric route for non-polynomial entries)."""
    import numpy as np

    Y = sp.Matrix(columns.regressor).subs(dict(robot.params))
    f = sp.lambdify([robot.q, robot.dq, robot.ddq], Y, modules="numpy")
    rng = np.random.default_rng(0)
    n = robot.n
    blocks = [np.array(f(*rng.uniform(-2.5, 2.5, (3, n))), dtype=float) for _ in range(samples)]
    return sp.Matrix(np.vstack(blocks))
