"""Reading an ``identification`` spec into a frozen record (``docs/identification.md``).

Sections: the robot (its link parameters as symbols, their true values in ``[params]``),
``[excitation]`` (``qd`` expressions in t, or ``fourier = {...}``; ``T``, ``dt``; the joint
limits ``q_min``, ``q_max``, ``dq_max``), ``[noise]`` (``torque_std``, ``seed``, ``level``,
``runs``), optional ``[validation]`` (``qd``, ``T``, ``dt``) and ``[reference]``
(``coefficients``, ``rank``). Every error is raised here, located at its key.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from armkit.analysis.identification import JointLimits
from armkit.control.trajectory import JointTrajectory
from armkit.errors import ModelError
from armkit.kinds.dynamics.parameters import evaluation_needs
from armkit.model import Robot
from armkit.model import t as TIME
from armkit.numeric.arrays import frozen
from armkit.spec import robot_from_spec
from armkit.spec.document import Spec
from armkit.spec.table import Table

NAME = "identification"
EXCITATION_KEYS = ("qd", "fourier", "T", "dt", "q_min", "q_max", "dq_max")
FOURIER_KEYS = ("harmonics", "base_frequency", "offset", "samples", "starts", "iterations",
                "seed")
NOISE_KEYS = ("torque_std", "seed", "level", "runs")
VALIDATION_KEYS = ("qd", "T", "dt")
REFERENCE_KEYS = ("coefficients", "rank")
MAX_SAMPLES = 200_000
"""Most time samples of a trajectory (T/dt)."""
DEFAULT_DQ_MAX = 2.0
"""Velocity limit when ``dq_max`` is not given [rad/s or m/s]."""


@dataclass(frozen=True)
class FourierSettings:
    """``[excitation] fourier = {...}``: the series and its optimization.

    Attributes
    ----------
    harmonics : int
        L, harmonics per joint.
    base_frequency : float
        f0 [Hz]; the period is 1/f0.
    offset : ndarray, shape (n,)
        q0 [rad or m] (default: the middle of the limits).
    samples, starts, iterations, seed : int
        Samples per period, random starts, L-BFGS-B iterations per start, RNG seed.
    """

    harmonics: int
    base_frequency: float
    offset: np.ndarray
    samples: int
    starts: int
    iterations: int
    seed: int


@dataclass(frozen=True)
class Excitation:
    """``[excitation]``: one of ``trajectory`` (``qd``) and ``fourier``; T, dt, limits."""

    trajectory: JointTrajectory | None
    fourier: FourierSettings | None
    T: float
    dt: float
    limits: JointLimits


@dataclass(frozen=True)
class Noise:
    """``[noise]``: torque noise std per joint [N m or N], its seed, the CI level, MC runs."""

    torque_std: np.ndarray
    seed: int
    level: float
    runs: int


@dataclass(frozen=True)
class Validation:
    """``[validation]``: a second motion predicted with the estimate (``None``: the default)."""

    trajectory: JointTrajectory | None
    T: float
    dt: float


@dataclass(frozen=True)
class IdentificationInputs:
    """What :func:`read` found in an ``identification`` spec."""

    spec: Spec
    robot: Robot
    excitation: Excitation
    noise: Noise
    validation: Validation
    stated_coefficients: tuple[tuple[str, sp.Expr], ...] = ()
    stated_rank: int | None = None


def read(spec: Spec) -> IdentificationInputs:
    """Check and read every section of an ``identification`` spec.

    Raises
    ------
    SpecError
        Located at the offending key.
    """
    robot = robot_from_spec(spec, dynamics=True)
    if not robot.inertial:
        raise spec.error(("robot",), f"kind {NAME!r} needs mass (and com, inertia) for "
                         "every link")
    if not robot.parameters - set(robot.q):
        raise spec.error(("robot",), f"kind {NAME!r} identifies the link parameters: write "
                         "them as symbols (mass = \"m1\") with their true values in [params]")
    missing = evaluation_needs(robot)
    if missing:
        raise spec.error(("params",), missing + ": the true values simulate the measurements")
    excitation = _excitation(spec, robot)
    noise = _noise(spec, robot.n)
    validation = _validation(spec, robot.n, excitation)
    coefficients, rank = _references(spec)
    return IdentificationInputs(spec, robot, excitation, noise, validation, coefficients, rank)


def _count(table: Table, key: str, T: float, dt: float) -> None:
    if T / dt > MAX_SAMPLES:
        raise table.error(key, f"{table.where(key)}: T/dt = {T / dt:.0f} samples is too many "
                          f"(at most {MAX_SAMPLES})")


def _trajectory(spec: Spec, table: Table, n: int) -> JointTrajectory:
    expressions = table.expr_vector("qd", spec.names(t=TIME), length=n)
    try:
        return JointTrajectory.from_expressions(expressions, TIME, spec.params)
    except ModelError as exc:
        raise table.error("qd", str(exc)) from None


def _limits(table: Table, n: int) -> JointLimits:
    q_min = table.vector("q_min", np.full(n, -np.pi), length=n)
    q_max = table.vector("q_max", np.full(n, np.pi), length=n)
    dq_max = table.vector("dq_max", np.full(n, DEFAULT_DQ_MAX), length=n)
    if np.any(q_min >= q_max):
        raise table.error("q_max", "[excitation] q_max must exceed q_min joint by joint")
    if np.any(dq_max <= 0):
        raise table.error("dq_max", "[excitation] dq_max must be > 0")
    return JointLimits(frozen(q_min), frozen(q_max), frozen(dq_max))


def _excitation(spec: Spec, robot: Robot) -> Excitation:
    table = spec.table("excitation", required=True)
    table.check_keys(EXCITATION_KEYS)
    n = robot.n
    if ("qd" in table) == ("fourier" in table):
        raise table.error(None, "[excitation] needs exactly one of qd (expressions in t) and "
                          "fourier = {harmonics, base_frequency, ...}")
    limits = _limits(table, n)
    fourier = _fourier(table.table("fourier"), limits) if "fourier" in table else None
    trajectory = _trajectory(spec, table, n) if "qd" in table else None
    if fourier is not None:
        T = table.number("T", 1.0 / fourier.base_frequency, positive=True, maximum=3600.0)
    else:
        T = table.number("T", positive=True, maximum=3600.0)
    dt = table.number("dt", 0.01, positive=True, maximum=T)
    _count(table, "dt", T, dt)
    return Excitation(trajectory, fourier, T, dt, limits)


def _fourier(table: Table, limits: JointLimits) -> FourierSettings:
    table.check_keys(FOURIER_KEYS)
    n = len(limits.q_min)
    offset = table.vector("offset", 0.5 * (limits.q_min + limits.q_max), length=n)
    if np.any(offset <= limits.q_min) or np.any(offset >= limits.q_max):
        raise table.error("offset", "[excitation] fourier.offset must lie strictly inside "
                          "[q_min, q_max]")
    return FourierSettings(
        harmonics=table.integer("harmonics", 5, minimum=1, maximum=20),
        base_frequency=table.number("base_frequency", 0.1, positive=True, maximum=100.0),
        offset=frozen(offset), samples=table.integer("samples", 100, minimum=10, maximum=2000),
        starts=table.integer("starts", 3, minimum=1, maximum=50),
        iterations=table.integer("iterations", 60, minimum=1, maximum=2000),
        seed=table.integer("seed", 0, minimum=0))


def _noise(spec: Spec, n: int) -> Noise:
    table = spec.table("noise")
    table.check_keys(NOISE_KEYS)
    raw = table.raw("torque_std", 0.0)
    std = (table.vector("torque_std", length=n) if isinstance(raw, list)
           else np.full(n, table.number("torque_std", 0.0, nonnegative=True)))
    if np.any(std < 0) or (np.any(std > 0) and np.any(std == 0)):
        raise table.error("torque_std", "[noise] torque_std must be >= 0, and either zero "
                          "for every joint or positive for every joint")
    return Noise(frozen(std), table.integer("seed", 0, minimum=0),
                 table.number("level", 0.95, positive=True, maximum=0.999999),
                 table.integer("runs", 200, minimum=0, maximum=100_000))


def _validation(spec: Spec, n: int, excitation: Excitation) -> Validation:
    table = spec.table("validation")
    table.check_keys(VALIDATION_KEYS)
    trajectory = _trajectory(spec, table, n) if "qd" in table else None
    T = table.number("T", excitation.T, positive=True, maximum=3600.0)
    dt = table.number("dt", excitation.dt, positive=True, maximum=T)
    _count(table, "dt", T, dt)
    return Validation(trajectory, T, dt)


def _references(spec: Spec) -> tuple[tuple[tuple[str, sp.Expr], ...], int | None]:
    table = spec.table("reference")
    table.check_keys(REFERENCE_KEYS)
    stated = table.table("coefficients")
    coefficients = tuple((name, stated.expr(name, spec.names())) for name in stated.data)
    rank = table.integer("rank", minimum=0) if "rank" in table else None
    return coefficients, rank
