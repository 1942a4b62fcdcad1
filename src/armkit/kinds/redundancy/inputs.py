"""Reading a ``redundancy`` spec into a frozen record: robot, tasks, limits, evaluation.

Sections (``docs/redundancy.md``, ``docs/spec-format.md``):

``[[tasks]]`` (priority order, first = highest)
    ``name``, ``point`` (``"tip"``, a named point such as ``"joint3"``, a URDF link name
    (its frame origin), or ``[link, distance]`` along a link of a planar chain),
    ``components`` (any of ``x``, ``y``, ``z``, ``angle``), ``velocity`` (expressions in
    ``t``, one per component).
``[limits]``
    ``dq_max`` (and optionally ``dq_min``, default ``-dq_max``), ``q_min``, ``q_max``.
``[evaluate]``
    ``q``, ``t``, ``methods`` and their settings ``damping``, ``epsilon``, ``lambda_max``,
    ``weights``, ``objective``, ``gain``.
``[simulate]``
    ``T``, ``dt``, ``q0``, ``methods``, ``integrator``, ``feedback``.
``[reference]``
    stated answers, e.g. ``dq.pseudoinverse = [...]`` (see :data:`REFERENCE_KEYS`).

Every key is read here, so ``armkit check`` refuses what ``armkit solve`` would.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, cast

import numpy as np
import sympy as sp

from armkit.model.robot import Robot
from armkit.model.symbols import t
from armkit.numeric.arrays import frozen
from armkit.spec import robot_from_spec
from armkit.spec.document import Spec
from armkit.spec.table import Table
from armkit.symbolic.types import IM

Method = Literal["pseudoinverse", "damped", "damped-adaptive", "weighted", "projected-gradient",
                 "task-priority", "reverse-priority", "sns", "hqp"]
METHODS: tuple[Method, ...] = ("pseudoinverse", "damped", "damped-adaptive", "weighted",
                               "projected-gradient", "task-priority", "reverse-priority", "sns",
                               "hqp")
"""Every method of ``[evaluate] methods``, in the order results list them."""
BOUNDED: tuple[Method, ...] = ("sns", "hqp")
"""Methods that need the joint-velocity bounds of ``[limits]``."""
Component = Literal["x", "y", "z", "angle"]
COMPONENTS: tuple[Component, ...] = ("x", "y", "z", "angle")
Objective = Literal["joint-range", "manipulability"]
OBJECTIVES: tuple[Objective, ...] = ("joint-range", "manipulability")
Integrator = Literal["euler", "rk4"]

TASK_KEYS = ("name", "point", "components", "velocity")
LIMIT_KEYS = ("dq_max", "dq_min", "q_min", "q_max")
EVALUATE_KEYS = ("q", "t", "methods", "damping", "epsilon", "lambda_max", "weights",
                 "objective", "gain")
SIMULATE_KEYS = ("T", "dt", "q0", "methods", "integrator", "feedback")
REFERENCE_KEYS = ("dq", "task_velocity", "task_error", "scaling", "saturated",
                  "within_limits")
"""``[reference]`` tables: ``dq.<method> = [...]``, ``scaling.sns = [...]``, ..."""
MAX_TASKS = 8
MAX_STEPS = 200_000


@dataclass(frozen=True)
class TaskSpec:
    """One ``[[tasks]]`` row.

    Attributes
    ----------
    name : str
    point : str
        ``"tip"``, a named point of the robot, or ``"link k at d"`` for ``[k, d]``.
    position : ImmutableMatrix, shape (3, 1)
        The point as an expression of ``q`` and the parameters.
    body : int
        Index of the body the point moves with (its angle for ``"angle"``).
    components : tuple of {"x", "y", "z", "angle"}
    velocity : ImmutableMatrix, shape (m, 1)
        Desired task velocity, expressions of ``t`` [m/s or rad/s].
    row : int
        Index of the row in ``[[tasks]]`` (for error locations).
    """

    name: str
    point: str
    position: IM
    body: int
    components: tuple[Component, ...]
    velocity: IM
    row: int

    @property
    def m(self) -> int:
        """Number of task components."""
        return len(self.components)


@dataclass(frozen=True)
class Limits:
    """``[limits]``: joint-velocity bounds [rad/s or m/s] and joint ranges [rad or m]."""

    dq_min: np.ndarray | None
    dq_max: np.ndarray | None
    q_min: np.ndarray | None
    q_max: np.ndarray | None


@dataclass(frozen=True)
class Settings:
    """Method settings of ``[evaluate]``.

    Attributes
    ----------
    damping : float
        λ of damped least squares and of the damped task priority.
    epsilon, lambda_max : float
        Singular-value threshold and largest damping of the adaptive scheme.
    weights : ndarray, shape (n, n)
        W of the weighted pseudoinverse (minimises dqᵀ W dq).
    objective : {"joint-range", "manipulability"}
        The objective whose gradient ``projected-gradient`` follows in the null space.
    gain : float
        Step of the gradient.
    """

    damping: float
    epsilon: float
    lambda_max: float
    weights: np.ndarray
    objective: Objective
    gain: float


@dataclass(frozen=True)
class Simulation:
    """``[simulate]``: T, dt [s], q0, the methods simulated and the integrator."""

    T: float
    dt: float
    q0: np.ndarray
    methods: tuple[Method, ...]
    integrator: Integrator
    feedback: float


@dataclass(frozen=True)
class StatedAnswer:
    """One ``[reference]`` answer: ``group.method`` (``"dq.sns"``) and its value."""

    name: str
    group: str
    method: Method
    value: Any


@dataclass(frozen=True)
class RedundancyInputs:
    """What :func:`read` found in a ``redundancy`` spec."""

    spec: Spec
    robot: Robot
    tasks: tuple[TaskSpec, ...]
    limits: Limits
    q: np.ndarray
    time: float
    methods: tuple[Method, ...]
    settings: Settings
    simulation: Simulation | None
    references: tuple[StatedAnswer, ...] = ()


def read(spec: Spec) -> RedundancyInputs:
    """Read and check the ``redundancy`` sections (builds the robot and its task points).

    Raises
    ------
    SpecError
        Located at the offending key.
    """
    robot = robot_from_spec(spec)
    tasks = _tasks(spec, robot)
    limits = _limits(spec.table("limits"), robot)
    ev = spec.table("evaluate", required=True)
    ev.check_keys(EVALUATE_KEYS)
    q = ev.vector("q", length=robot.n)
    time = ev.number("t", 0.0)
    methods = _methods(ev, "methods", ["pseudoinverse", "task-priority"], limits)
    settings = _settings(ev, robot, limits)
    simulation = _simulation(spec, robot, methods, limits)
    return RedundancyInputs(spec, robot, tasks, limits, frozen(q), time, methods, settings,
                            simulation, _references(spec, methods))


# ------------------------------------------------------------------------------------------
# tasks
# ------------------------------------------------------------------------------------------
def _tasks(spec: Spec, robot: Robot) -> tuple[TaskSpec, ...]:
    rows = spec.table().tables("tasks", required=True)
    if not rows:
        raise spec.error(("tasks",), "[[tasks]] needs at least one row")
    if len(rows) > MAX_TASKS:
        raise spec.error(("tasks",), f"at most {MAX_TASKS} tasks are supported, got "
                         f"{len(rows)}")
    tasks, names = [], set()
    for index, row in enumerate(rows):
        row.check_keys(TASK_KEYS)
        task = _task(spec, robot, row, index)
        if task.name in names:
            raise row.error("name", f"{row.where('name')}: task name {task.name!r} used twice")
        names.add(task.name)
        tasks.append(task)
    return tuple(tasks)


def _task(spec: Spec, robot: Robot, row: Table, index: int) -> TaskSpec:
    name = row.string("name", f"task{index + 1}")
    point, position, body = _point(robot, row)
    allowed = ("x", "y", "angle") if robot.planar else ("x", "y", "z")
    raw = row.raw("components")
    if not isinstance(raw, list) or not raw:
        raise row.error("components", f"{row.where('components')} must be a non-empty array "
                        f"of names among {', '.join(allowed)}")
    components = []
    for i, value in enumerate(raw):
        if value not in allowed:
            why = (" (a planar robot moves in x-y: no z)" if value == "z" else
                   " (angle is the planar orientation: planar robots only)"
                   if value == "angle" else "")
            raise row.error(("components", i), f"{row.where('components')}[{i}] must be one "
                            f"of {', '.join(map(repr, allowed))}, got {value!r}{why}")
        if value in components:
            raise row.error(("components", i), f"{row.where('components')}: {value!r} "
                            "listed twice")
        components.append(cast(Component, value))
    velocity = row.expr_vector("velocity", spec.names(t=t), length=len(components))
    velocity = [spec.numeric(v) for v in velocity]
    for i, v in enumerate(velocity):
        unvalued = sorted(s.name for s in v.free_symbols - {t})
        if unvalued:
            raise row.error(("velocity", i), f"{row.where('velocity')}[{i}] needs numeric "
                            f"values for {', '.join(unvalued)} (give them in [params]; only "
                            "t may stay a symbol)")
    unvalued = sorted(s.name for s in robot.numeric(position).free_symbols - set(robot.q))
    if unvalued:
        raise row.error("point", f"the position of {row.where('point')} needs numeric values "
                        f"for {', '.join(unvalued)} (give them in [params])")
    return TaskSpec(name, point, IM(position), body, tuple(components),
                    IM(velocity), index)


def _link_names(robot: Robot) -> list[str]:
    """Return the named links of a chain robot (a URDF's moving links), base to tip."""
    return [body.name for body in robot.chain_bodies if body.name]


def link_origin(robot: Robot, name: str) -> tuple[sp.Matrix, int] | None:
    """Return the origin of the link ``name`` of a chain robot and its body index.

    A URDF's moving link is the body its joint moves: its frame is that body's frame
    ``T_0^i`` (``robot.frames[i + 1]``), so its origin is that frame's translation. ``None``
    when no body has that name (links folded into a body are not located).
    """
    for index, body in enumerate(robot.chain_bodies):
        if body.name == name:
            return sp.Matrix(robot.frames[index + 1][:3, 3]), index
    return None


def _point(robot: Robot, row: Table) -> tuple[str, sp.Matrix, int]:
    """Return the point's label, its position (3, 1) in q and the body it moves with."""
    raw = row.raw("point", "tip")
    if isinstance(raw, str):
        link = link_origin(robot, raw) if raw not in robot.points else None
        if link is not None:
            return f"link {raw} origin", link[0], link[1]
        if raw not in robot.points:
            names = ", ".join([*robot.points, *_link_names(robot)])
            raise row.error("point", f"{row.where('point')}: no point {raw!r} on this robot "
                            f"(expected one of: {names}, or [link, distance] on a planar "
                            "chain)")
        if raw == "tip":
            return raw, sp.Matrix(robot.tip), robot.n - 1
        body = int(raw.removeprefix("joint")) - 2 if raw.startswith("joint") else robot.n - 1
        return raw, sp.Matrix(robot.points[raw]), max(body, 0)
    if not (isinstance(raw, list) and len(raw) == 2):
        raise row.error("point", f"{row.where('point')} must be \"tip\", a point name or "
                        "[link, distance], got " + type(raw).__name__)
    if robot.form != "planar":
        raise row.error("point", f"{row.where('point')}: [link, distance] is for planar "
                        "chains ([[robot.planar]]); name a point of this robot instead")
    link = raw[0]
    if isinstance(link, bool) or not isinstance(link, int) or not 1 <= link <= robot.n:
        raise row.error(("point", 0), f"{row.where('point')}[0] must be a link number 1.."
                        f"{robot.n}, got {link!r}")
    distance = row.value_expr(("point", 1), raw[1], row.spec.symbols,
                              f"{row.where('point')}[1]")
    origin = sp.Matrix(robot.frames[link - 1][:3, 3])
    if robot.joint_types[link - 1] == "P":
        direction = sp.Matrix(robot.frames[link][:3, 0])
        origin = origin + robot.q[link - 1] * direction
    direction = sp.Matrix(robot.frames[link][:3, 0])
    return f"link {link} at {sp.sstr(distance)}", origin + distance * direction, link - 1


# ------------------------------------------------------------------------------------------
# limits, methods, settings, simulation
# ------------------------------------------------------------------------------------------
def _limits(table: Table, robot: Robot) -> Limits:
    table.check_keys(LIMIT_KEYS)
    n = robot.n
    dq_max = _bound(table, "dq_max", n)
    dq_min = _bound(table, "dq_min", n)
    if dq_min is not None and dq_max is None:
        raise table.error("dq_min", "[limits] dq_min needs dq_max")
    if dq_max is not None:
        if dq_min is None:
            if np.any(dq_max <= 0):
                raise table.error("dq_max", "[limits] dq_max must be > 0 (symmetric bounds "
                                  f"-dq_max <= dq <= dq_max), got {dq_max.tolist()}")
            dq_min = -dq_max
        elif np.any(dq_min > 0) or np.any(dq_max < 0) or np.any(dq_min >= dq_max):
            raise table.error("dq_min", "[limits] dq_min <= 0 <= dq_max with dq_min < dq_max "
                              "is needed on every joint (dq = 0 must be admissible)")
    q_min, q_max = _bound(table, "q_min", n), _bound(table, "q_max", n)
    if (q_min is None) != (q_max is None):
        raise table.error("q_min" if q_min is not None else "q_max",
                          "[limits] q_min and q_max go together")
    if q_min is not None and q_max is not None and np.any(q_min >= q_max):
        raise table.error("q_min", "[limits] q_min < q_max is needed on every joint")
    return Limits(*(None if v is None else frozen(v) for v in (dq_min, dq_max, q_min,
                                                                  q_max)))


def _bound(table: Table, key: str, n: int) -> np.ndarray | None:
    if key not in table:
        return None
    if isinstance(table.raw(key), list):
        return table.vector(key, length=n)
    return np.full(n, table.number(key))


def _methods(table: Table, key: str, default: list[str], limits: Limits) -> tuple[Method, ...]:
    raw = table.raw(key, default)
    if not isinstance(raw, list) or not raw:
        raise table.error(key, f"{table.where(key)} must be a non-empty array of method "
                          f"names among {', '.join(METHODS)}")
    methods: list[Method] = []
    for i, name in enumerate(raw):
        if name not in METHODS:
            from armkit.spec.messages import suggest

            hint = suggest(name, METHODS) if isinstance(name, str) else ""
            raise table.error((key, i), f"{table.where(key)}[{i}]: unknown method {name!r}"
                              f"{hint} (expected one of: {', '.join(METHODS)})")
        if name in methods:
            raise table.error((key, i), f"{table.where(key)}: {name!r} listed twice")
        if name in BOUNDED and limits.dq_max is None:
            raise table.error((key, i), f"{table.where(key)}: method {name!r} needs joint-"
                              "velocity bounds ([limits] dq_max)")
        methods.append(cast(Method, name))
    return tuple(sorted(methods, key=METHODS.index))


def _settings(ev: Table, robot: Robot, limits: Limits) -> Settings:
    n = robot.n
    weights = ev.gains("weights", n, np.eye(n))
    if not np.allclose(weights, weights.T) or np.linalg.eigvalsh(
            (weights + weights.T) / 2).min() <= 0:
        raise ev.error("weights", "[evaluate] weights must be symmetric positive definite "
                       "(a positive scalar, a positive diagonal or an SPD matrix)")
    objective = cast(Objective, ev.string("objective", "manipulability", choices=OBJECTIVES))
    if objective == "joint-range" and limits.q_min is None:
        raise ev.error("objective", "[evaluate] objective 'joint-range' needs the joint ranges "
                       "[limits] q_min and q_max")
    return Settings(ev.number("damping", 0.1, nonnegative=True),
                    ev.number("epsilon", 0.1, positive=True),
                    ev.number("lambda_max", 0.1, nonnegative=True),
                    frozen(weights), objective, ev.number("gain", 1.0))


def _simulation(spec: Spec, robot: Robot, methods: tuple[Method, ...], limits: Limits
                ) -> Simulation | None:
    table = spec.table("simulate")
    if not table.data:
        return None
    table.check_keys(SIMULATE_KEYS)
    T = table.number("T", positive=True)
    dt = table.number("dt", positive=True)
    if dt > T:
        raise table.error("dt", f"[simulate] dt must be at most T = {T:g}, got {dt:g}")
    if T / dt > MAX_STEPS:
        raise table.error("dt", f"[simulate] T/dt must be at most {MAX_STEPS} steps, got "
                          f"{T / dt:.0f}")
    ev_q = spec.table("evaluate").vector("q", length=robot.n)
    q0 = table.vector("q0", ev_q, length=robot.n)
    if limits.q_min is not None and limits.q_max is not None and (
            np.any(q0 < limits.q_min) or np.any(q0 > limits.q_max)):
        raise table.error("q0" if "q0" in table else None, "[simulate] q0 must lie within "
                          "[limits] q_min..q_max")
    simulated = _methods(table, "methods", list(methods), limits)
    integrator = cast(Integrator, table.string("integrator", "euler", choices=["euler", "rk4"]))
    return Simulation(T, dt, frozen(q0), simulated, integrator,
                      table.number("feedback", 0.0, nonnegative=True))


# ------------------------------------------------------------------------------------------
# stated answers
# ------------------------------------------------------------------------------------------
def _references(spec: Spec, methods: tuple[Method, ...]) -> tuple[StatedAnswer, ...]:
    table = spec.table("reference")
    table.check_keys(REFERENCE_KEYS)
    stated = []
    for group in table.data:
        sub = table.table(group)
        if not isinstance(table.raw(group), dict):
            raise table.error(group, f"[reference] {group} must be a table of methods, e.g. "
                              f"{group}.{methods[0]} = ...")
        sub.check_keys(methods)
        for method in sub.data:
            stated.append(StatedAnswer(f"{group}.{method}", group, cast(Method, method),
                                       _stated_value(sub, group, method)))
    return tuple(stated)


def _stated_value(table: Table, group: str, method: str) -> Any:
    if group == "within_limits":
        return table.boolean(method)
    if group == "saturated":
        raw = table.raw(method)
        if not isinstance(raw, list) or any(isinstance(v, bool) or not isinstance(v, int)
                                            for v in raw):
            raise table.error(method, f"{table.where(method)} must be an array of joint "
                              "numbers (1-based, in saturation order)")
        return tuple(raw)
    raw = table.raw(method)
    if group in ("task_velocity", "task_error") and isinstance(raw, list) and raw and all(
            isinstance(r, list) for r in raw):
        return tuple(_row(table, method, i, r) for i, r in enumerate(raw))
    return table.vector(method) if isinstance(raw, list) else np.array([table.number(method)])


def _row(table: Table, key: str, i: int, row: list) -> np.ndarray:
    label = f"{table.where(key)}[{i}]"
    return np.array([_entry(table, (key, i, j), v, f"{label}[{j}]") for j, v in enumerate(row)])


def _entry(table: Table, path: tuple, value: Any, label: str) -> float:
    expr = table.value_expr(path, value, {}, label)
    if expr.free_symbols or not expr.is_real:
        raise table.error(path, f"{label} must be a real number, got {expr}")
    return float(expr)
