r"""The computations of the ``tracking-comparison`` kind: Δu in general and at t*.

With :math:`e = q_d - q` and the same PD gains, the two laws differ by
:math:`\Delta u = u_{FBL} - u_{GLB} = (M - I)(K_D\dot e + K_P e) - S(q, \dot q)\dot e`
(:func:`armkit.control.tracking.fbl_minus_glb`); which one is larger at a joint follows
from :math:`|a| > |b| \iff (a - b)(a + b) > 0`. See ``docs/tracking-control.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.control.parametric import christoffel_factor
from armkit.control.tracking import (
    FeedbackLinearization,
    PadenPanja,
    error_symbols,
    fbl_minus_glb,
    make_law,
)
from armkit.control.trajectory import JointTrajectory
from armkit.kinds.tracking_comparison.inputs import EvaluationPoint, Gains
from armkit.model import Robot
from armkit.model.coefficients import CoefficientsUnavailable, dynamic_coefficients
from armkit.model.equations import EquationsOfMotion
from armkit.numeric.evaluate import NumericDynamics
from armkit.symbolic.budgets import TRACKING_SYMBOLIC_CHECK
from armkit.symbolic.types import IM

Values = Mapping[sp.Symbol, float]


def small_enough(*matrices: sp.MatrixBase) -> bool:
    """Tell whether the matrices are small enough for symbolic checks (TRACKING_SYMBOLIC_CHECK)."""
    return TRACKING_SYMBOLIC_CHECK.allows(sum(sp.count_ops(e) for m in matrices for e in m))


# -------------------------------------------------------------------------------------------
# the model the comparison is written in
# -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LawModel:
    """``M, c, g, S`` in the dynamic coefficients ``a_i`` (else in the link parameters).

    Attributes
    ----------
    M, S : ImmutableMatrix, shape (n, n)
    c, g : ImmutableMatrix, shape (n, 1)
    symbols : tuple of sympy.Symbol
        ``a1 .. ap``; empty when the model is in its link parameters.
    definitions : tuple of sympy.Expr
        ``a_i`` in the link parameters.
    findings : tuple of str
        Why the coefficients are not used, or a warning that ``S q̇`` differs from ``c``.
    """

    M: IM
    c: IM
    g: IM
    S: IM
    symbols: tuple[sp.Symbol, ...]
    definitions: tuple[sp.Expr, ...]
    findings: tuple[str, ...] = ()
    friction: IM | None = None


def law_model(eom: EquationsOfMotion) -> LawModel:
    """Return the model in dynamic coefficients, else in its link parameters."""
    robot = eom.robot
    try:
        k = dynamic_coefficients(eom)
    except CoefficientsUnavailable as exc:
        return LawModel(eom.M, eom.c, eom.g, eom.S, (), (), (
            f"Dynamic coefficients not available ({exc}); the analysis uses the link "
            "parameters directly.",), eom.friction)
    S = christoffel_factor(k.M, robot.q, robot.dq)
    check = (sp.Matrix(S) * sp.Matrix(robot.dq) - sp.Matrix(k.c)).applyfunc(sp.expand)
    warning = (("Warning: S(q, q̇) q̇ rebuilt from M(a) differs from c(a).",)
               if any(e != 0 for e in check) else ())
    return LawModel(k.M, k.c, k.g, S, k.symbols, k.definitions, warning, eom.friction)


def parameter_values(eom: EquationsOfMotion) -> tuple[dict[sp.Symbol, float],
                                                      dict[sp.Symbol, float]]:
    """Return ``(values, coefficient values)``: the numbers the answers are evaluated with.

    ``values`` are the coefficient values when the model has coefficients (those that have
    a value), else the link parameters'.
    """
    params = eom.robot.params
    try:
        k = dynamic_coefficients(eom)
    except CoefficientsUnavailable:
        return dict(params), {}
    coefficients = {s: float(v) for s, v in k.values(params).items()}
    return coefficients, coefficients


def exact_gains(gains: Gains) -> tuple[sp.Matrix, sp.Matrix]:
    """``(K_P, K_D)`` as exact SymPy matrices (``nsimplify`` of every entry)."""
    Kp, Kd = (sp.Matrix(K).applyfunc(sp.nsimplify) for K in (gains.Kp, gains.Kd))
    return Kp, Kd


# -------------------------------------------------------------------------------------------
# Δu in general form
# -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GeneralDifference:
    """Δu in general form, and the check against the two laws written out in full.

    Attributes
    ----------
    delta : ImmutableMatrix, shape (n, 1)
        Δu in the errors ``e, de``, in the dynamic coefficients when they are small enough.
    delta_link : ImmutableMatrix, shape (n, 1)
        Δu in the link parameters.
    identity : bool
        Whether ``delta_link`` equals ``u_FBL - u_GLB`` written out.
    method : str
        How that was checked (``"symbolic"`` or at random states).
    """

    delta: IM
    delta_link: IM
    identity: bool
    method: str


def general_difference(eom: EquationsOfMotion, model: LawModel, Kp: sp.Matrix,
                       Kd: sp.Matrix) -> GeneralDifference:
    """Return Δu in general form, checked against the laws' difference written out in full."""
    robot, n = eom.robot, eom.robot.n
    e_sym, de_sym = error_symbols(n)
    delta_link = fbl_minus_glb(eom.M, eom.S, e_sym, de_sym, Kp, Kd)
    # independent route: the difference of the two laws written out in full
    direct = (FeedbackLinearization(Kp, Kd).symbolic(eom) - PadenPanja(Kp, Kd).symbolic(eom))
    qd_s = [sp.Symbol(f"qd{i}", real=True) for i in range(1, n + 1)]
    dqd_s = [sp.Symbol(f"dqd{i}", real=True) for i in range(1, n + 1)]
    back = {**{e: qd - q for e, qd, q in zip(e_sym, qd_s, robot.q, strict=True)},
            **{d: v - w for d, v, w in zip(de_sym, dqd_s, robot.dq, strict=True)}}
    identity, method = identity_check(delta_link.subs(back), direct, robot)
    delta = delta_link
    if model.symbols and small_enough(model.M, model.S):
        delta = fbl_minus_glb(model.M, model.S, e_sym, de_sym, Kp, Kd).applyfunc(
            lambda x: sp.collect(sp.expand(x), list(e_sym) + list(de_sym)))
    return GeneralDifference(IM(delta), IM(delta_link), identity, method)


