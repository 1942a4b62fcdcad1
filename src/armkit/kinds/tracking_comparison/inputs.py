"""Reading and checking a ``tracking-comparison`` spec into a frozen record.

Every section is read here, ``[reference]`` included, through the located
:class:`armkit.spec.document.Table` readers, so a bad value is one ``FILE:LINE: ...``
error before anything is derived. The sections are documented in
``docs/spec-format.md`` and ``docs/tracking-control.md``:

``[trajectory] qd``; ``[gains] Kp, Kd`` (optional ``Lambda`` for Slotine--Li);
``[evaluate] t, q, dq``; optional ``[simulate] T, dt, q0, dq0, laws, control,
perturbation``; optional ``[anthropometry] body_mass, height, names`` (values from
:mod:`armkit.model.anthropometry` for the declared link symbols left out of ``[params]``);
optional ``[reference]`` (the stated answers, :mod:`.references`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import sympy as sp

from armkit.control.tracking import LAW_KEYS
from armkit.control.trajectory import JointTrajectory
from armkit.errors import ModelError, PhysicalValueError
from armkit.model import Robot
from armkit.model import t as TIME
from armkit.model.anthropometry import HumanArm, human_arm
from armkit.model.coefficients import coefficient_names
from armkit.numeric.arrays import frozen
from armkit.sim.tracking import MAX_RK4_STEPS, gain_rate, rk4_work
from armkit.spec import robot_from_spec
from armkit.spec.document import COMMON_KEYS, KIND_SECTIONS, Spec
from armkit.spec.table import Table
from armkit.symbolic.types import IM

NAME = "tracking-comparison"
SECTIONS = ("trajectory", "gains", "simulate", "anthropometry")
ANTHROPOMETRY_KEYS = ("body_mass", "height", "names")
GAIN_KEYS = ("Kp", "Kd", "Lambda")
EVALUATE_KEYS = ("t", "q", "dq")
SIMULATE_KEYS = ("T", "dt", "q0", "dq0", "laws", "perturbation", "control")
VALUE_KEYS = ("qd", "dqd", "ddqd", "e", "de", "M", "g", "c_value", "delta_u_value", "M_ddqd",
              "Kp_e")
"""``[reference]`` keys stating a value at t* (a column or a matrix)."""
CLAIM_KEYS = ("u_glb_positive", "delta_u_positive")
"""``[reference]`` keys stating that a torque at t* is positive componentwise."""
REFERENCE_KEYS = ("delta_u", *VALUE_KEYS, "c", *CLAIM_KEYS, "coefficients_above", "larger")
MATRIX_NAMES = ("M", "S", "c", "g", "q", "dq", "qd", "dqd", "ddqd", "e", "de", "Kp", "Kd", "I")
"""The matrices a stated ``delta_u`` formula may use (``"(M - I)*(Kd*de + Kp*e) - S*de"``)."""
SQUARE = {"M", "S", "Kp", "Kd", "I"}


# -------------------------------------------------------------------------------------------
# the records
# -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Gains:
    r"""The PD gains of every law (read-only arrays, symmetric positive definite).

    Attributes
    ----------
    Kp, Kd : ndarray, shape (n, n)
        Proportional [N m/rad or 1/s^2] and derivative gains.
    Lambda : ndarray, shape (n, n), or None
        Slotine--Li's :math:`\Lambda` (default :math:`K_D^{-1} K_P`).
    """

    Kp: np.ndarray
    Kd: np.ndarray
    Lambda: np.ndarray | None = None


@dataclass(frozen=True)
class EvaluationPoint:
    """The instant ``[evaluate]`` at which the torques are compared.

    Attributes
    ----------
    t : sympy.Expr
        The time t* [s], exact.
    q : ImmutableMatrix, shape (n, 1)
        The configuration q(t*) [rad].
    dq : ImmutableMatrix, shape (n, 1), or None
        The velocity; ``None`` for zero velocity error (``dq = dqd(t*)``).
    """

    t: sp.Expr
    q: IM
    dq: IM | None


@dataclass(frozen=True)
class SimulationSettings:
    """The ``[simulate]`` table: every law from ``(q0, dq0)`` over ``T`` with step ``dt``.

    Attributes
    ----------
    T, dt : float
        Duration and step [s].
    q0, dq0 : ndarray, shape (n,)
        Initial state [rad, rad/s] (read-only).
    laws : tuple of str
        Keys of :data:`armkit.control.tracking.LAW_KEYS`.
    perturbation : float or ndarray
        Relative error of the controllers' parameters (one number, or one per parameter;
        :func:`armkit.sim.tracking.perturbation_factors`).
    sampled : bool
        Zero-order hold of the torque over each ``dt`` (``control = "sampled"``).
    """

    T: float
    dt: float
    q0: np.ndarray
    dq0: np.ndarray
    laws: tuple[str, ...]
    perturbation: float | np.ndarray
    sampled: bool


@dataclass(frozen=True)
class StatedFormula:
    """``delta_u``: the general Δu, in the matrices of :data:`MATRIX_NAMES` or scalars."""

    key: str
    value: sp.Basic


@dataclass(frozen=True)
class StatedValue:
    """A stated column or matrix: a value at t* (:data:`VALUE_KEYS`) or ``c(q, dq)``."""

    key: str
    value: IM


@dataclass(frozen=True)
class StatedClaim:
    """A stated yes/no answer (:data:`CLAIM_KEYS`)."""

    key: str
    value: bool


@dataclass(frozen=True)
class StatedBound:
    """``coefficients_above``: the coefficient ``name`` is stated to exceed ``bound``."""

    key: str
    name: str
    bound: float


@dataclass(frozen=True)
class StatedLarger:
    """``larger``: which law is stated to use the larger torque, per joint."""

    key: str
    value: tuple[str, ...]


Stated = StatedFormula | StatedValue | StatedClaim | StatedBound | StatedLarger
"""One stated answer of ``[reference]``."""


@dataclass(frozen=True)
class TrackingInputs:
    """What :func:`read` found in a ``tracking-comparison`` spec.

    Attributes
    ----------
    spec : Spec
        The spec with the ``[anthropometry]`` values added to its ``[params]``.
    arm : HumanArm or None
        The anthropometric arm those values come from.
    robot : Robot
        With mass, COM and inertia for every link.
    trajectory : JointTrajectory
        The desired motion :math:`q_d(t)`.
    gains : Gains
    at : EvaluationPoint
    simulate : SimulationSettings or None
        ``None`` without a ``[simulate]`` table.
    stated : tuple of Stated
        The ``[reference]`` answers, in the order of the spec.
    """

    spec: Spec
    arm: HumanArm | None
    robot: Robot
    trajectory: JointTrajectory
    gains: Gains
    at: EvaluationPoint
    simulate: SimulationSettings | None
    stated: tuple[Stated, ...]


def read(spec: Spec) -> TrackingInputs:
    """Check every section (robot, trajectory, gains, evaluate, simulate, reference).

    Raises
    ------
    SpecError
        At ``FILE:LINE`` of the first bad value.
    """
    spec, arm = _with_anthropometry(spec)
    robot = robot_from_spec(spec, dynamics=True)
    if not robot.inertial:
        raise spec.error(("robot",), "kind 'tracking-comparison' needs mass (and com, "
                         "inertia) for every link")
    _check_sections(spec)
    trajectory = _trajectory(spec, robot.n)
    gains = _gains(spec, robot.n)
    at = _evaluation_point(spec, robot.n)
    simulate = _simulation(spec, robot, gains)
    stated = _stated(spec, robot)
    return TrackingInputs(spec, arm, robot, trajectory, gains, at, simulate, stated)


# -------------------------------------------------------------------------------------------
# the sections
# -------------------------------------------------------------------------------------------
def _with_anthropometry(spec: Spec) -> tuple[Spec, HumanArm | None]:
    """Return the spec with ``[anthropometry]`` values added to its ``[params]``.

    Given values win.
    """
    table = spec.table("anthropometry")
    if not table.data:
        return spec, None
    table.check_keys(ANTHROPOMETRY_KEYS)
    body_mass = table.number("body_mass", 75.0, positive=True)
    height = table.number("height", 1.75, positive=True)
    names = table.raw("names", list(HumanArm.PARAMETER_NAMES))
    if (not isinstance(names, list) or len(names) != len(HumanArm.PARAMETER_NAMES)
            or not all(isinstance(x, str) for x in names)):
        raise table.error("names", "[anthropometry] names must list 8 symbol names for "
                          f"{', '.join(HumanArm.PARAMETER_NAMES)}")
    try:
        arm = human_arm(body_mass, height)
    except (PhysicalValueError, ModelError) as exc:
        raise table.error(None, getattr(exc, "message", str(exc)), PhysicalValueError) from None
    params = dict(spec.params)
    for name, value in arm.params(names).items():
        if name not in spec.symbols:
            raise table.error("names", f"[anthropometry] symbol {name!r} is not declared "
                              "(list it in positive = [...] at the top level)")
        params.setdefault(spec.symbols[name], value)
    return replace(spec, params=params), arm


def _check_sections(spec: Spec) -> None:
    allowed = set(COMMON_KEYS) | set(KIND_SECTIONS.get(NAME, ())) | set(SECTIONS)
    for key in spec.data:
        if key not in allowed:
            raise spec.error((key,), f"unknown section or key {key!r} for kind {NAME!r} "
                             f"(expected: {', '.join(sorted(allowed))})")


def _trajectory(spec: Spec, n: int) -> JointTrajectory:
    table = spec.table("trajectory", required=True)
    table.check_keys({"qd"})
    expressions = table.expr_vector("qd", spec.names(t=TIME), length=n)
    try:
        trajectory = JointTrajectory.from_expressions(expressions, TIME, spec.params)
    except ModelError as exc:
        raise spec.error(("trajectory", "qd"), str(exc)) from None
    _check_defined(spec, trajectory)
    return trajectory


def _check_defined(spec: Spec, trajectory: JointTrajectory) -> None:
    """Refuse a trajectory whose value, velocity or acceleration is not finite on [0, T]."""
    raw_T = spec.table("simulate").raw("T", 10.0)
    T = float(raw_T) if isinstance(raw_T, (int, float)) and not isinstance(raw_T, bool) and (
        0 < raw_T < 1e6) else 10.0
    for time in np.linspace(0.0, T, 41):
        try:
            with np.errstate(all="raise"):
                values = trajectory.sample(float(time))
            finite = all(np.all(np.isfinite(v)) for v in values)
        except (ArithmeticError, ValueError, TypeError):
            finite = False
        if not finite:
            raise spec.error(("trajectory", "qd"), f"[trajectory] qd, its velocity or its "
                             f"acceleration is not defined (or not finite) at t = {time:g} s "
                             "(e.g. sqrt(t) has no derivative at 0)")


def _gains(spec: Spec, n: int) -> Gains:
    table = spec.table("gains", required=True)
    table.check_keys(GAIN_KEYS)
    found = {key: table.gains(key, n) for key in ("Kp", "Kd")}
    if "Lambda" in table:
        found["Lambda"] = table.gains("Lambda", n)
    for key, K in found.items():
        if not np.allclose(K, K.T) or np.linalg.eigvalsh(0.5 * (K + K.T)).min() <= 0:
            raise table.error(key, f"[gains] {key} must be symmetric positive definite, got "
                              f"{np.round(K, 6).tolist()}", PhysicalValueError)
    lam = found.get("Lambda")
    return Gains(frozen(found["Kp"]), frozen(found["Kd"]),
                 None if lam is None else frozen(lam))


def _evaluation_point(spec: Spec, n: int) -> EvaluationPoint:
    table = spec.table("evaluate", required=True)
    table.check_keys(EVALUATE_KEYS)
    t_star = table.expr("t", {})
    q_star = IM(table.expr_vector("q", {}, length=n))
    dq_star = IM(table.expr_vector("dq", {}, length=n)) if "dq" in table else None
    return EvaluationPoint(t_star, q_star, dq_star)


def _simulation(spec: Spec, robot: Robot, gains: Gains) -> SimulationSettings | None:
    table = spec.table("simulate")
    table.check_keys(SIMULATE_KEYS)
    if not table.data:
        return None
    laws = _laws(table)
    raw = table.raw("perturbation", 0.2)
    perturbation = (frozen(table.vector("perturbation")) if isinstance(raw, list)
                    else table.number("perturbation", 0.2, minimum=0.0, maximum=0.9))
    T = table.number("T", 4.0, positive=True, maximum=600.0)
    dt = table.number("dt", 1e-3, positive=True, maximum=T)
    if T / dt > MAX_RK4_STEPS:
        raise table.error("dt", f"[simulate] T/dt = {T / dt:.0f} steps is too many "
                          "(at most 2e6)")
    _check_stiffness(spec, gains, T, dt)
    missing = robot.parameters - set(spec.params)
    if missing:
        raise table.error(None, "[simulate] needs numeric values for "
                          + ", ".join(sorted(map(str, missing)))
                          + " (give them in [params] or [anthropometry])")
    n = robot.n
    return SimulationSettings(
        T=T, dt=dt, q0=frozen(table.vector("q0", length=n)),
        dq0=frozen(table.vector("dq0", np.zeros(n), length=n)), laws=laws,
        perturbation=perturbation,
        sampled=table.string("control", "continuous",
                             choices=["continuous", "sampled"]) == "sampled")


def _laws(table: Table) -> tuple[str, ...]:
    laws = table.raw("laws", list(LAW_KEYS))
    if not isinstance(laws, list) or not laws:
        raise table.error("laws", f"[simulate] laws must be a list of {LAW_KEYS}")
    for law in laws:
        if law not in LAW_KEYS:
            raise table.error("laws", f"[simulate] unknown law {law!r} (expected one "
                              f"of: {', '.join(LAW_KEYS)})")
    return tuple(laws)


def _check_stiffness(spec: Spec, gains: Gains, T: float, dt: float) -> None:
    """Refuse gains so stiff that RK4 would need more than ``MAX_RK4_STEPS`` steps.

    The gains alone bound the closed loop's fastest rate from below (the model, known only
    when solving, can only make it faster; :func:`armkit.sim.tracking.simulate_tracking`
    checks the full rate again).
    """
    rate = gain_rate(gains.Kp, gains.Kd)
    substeps, total = rk4_work(rate, T, dt)
    if total <= MAX_RK4_STEPS:
        return
    key = "Kd" if gain_rate(0 * gains.Kp, gains.Kd) >= rate else "Kp"
    raise spec.error(("gains", key), f"[gains] {key} makes the closed loop too stiff to "
                     f"simulate: its rate is at least {rate:.3g} 1/s, so RK4 needs {substeps} "
                     f"substeps per dt = {dt:g} s, {total:.3g} steps over T = {T:g} s "
                     f"(expected at most {MAX_RK4_STEPS} steps; lower the gains or "
                     "[simulate] T)")


# -------------------------------------------------------------------------------------------
# [reference]: the stated answers
# -------------------------------------------------------------------------------------------
def matrix_symbols(n: int) -> dict[str, sp.MatrixSymbol]:
    """Return the matrix symbols of :data:`MATRIX_NAMES` for ``n`` joints, by name."""
    return {name: sp.MatrixSymbol(name, n, n if name in SQUARE else 1) for name in MATRIX_NAMES}


def _stated(spec: Spec, robot: Robot) -> tuple[Stated, ...]:
    reference = spec.table("reference")
    reference.check_keys(REFERENCE_KEYS)
    coefficients = coefficient_names()
    names = spec.names(**robot.variables(), **coefficients)
    stated: list[Stated] = []
    for key in reference.data:
        if key == "delta_u":
            stated.append(StatedFormula(key, reference.expr(key, matrix_symbols(robot.n))))
        elif key in VALUE_KEYS or key == "c":
            stated.append(StatedValue(key, _stated_matrix(reference, key, names)))
        elif key in CLAIM_KEYS:
            stated.append(StatedClaim(key, reference.boolean(key)))
        elif key == "coefficients_above":
            bounds = reference.table(key)
            stated.extend(StatedBound(key, name, bounds.number(name)) for name in bounds.data)
        elif key == "larger":
            stated.append(StatedLarger(key, _stated_larger(reference, key)))
    return tuple(stated)


def _stated_matrix(reference: Table, key: str, names: dict[str, Any]) -> IM:
    if reference.is_matrix(key):
        return IM(reference.expr_matrix(key, names))
    return IM(reference.expr_vector(key, names))


def _stated_larger(reference: Table, key: str) -> tuple[str, ...]:
    stated = reference.raw(key)
    if not isinstance(stated, list) or not all(isinstance(x, str) for x in stated):
        raise reference.error(key, "[reference] larger must be a list of 'FBL', 'GLB' "
                              "or 'equal', one per joint")
    return tuple(stated)
