"""Reading a ``regulation`` spec into a frozen record (``docs/regulation.md``).

``[control] law, Kp, Kd, qd`` and optional ``q_min, q_max`` (the joint range searched for
equilibria; needed for prismatic joints); optional ``[model] scale`` (the controller's link
parameters: one factor for every link, one per link, or a table of factors on named
parameters); optional ``[simulate] T, dt, q0, dq0, offset``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
import sympy as sp

from armkit.control.regulation import LAWS, Law
from armkit.errors import ModelError, PhysicalValueError
from armkit.kinds.regulation.references import Stated, read_stated
from armkit.model import Robot
from armkit.numeric.arrays import frozen
from armkit.sim.tracking import MAX_RK4_STEPS
from armkit.spec import robot_from_spec
from armkit.spec.document import COMMON_KEYS, KIND_SECTIONS, Spec
from armkit.spec.table import Table
from armkit.symbolic.types import IM

NAME = "regulation"
CONTROL_KEYS = ("law", "Kp", "Kd", "qd", "q_min", "q_max")
MODEL_KEYS = ("scale",)
SIMULATE_KEYS = ("T", "dt", "q0", "dq0", "offset")


@dataclass(frozen=True)
class ModelScale:
    """The controller's model: factors on each link's mass and inertia, and on parameters.

    Attributes
    ----------
    links : tuple of float
        One factor per body.
    parameters : mapping of sympy.Symbol to float
        Factors on the values of named parameters.
    """

    links: tuple[float, ...]
    parameters: Mapping[sp.Symbol, float]

    @property
    def exact(self) -> bool:
        """Whether every factor is 1 (the controller knows the robot)."""
        return all(f == 1 for f in self.links) and all(f == 1 for f in self.parameters.values())


@dataclass(frozen=True)
class SimulationSettings:
    """``[simulate]``: duration, step, the start ``q0, dq0`` and the offset of nearby starts."""

    T: float
    dt: float
    q0: np.ndarray
    dq0: np.ndarray
    offset: float


@dataclass(frozen=True)
class RegulationInputs:
    """What :func:`read` found in a ``regulation`` spec.

    Attributes
    ----------
    spec : Spec
    robot : Robot
    law : str
    Kp, Kd : ndarray, shape (n, n)
    qd : ImmutableMatrix, shape (n, 1)
    q_min, q_max : ndarray, shape (n,), or None
        The range searched for equilibria (``None``: every real configuration).
    scale : ModelScale
    simulate : SimulationSettings
    stated : tuple of Stated
        The ``[reference]`` answers (:mod:`.references`).
    """

    spec: Spec
    robot: Robot
    law: Law
    Kp: np.ndarray
    Kd: np.ndarray
    qd: IM
    q_min: np.ndarray | None
    q_max: np.ndarray | None
    scale: ModelScale
    simulate: SimulationSettings
    stated: tuple[Stated, ...] = ()


def read(spec: Spec) -> RegulationInputs:
    """Check every section of a ``regulation`` spec.

    Raises
    ------
    SpecError
        At ``FILE:LINE`` of the first bad value.
    """
    check_sections(spec, NAME, ("control", "model", "simulate"))
    robot = robot_from_spec(spec, dynamics=True)
    if not robot.inertial:
        raise spec.error(("robot",), f"kind {NAME!r} needs mass (and com, inertia) for every "
                         "link")
    missing = robot.parameters - set(spec.params)
    if missing:
        raise spec.error(("robot",), f"kind {NAME!r} needs numeric values for "
                         + ", ".join(sorted(map(str, missing))) + " (give them in [params])")
    control = spec.table("control", required=True)
    control.check_keys(CONTROL_KEYS)
    n = robot.n
    law = control.string("law", "pd-gravity", choices=LAWS)
    Kp, Kd = (positive_gains(control, key, n) for key in ("Kp", "Kd"))
    qd = IM(control.expr_vector("qd", {}, length=n))
    q_min, q_max = joint_range(control, robot)
    scale = model_scale(spec, robot)
    simulate = simulation(spec.table("simulate"), n, np.array(qd, dtype=float).reshape(-1))
    stated = read_stated(spec, n)
    return RegulationInputs(spec, robot, law, Kp, Kd, qd, q_min, q_max, scale,  # type: ignore[arg-type]
                            simulate, stated)


def check_sections(spec: Spec, name: str, sections: tuple[str, ...]) -> None:
    """Refuse a top-level key that is neither common nor one of ``sections`` (and robot)."""
    allowed = set(COMMON_KEYS) | set(KIND_SECTIONS.get(name, ())) | set(sections) | {"robot"}
    for key in spec.data:
        if key not in allowed:
            raise spec.error((key,), f"unknown section or key {key!r} for kind {name!r} "
                             f"(expected: {', '.join(sorted(allowed))})")


def positive_gains(table: Table, key: str, n: int) -> np.ndarray:
    """Read a gain (scalar, diagonal or matrix) and require it symmetric positive definite."""
    K = table.gains(key, n)
    if not np.allclose(K, K.T) or np.linalg.eigvalsh(0.5 * (K + K.T)).min() <= 0:
        raise table.error(key, f"[{table.name}] {key} must be symmetric positive definite, "
                          f"got {np.round(K, 6).tolist()}", PhysicalValueError)
    return frozen(K)


def joint_range(table: Table, robot: Robot) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Read ``q_min, q_max`` (both or neither); required when a joint is prismatic."""
    if ("q_min" in table) != ("q_max" in table):
        raise table.error("q_min" if "q_min" in table else "q_max",
                          f"[{table.name}] give both q_min and q_max, or neither")
    if "q_min" not in table:
        if any(j != "R" for j in robot.joint_types):
            raise table.error(None, f"[{table.name}] needs q_min and q_max: with a prismatic "
                              "joint (or a generalized coordinate of [[robot.bodies]]) the "
                              "equilibria are searched in a given range")
        return None, None
    q_min = table.vector("q_min", length=robot.n)
    q_max = table.vector("q_max", length=robot.n)
    if np.any(q_min >= q_max):
        raise table.error("q_max", f"[{table.name}] q_max must exceed q_min, got "
                          f"{q_min.tolist()} and {q_max.tolist()}")
    return frozen(q_min), frozen(q_max)