def identity_check(lhs: sp.MatrixBase, rhs: sp.MatrixBase, robot: Robot,
                   samples: int = 12) -> tuple[bool, str]:
    """Whether ``lhs == rhs``: expanded when small, else at seeded random values."""
    difference = sp.Matrix(lhs) - sp.Matrix(rhs)
    if small_enough(difference):
        return all(sp.expand(x) == 0 for x in difference), "symbolic"
    difference = difference.subs(dict(robot.params))
    symbols = sorted(difference.free_symbols, key=lambda x: x.name)
    f = sp.lambdify(symbols, list(difference), modules="numpy", cse=True)
    rng = np.random.default_rng(0)
    worst = max(float(np.abs(np.asarray(f(*rng.uniform(-1.5, 1.5, len(symbols))),
                                        dtype=float)).max()) for _ in range(samples))
    return worst <= 1e-9, f"numeric ({samples} random states)"


# -------------------------------------------------------------------------------------------
# the instant t*
# -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class NumericTorques:
    """Both torques and their difference at t* with the given parameters [N m], shape (n,)."""

    u_fbl: np.ndarray
    u_glb: np.ndarray
    delta: np.ndarray


@dataclass(frozen=True)
class Instant:
    r"""Everything at the instant t*: reference, state, model terms, torques, conditions.

    Attributes
    ----------
    t : sympy.Expr
    qd, dqd, ddqd, q, dq, e, de : ImmutableMatrix, shape (n, 1)
    M, S : ImmutableMatrix, shape (n, n)
        At ``(q, dq)``; ``c``, ``g`` likewise (n, 1).
    u_fbl, u_glb, delta : ImmutableMatrix, shape (n, 1)
        The torques and Δu, in the model's symbols.
    Kp, Kd : ImmutableMatrix, shape (n, n)
        The exact gains.
    model : LawModel
    numeric : NumericTorques or None
        With the given values (``None`` when a symbol has none).
    conditions : tuple of sympy.Expr
        Per joint, :math:`\Delta u_i (u_{FBL,i} + u_{GLB,i})` (> 0 ⇔ FBL larger).
    formula_differs : bool
        The general Δu formula differs from ``u_FBL − u_GLB`` at t* (a warning).
    """

    t: sp.Expr
    qd: IM
    dqd: IM
    ddqd: IM
    q: IM
    dq: IM
    e: IM
    de: IM
    M: IM
    c: IM
    g: IM
    S: IM
    u_fbl: IM
    u_glb: IM
    delta: IM
    Kp: IM
    Kd: IM
    model: LawModel
    numeric: NumericTorques | None
    conditions: tuple[sp.Expr, ...]
    formula_differs: bool


