r"""The identifiable parameters when the kinematics is known.

:func:`armkit.model.regressor.base_parameters` regroups the coefficients :math:`a_i` so that
the columns of :math:`Y_B` are independent functions of the motion. The coefficients are
polynomials in *all* the model's parameters, lengths and :math:`g_0` included, so the base
parameters :math:`\beta` may still be tied by relations whose weights are kinematic: in the
planar 2R, :math:`a_2 = d_2 l_1 m_2` and :math:`a_5 = g_0 m_2 d_2` give
:math:`a_5 = (g_0/l_1)\,a_2`. In identification the kinematic parameters (those in the
frames, the tool and gravity: link lengths, DH offsets, :math:`g_0`) are known, and only the
dynamic ones (masses, centres of mass, inertias, friction) are estimated; then

.. math::

    \beta_D = G^T \beta_K \quad\Rightarrow\quad
    u = Y_B\beta = (Y_{B,K} + Y_{B,D}\,G^T)\,\beta_K = Y_K\,\beta_K,

with :math:`\beta_K` the smallest set of base parameters that spans every torque the robot
can produce (Gautier & Khalil's base parameters of the standard inertial parameters; the
count agrees with Pinocchio's joint-torque regressor). :math:`G` is found exactly: the
coefficient matrix of the :math:`\beta_k` as polynomials in the dynamic parameters, with
entries in the kinematic symbols, reduced to row echelon form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from armkit.model.regressor import BaseParameters, Method, numeric_relations
from armkit.model.robot import Robot
from armkit.model.symbols import as_expr
from armkit.symbolic.types import IM


@dataclass(frozen=True, eq=False)
class Identifiable:
    r"""The base parameters that remain when the kinematic parameters are known.

    Attributes
    ----------
    base : BaseParameters
        The base parameters :math:`\beta` (independent regressor columns).
    known : tuple of sympy.Symbol
        The kinematic parameters taken as known.
    kept, dropped : tuple of int
        Indices into ``base.symbols`` of :math:`\beta_K` and :math:`\beta_D`.
    G : ImmutableMatrix, shape (len(kept), len(dropped))
        :math:`\beta_{D,d} = \sum_k G_{kd}\,\beta_{K,k}` (entries in the kinematic symbols).
    regressor : ImmutableMatrix, shape (n, len(kept))
        :math:`Y_K = Y_{B,K} + Y_{B,D} G^T`.
    method : {"symbolic", "numeric"}
    """

    base: BaseParameters
    known: tuple[sp.Symbol, ...]
    kept: tuple[int, ...]
    dropped: tuple[int, ...]
    G: IM
    regressor: IM
    method: Method

    @property
    def rank(self) -> int:
        """Number of identifiable parameters."""
        return len(self.kept)

    @property
    def symbols(self) -> tuple[sp.Symbol, ...]:
        r"""Names of :math:`\beta_K`."""
        return tuple(self.base.symbols[k] for k in self.kept)

    @property
    def combinations(self) -> tuple[sp.Expr, ...]:
        r""":math:`\beta_K` in terms of the coefficients :math:`\theta`."""
        return tuple(self.base.combinations[k] for k in self.kept)

    @property
    def definitions(self) -> tuple[sp.Expr, ...]:
        r""":math:`\beta_K` in terms of the physical parameters."""
        return tuple(self.base.definitions[k] for k in self.kept)

    def relations(self) -> tuple[tuple[sp.Symbol, sp.Expr], ...]:
        r"""Return ``(β_d, Σ_k G_kd β_k)`` for each dropped base parameter."""
        names = self.symbols
        return tuple((self.base.symbols[d], sum((self.G[k, col] * names[k]
                                                 for k in range(len(names))), sp.Integer(0)))
                     for col, d in enumerate(self.dropped))


def kinematic_symbols(robot: Robot) -> set[sp.Symbol]:
    """Return the parameters of the frames, the tool and gravity (known in identification)."""
    found: set[sp.Symbol] = set(robot.gravity.free_symbols) | set(robot.tip.free_symbols)
    for frame in robot.frames:
        found |= frame.free_symbols
    return found - set(robot.q)


def _unknown_forms(base: BaseParameters, known: set[sp.Symbol]) -> list[sp.Expr]:
    """Each base parameter in the unknown (dynamic) parameters.

    A coefficient whose definition has no unknown symbol (a friction coefficient given as a
    number) stands for itself.
    """
    columns = base.columns
    forms = {}
    for theta, definition in zip(columns.symbols, columns.definitions, strict=True):
        expr = as_expr(definition)
        forms[theta] = expr if expr.free_symbols - known else theta
    return [sp.expand(c.xreplace(forms)) for c in base.combinations]


def _definition_matrix(forms: list[sp.Expr], known: set[sp.Symbol]) -> sp.Matrix:
    unknown = sorted(set().union(*(f.free_symbols for f in forms)) - known, key=str)
    rows: dict[tuple, dict[int, sp.Expr]] = {}
    for j, form in enumerate(forms):
        for monom, coeff in sp.Poly(form, *unknown).terms():
            rows.setdefault(monom, {})[j] = coeff
    keys = sorted(rows, key=str)
    return sp.Matrix(len(keys), len(forms), lambda r, j: rows[keys[r]].get(j, 0))


def identifiable_parameters(base: BaseParameters, robot: Robot) -> Identifiable:
    r"""Drop the base parameters that are kinematic multiples of others (see the module).

    Examples
    --------
    >>> from armkit.model import planar_chain, PlanarLink, derive_dynamics
    >>> from armkit.model.coefficients import dynamic_coefficients
    >>> from armkit.model.regressor import base_parameters, from_coefficients
    >>> l1, d1, d2, m1, m2, I1, I2, g0 = sp.symbols("l1 d1 d2 m1 m2 I1 I2 g0", positive=True)
    >>> arm = planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("R", 1, d2, m2, I2)],
    ...                    gravity=(0, -g0))
    >>> k = dynamic_coefficients(derive_dynamics(arm))
    >>> found = identifiable_parameters(base_parameters(from_coefficients(k), arm), arm)
    >>> found.symbols, found.relations()
    ((a1, a2, a3, a4), ((a5, a2*g0/l1),))
    """
    known = kinematic_symbols(robot)
    D = _definition_matrix(_unknown_forms(base, known), known)
    method: Method = "symbolic"
    values = {s: v for s, v in robot.params.items() if s in known}
    if any(isinstance(a, sp.Float) for a in D.atoms(sp.Number)):
        method = "numeric"
        pivots, R = numeric_relations(D.subs(values))
    else:
        reduced, found = D.rref(simplify=True)
        pivots, R = list(found), reduced[: len(found), :]
        if values and D.shape[0] and _numeric_rank(D.subs(values)) != len(pivots):
            method = "numeric"  # the kinematic values are special: decide in numbers
            pivots, R = numeric_relations(D.subs(values))
    r = base.rank
    dropped = [j for j in range(r) if j not in pivots]
    G = sp.Matrix(len(pivots), len(dropped), lambda k, d: sp.factor(R[k, dropped[d]]))
    YB = sp.Matrix(base.regressor)
    Y = sp.Matrix(YB.rows, len(pivots), lambda i, k: YB[i, pivots[k]] + sum(
        (G[k, d] * YB[i, dd] for d, dd in enumerate(dropped)), sp.Integer(0)))
    return Identifiable(base, tuple(sorted(known, key=str)), tuple(pivots), tuple(dropped),
                        IM(G), IM(Y), method)


def _numeric_rank(matrix: sp.Matrix, rtol: float = 1e-10) -> int:
    A = np.array(matrix.evalf(), dtype=float)
    if A.size == 0:
        return 0
    sv = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(sv > rtol * max(float(sv[0]), 1e-300)))