def model_scale(spec: Spec, robot: Robot) -> ModelScale:
    """Read ``[model] scale``: a number, one number per link, or ``{name = factor}``."""
    table = spec.table("model")
    table.check_keys(MODEL_KEYS)
    count = len(robot.bodies)
    if "scale" not in table:
        return ModelScale((1.0,) * count, {})
    raw = table.raw("scale")
    if isinstance(raw, dict):
        factors = table.table("scale")
        found: dict[sp.Symbol, float] = {}
        for name in factors.data:
            symbol = spec.symbols.get(name)
            if symbol is None or symbol not in spec.params:
                raise factors.error(name, f"[model] scale: {name!r} is not a parameter with "
                                    "a value in [params]")
            found[symbol] = factors.number(name, positive=True)
        return ModelScale((1.0,) * count, found)
    if isinstance(raw, list):
        values = table.vector("scale", length=count)
    else:
        values = np.full(count, table.number("scale", positive=True))
    if np.any(values <= 0):
        raise table.error("scale", f"[model] scale factors must be > 0, got {values.tolist()}")
    return ModelScale(tuple(float(v) for v in values), {})


def simulation(table: Table, n: int, qd: np.ndarray) -> SimulationSettings:
    """Read ``[simulate]`` (every key optional; defaults: 8 s, 10 ms, start at rest at 0)."""
    table.check_keys(SIMULATE_KEYS)
    T = table.number("T", 8.0, positive=True, maximum=600.0)
    dt = table.number("dt", 1e-2, positive=True, maximum=T)
    if T / dt > MAX_RK4_STEPS:
        raise table.error("dt", f"[simulate] T/dt = {T / dt:.0f} steps is too many (at most "
                          f"{MAX_RK4_STEPS})")
    q0 = table.vector("q0", np.zeros(n), length=n)
    dq0 = table.vector("dq0", np.zeros(n), length=n)
    offset = table.number("offset", 0.05, positive=True, maximum=1.0)
    return SimulationSettings(T, dt, frozen(q0), frozen(dq0), offset)


def model_error(exc: ModelError, spec: Spec):
    """Re-raise a model error at ``[model]`` (where the factors came from)."""
    return spec.error(("model", "scale"), str(exc))