def with_float_trig(matrix: sp.MatrixBase) -> sp.Matrix:
    """Expand, and turn trigonometric functions of some numbers into 15-digit floats.

    Those of numbers that are not rational multiples of pi (``sin(1/5)``) are turned into
    floats; exact values such as ``cos(pi/2)`` stay.
    """
    def odd(a: sp.Basic) -> bool:
        return bool(isinstance(a, (sp.sin, sp.cos, sp.tan)) and a.args[0].is_number
                    and not (a.args[0] / sp.pi).is_rational)

    return sp.Matrix(matrix).applyfunc(
        lambda x: sp.expand(sp.expand(x).replace(odd, lambda a: sp.Float(a.evalf(15), 15))))


def evaluate_instant(robot: Robot, model: LawModel, trajectory: JointTrajectory,
                     at: EvaluationPoint, Kp: sp.Matrix, Kd: sp.Matrix,
                     values: Values) -> Instant:
    """Evaluate the model, both laws, Δu and the larger-torque conditions at ``at``."""
    qd, dqd, ddqd = (with_float_trig(m) for m in trajectory.at_exact(at.t))
    q_star = sp.Matrix(at.q)
    dq_star = dqd if at.dq is None else sp.Matrix(at.dq)
    e, de = qd - q_star, dqd - dq_star
    state = {**dict(zip(robot.q, q_star, strict=True)),
             **dict(zip(robot.dq, dq_star, strict=True))}
    Mx, cx, gx, Sx = (with_float_trig(sp.Matrix(m).subs(state)) for m in (model.M, model.c, model.g,
                                                              model.S))
    fx = None if model.friction is None else sp.Matrix(model.friction).subs(state)
    fbl, glb = FeedbackLinearization(Kp, Kd), PadenPanja(Kp, Kd)
    u_f = fbl.symbolic_errors(Mx, cx, gx, Sx, e, de, dqd, ddqd, fx).applyfunc(sp.expand)
    u_g = glb.symbolic_errors(Mx, cx, gx, Sx, e, de, dqd, ddqd, fx).applyfunc(sp.expand)
    delta = fbl_minus_glb(Mx, Sx, e, de, Kp, Kd).applyfunc(sp.expand)
    return Instant(at.t, IM(qd), IM(dqd), IM(ddqd), IM(q_star), IM(dq_star), IM(e), IM(de),
                   IM(Mx), IM(cx), IM(gx), IM(Sx), IM(u_f), IM(u_g), IM(delta), IM(Kp), IM(Kd),
                   model, _numeric_torques(u_f, u_g, delta, values),
                   _conditions(u_f, u_g, delta), _formula_differs(u_f, u_g, delta))


def _formula_differs(u_f: sp.Matrix, u_g: sp.Matrix, delta: sp.Matrix) -> bool:
    """Whether Δu differs from ``u_f - u_g`` (expanded, else at seeded random values)."""
    gap = (u_f - u_g - delta).applyfunc(sp.expand)
    if all(x == 0 for x in gap):
        return False
    rng = np.random.default_rng(1)
    free = sorted(gap.free_symbols | u_g.free_symbols, key=str)
    probe = {s: float(v) for s, v in zip(free, rng.uniform(0.5, 1.5, len(free)), strict=True)}
    scale = 1.0 + max(abs(float(x.subs(probe))) for x in u_g)
    return max(abs(float(x.subs(probe))) for x in gap) > 1e-9 * scale


def _numeric_torques(u_f: sp.Matrix, u_g: sp.Matrix, delta: sp.Matrix,
                     values: Values) -> NumericTorques | None:
    arrays = []
    for m in (u_f, u_g, delta):
        m = m.subs(dict(values))
        if m.free_symbols:
            return None
        array = np.array(m.evalf(), dtype=float).ravel()
        array.setflags(write=False)
        arrays.append(array)
    return NumericTorques(*arrays)


def _conditions(u_f: sp.Matrix, u_g: sp.Matrix, delta: sp.Matrix) -> tuple[sp.Expr, ...]:
    conditions = []
    for i in range(delta.rows):
        cond = sp.factor(delta[i] * (u_f[i] + u_g[i]))
        conditions.append(cond.xreplace({f: sp.Float(f, 6) for f in cond.atoms(sp.Float)}))
    return tuple(conditions)


def larger_torques(instant: Instant) -> list[str]:
    """Per joint, ``"FBL"``, ``"GLB"`` or ``"equal"`` (or ``"depends on the parameters"``)."""
    if instant.numeric is None:
        return ["depends on the parameters"] * len(instant.conditions)
    out = []
    for f, g in zip(np.abs(instant.numeric.u_fbl), np.abs(instant.numeric.u_glb), strict=True):
        scale = max(1.0, f, g)
        out.append("equal" if abs(f - g) <= 1e-12 * scale else ("FBL" if f > g else "GLB"))
    return out


def break_even(conditions: Sequence[sp.Expr], values: Values
               ) -> dict[str, dict[str, list[float]]]:
    """Find, per joint and coefficient, the positive values where the answer flips.

    The other coefficients are at their given values (real roots of the condition).

    Returns ``{"joint i": {"a_k": [roots]}}`` (only coefficients with a root).
    """
    out: dict[str, dict[str, list[float]]] = {}
    for i, cond in enumerate(conditions, start=1):
        for a in sorted(cond.free_symbols & set(values), key=str):
            others = {k: v for k, v in values.items() if k != a}
            expr = sp.expand(cond.subs(others))
            if expr.free_symbols != {a}:
                continue
            try:
                poly = sp.Poly(expr, a)
            except sp.PolynomialError:
                continue
            coeffs = [float(c) for c in poly.all_coeffs()]
            if len(coeffs) < 2:
                continue
            roots = sorted(float(r.real) for r in np.roots(coeffs)
                           if abs(r.imag) < 1e-9 and r.real > 0)
            if roots:
                out.setdefault(f"joint {i}", {})[str(a)] = roots
    return out


def cross_check(plant: NumericDynamics, gains: Gains, instant: Instant,
                numeric: NumericTorques) -> tuple[float, bool]:
    """Independent route: both laws numerically on the link-parameter model.

    Returns the largest difference from the dynamic-coefficient form [N m] and whether it
    is within rounding.
    """
    n = instant.q.rows
    q, dq, qd, dqd, ddqd = (np.array(m.evalf(), dtype=float).ravel()
                            for m in (instant.q, instant.dq, instant.qd, instant.dqd,
                                      instant.ddqd))
    u_f = make_law("fbl", gains.Kp, gains.Kd, n).compute_torque(plant, q, dq, qd, dqd, ddqd)
    u_g = make_law("glb", gains.Kp, gains.Kd, n).compute_torque(plant, q, dq, qd, dqd, ddqd)
    gap = max(np.abs(u_f - numeric.u_fbl).max(), np.abs(u_g - numeric.u_glb).max())
    return float(gap), bool(gap <= 1e-8 * max(1.0, np.abs(u_g).max(), np.abs(u_f).max()))
