"""Reading an ``obstacle-avoidance`` spec: :func:`read` (the kind) and :func:`read_scenario`.

:func:`read` returns the kind's :class:`AvoidanceInputs` (the scenario and the seed's
stated claims of ``[reference]``); :func:`read_scenario` only the
:class:`~armkit.sim.avoidance.Scenario`, for ``armkit sweep``, scripts and benchmarks.
Every key is read with the located readers of :mod:`armkit.spec`, so a bad value is one
``FILE:LINE`` error. The keys: ``docs/spec-format.md``; the model:
``docs/obstacle-avoidance.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, TypeVar

import numpy as np

from armkit.control.avoidance import SCHEMES, SIDES, AvoidanceController, Scheme
from armkit.errors import SpecError
from armkit.sim.avoidance.scenario import (
    HEADINGS,
    MAX_CHUNK_RAYS,
    MAX_EPISODES,
    MAX_OBSTACLES,
    MAX_QUICK_EPISODES,
    MAX_RAYS,
    MAX_SOLVE_EPISODES,
    SOLVE_WORK_LIMIT,
    START_RULES,
    ObstacleSpace,
    Scenario,
    Task,
    start_configuration,
    uniform_bend,
    work_estimate,
)
from armkit.spec import COMMON_KEYS, Spec, Table
from armkit.world.clearance import CLEARANCE_KINDS
from armkit.world.kinematics import chain_points
from armkit.world.sensor import ProximitySensor

PLANAR_KEYS = ("joint", "length", "com", "mass", "inertia", "angle")
TASK_KEYS = ("A", "B", "v", "tolerance", "q0", "phi", "elbow", "start")
OBSTACLE_KEYS = ("center", "radius", "rho", "bearing", "velocity", "count", "speed", "heading")
CASE_KEYS = ("center", "radius", "velocity")
SENSOR_KEYS = ("range", "rays", "noise")
CONTROLLER_KEYS = ("name", "label", "clearance", "epsilon", "alpha", "Kp", "activation",
                   "k_avoid", "gamma", "mu", "constraints", "smoothing", "horizon",
                   "horizon_steps", "side", "look", "look_reach", "manipulability", "escape",
                   "clearance_steps", "goal_side", "stop_at_goal")
SCHEME_DEFAULTS: dict[str, dict[str, float]] = {
    # per scheme, the defaults that differ from the common ones (lengths in units of L),
    # chosen by measurement on 1,000-episode subsets (docs/obstacle-avoidance.md)
    "task-priority": {"mu": 0.3},
    "predictive": {"epsilon": 0.05, "activation": 0.15},
    "neo": {"epsilon": 0.05, "activation": 0.3, "gamma": 1.0},
}
"""Scheme-specific defaults: epsilon and activation in units of L, the rest as given."""
SIMULATE_KEYS = ("dt", "T", "dq_max", "stuck_window", "stuck_distance")
SWEEP_KEYS = ("episodes", "seed", "chunk", "quick_episodes", "solve_episodes")
REFERENCE_KEYS = ("tracks_exactly_when_far", "path_abandoned_during_avoidance",
                  "velocity_jumps_at_switches", "may_get_stuck")
SECTIONS = ("task", "obstacle", "obstacles", "sensor", "controllers", "simulate", "sweep")

Choice = TypeVar("Choice", bound=str)


@dataclass(frozen=True)
class AvoidanceInputs:
    """What :func:`read` found in an ``obstacle-avoidance`` spec.

    Attributes
    ----------
    spec : Spec
    scenario : Scenario
        Robot, task, obstacles, sensor, controllers, simulation and sweep settings.
    stated : tuple of (str, bool)
        The seed's qualitative claims (``[reference]`` key and its value), in spec order.
    """

    spec: Spec
    scenario: Scenario
    stated: tuple[tuple[str, bool], ...] = ()


def read(spec: Spec) -> AvoidanceInputs:
    """Check every key of the spec; return its scenario and its stated claims.

    Raises
    ------
    armkit.errors.SpecError
        Located at the offending line.
    """
    scenario = read_scenario(spec)
    reference = spec.table("reference")
    reference.check_keys(REFERENCE_KEYS)
    stated = tuple((key, reference.boolean(key)) for key in reference.data)
    return AvoidanceInputs(spec, scenario, stated)


def read_scenario(spec: Spec) -> Scenario:
    """Read and validate the scenario of an ``obstacle-avoidance`` spec (not ``[reference]``).

    Raises
    ------
    armkit.errors.SpecError
        Located at the offending line (also for a spec of another kind).

    Examples
    --------
    >>> from armkit import load_spec
    >>> scenario = read_scenario(load_spec("exam-2020-09-11/ex1"))
    >>> scenario.lengths, [c.name for c in scenario.controllers][:2]
    ((1.0, 1.0, 1.0), ['switching', 'switching-points'])
    """
    _check_sections(spec)
    lengths = _read_lengths(spec)
    L = _param_value(spec, "L", lengths[0])
    task_table = spec.table("task")
    task = _read_task(task_table, lengths, L)
    q0, elbow, start = _read_start(task_table, lengths, task)
    obstacles = _read_obstacle_section(spec, L)
    sensor = _read_sensor(spec.table("sensor"), L)
    controllers = _read_controllers(spec, L)
    timing = _read_timing(spec.table("simulate"), len(lengths), L, task)
    sizes = _read_sweep(spec.table("sweep"))
    _check_work(spec, sensor.rays, len(controllers), timing, sizes)
    return Scenario(
        lengths=lengths, task=task, q0=q0, obstacles=obstacles, sensor=sensor,
        controllers=controllers, dt=timing.dt, T=timing.T, dq_max=timing.dq_max,
        stuck_window=timing.stuck_window, stuck_distance=timing.stuck_distance,
        episodes=sizes.episodes, seed=sizes.seed, chunk=sizes.chunk,
        quick_episodes=sizes.quick_episodes, solve_episodes=sizes.solve_episodes,
        elbow=elbow, start=start,
    )


# ------------------------------------------------------------------------------------------
# value readers
# ------------------------------------------------------------------------------------------
def _read_values(table: Table, key: str, length: int | None = None,
                 default: tuple[float, ...] | None = None) -> tuple[float, ...]:
    """Read an array of numbers or expressions of the ``[params]`` symbols."""
    if default is not None and key not in table:
        return default
    values = []
    for i, expr in enumerate(table.expr_vector(key, length=length)):
        value = table.spec.numeric(expr)
        label = f"{table.where(key)}[{i}]"
        if value.free_symbols:
            names = ", ".join(sorted(map(str, value.free_symbols)))
            raise table.error((key, i), f"{label} must be a number, got an expression in "
                              f"{names} without a value in [params]")
        try:
            number = float(value)
        except (TypeError, ValueError, OverflowError):
            raise table.error((key, i), f"{label} must be a real number, got {value}") from None
        if not math.isfinite(number):
            raise table.error((key, i), f"{label} must be finite, got {number}")
        values.append(number)
    return tuple(values)


def _read_point(table: Table, key: str, default: tuple[float, float] | None = None
                ) -> tuple[float, float]:
    """Read a pair ``[x, y]`` of numbers or expressions."""
    x, y = _read_values(table, key, 2, default)
    return (x, y)


def _read_choice(table: Table, key: str, choices: tuple[Choice, ...],
                 default: Choice | None = None) -> Choice:
    """Read a string that must be one of ``choices``; return it as that choice."""
    if default is None:
        value = table.string(key, choices=choices)
    else:
        value = table.string(key, default, choices=choices)
    return choices[choices.index(value)]


def _param_value(spec: Spec, name: str, default: float) -> float:
    """Return the ``[params]`` value of the symbol ``name``, or ``default``."""
    symbol = spec.symbols.get(name)
    return float(spec.params.get(symbol, default)) if symbol is not None else default


# ------------------------------------------------------------------------------------------
# sections
# ------------------------------------------------------------------------------------------
def _check_sections(spec: Spec) -> None:
    """Refuse a spec of another kind and top-level keys this kind does not read."""
    if spec.kind != "obstacle-avoidance":
        raise SpecError(f"expected a spec of kind 'obstacle-avoidance', got {spec.kind!r}",
                        spec.source)
    allowed = COMMON_KEYS + ("robot",) + SECTIONS
    extra = [k for k in spec.data if k not in allowed]
    if extra:
        raise spec.error((extra[0],), f"unknown section or key {extra[0]!r} for kind "
                         f"obstacle-avoidance (expected: {', '.join(SECTIONS)})")


def _read_lengths(spec: Spec) -> tuple[float, ...]:
    """Read the link lengths [m] of ``[[robot.planar]]`` (default: three links of length L)."""
    robot = spec.table("robot")
    if not robot.data:
        L = _param_value(spec, "L", 1.0)
        return (L, L, L)
    rows = robot.tables("planar")
    if not rows:
        raise robot.error(None, "obstacle-avoidance needs a planar chain: [[robot.planar]] rows "
                          "(joint = \"R\", length = ...)")
    lengths = []
    for row in rows:
        row.check_keys(PLANAR_KEYS)
        if row.string("joint", "R", choices=["R", "P"]) != "R":
            raise row.error("joint", "obstacle-avoidance supports revolute joints only "
                            "(joint = \"R\"), got \"P\"")
        if "length" not in row:
            raise row.error(None, "missing required key 'length' in [[robot.planar]]")
        lengths.append(row.value("length", positive=True))
    if len(lengths) < 3:
        raise robot.error("planar", f"the arm must be redundant for a 2-D task: at least 3 "
                          f"joints are expected, got {len(lengths)}")
    return tuple(lengths)


def _read_task(table: Table, lengths: tuple[float, ...], L: float) -> Task:
    """Read the path A -> B of ``[task]`` and check that it is reachable."""
    table.check_keys(TASK_KEYS)
    A = _read_point(table, "A", (2.0 * L, 1.5 * L))
    B = _read_point(table, "B", (-2.0 * L, 1.5 * L))
    task = Task(A, B, table.value("v", 0.5 * L, positive=True),
                table.value("tolerance", 0.02 * L, positive=True))
    if task.length <= 0:
        raise table.error("B", "[task] A and B must differ")
    reach = sum(lengths)
    for key, point in (("A", A), ("B", B)):
        if np.hypot(*point) >= reach:
            raise table.error(key, f"[task] {key} = {list(point)} is out of reach "
                              f"(|{key}| = {np.hypot(*point):.3g} >= {reach:.3g})")
    return task


def _read_start(table: Table, lengths: tuple[float, ...], task: Task
                ) -> tuple[tuple[float, ...], str, str]:
    """Read the start configuration q0 [rad] at A: given, or by the rule ``start``.

    ``start = "radial"`` (default): the last link at ``phi`` (radial by default), the rest
    a 2R arm with ``elbow`` (middle links straight); ``"uniform"``: the last link at
    ``phi``, the links before it with equal relative angles; ``"arc"``: every relative
    angle after the first equal (:func:`~armkit.sim.avoidance.scenario.uniform_bend`),
    bent to the ``elbow`` side. Returns q0, the elbow and the rule (``"q0"`` when given).
    """
    A = task.A
    elbow = table.string("elbow", "up", choices=["up", "down"])
    if "q0" in table:
        q0 = np.array(_read_values(table, "q0", len(lengths)))
        tip = chain_points(q0, np.array(lengths))[-1]
        if np.hypot(*(tip - A)) > 1e-6 * sum(lengths):
            raise table.error("q0", f"[task] q0 puts the end effector at "
                              f"{tip.round(4).tolist()}, not at A = {list(A)}")
        return tuple(float(v) for v in q0), elbow, "q0"
    rule = _read_choice(table, "start", START_RULES, "radial")
    if rule == "arc":
        if "phi" in table:
            raise table.error("phi", "[task] phi is the last link's angle; start = \"arc\" "
                              "bends every link (omit phi, or use start = \"uniform\")")
        solved = uniform_bend(lengths, np.array(A), elbow)
        if solved is None:
            raise table.error("start", f"[task] no uniform bend of the links reaches A = "
                              f"{list(A)}; give q0")
        return tuple(float(v) for v in solved), elbow, rule
    phi = table.value("phi", float(np.arctan2(A[1], A[0])))
    if rule == "uniform":
        solved = uniform_bend(lengths, np.array(A), elbow, phi)
    else:
        solved = start_configuration(lengths, np.array(A), phi, elbow)
    if solved is None:
        raise table.error("phi", f"[task] A = {list(A)} cannot be reached with the last "
                          f"link at phi = {phi:.4g} rad; give another phi or q0")
    return tuple(float(v) for v in solved), elbow, rule


def _read_obstacle_section(spec: Spec, L: float) -> ObstacleSpace:
    """Read ``[obstacle]`` (one case or a distribution) or ``[[obstacles]]`` (explicit cases)."""
    if "obstacles" not in spec.data:
        return _read_obstacles(spec.table("obstacle"), L)
    rows = spec.table().tables("obstacles")
    if "obstacle" in spec.data:
        raise spec.error(("obstacles",), "give either [obstacle] or [[obstacles]] rows, "
                         "not both")
    if not rows or len(rows) > MAX_OBSTACLES:
        raise spec.error(("obstacles",), f"[[obstacles]] needs 1 to {MAX_OBSTACLES} rows, got "
                         f"{len(rows)}")
    cases = []
    for row in rows:
        row.check_keys(CASE_KEYS)
        if "center" not in row:
            raise row.error(None, "missing required key 'center' in [[obstacles]]")
        cases.append((_read_point(row, "center"),
                      row.value("radius", 0.25 * L, positive=True),
                      _read_point(row, "velocity", (0.0, 0.0))))
    first = cases[0]
    return ObstacleSpace(first[0], (first[1], first[1]), None, velocity=first[2],
                         cases=tuple(cases))


def _read_obstacles(table: Table, L: float) -> ObstacleSpace:
    """Read one obstacle (``center``) or the distribution of ``[obstacle]``."""
    table.check_keys(OBSTACLE_KEYS)
    if "center" in table and "rho" in table:
        raise table.error("rho", "[obstacle] give either center (one case) or rho "
                          "(a distribution), not both")
    if isinstance(table.raw("radius", 0.25 * L), list):
        radius = _read_point(table, "radius")
    else:
        r = table.value("radius", 0.25 * L, positive=True)
        radius = (r, r)
    if not 0 < radius[0] <= radius[1]:
        raise table.error("radius", f"[obstacle] radius must be 0 < min <= max, got "
                          f"{list(radius)}")
    if "center" in table:
        for key in ("count", "speed", "heading"):
            if key in table:
                raise table.error(key, f"[obstacle] {key} describes a distribution (rho = "
                                  "[min, max]); for explicit obstacles use [[obstacles]] rows")
        return ObstacleSpace(_read_point(table, "center"), radius, None,
                             velocity=_read_point(table, "velocity", (0.0, 0.0)))
    if "velocity" in table:
        raise table.error("velocity", "[obstacle] velocity is for one case (center = ...); "
                          "a distribution takes speed = [min, max] and heading")
    rho = _read_point(table, "rho", (L, 3.0 * L))
    if not 0 <= rho[0] <= rho[1]:
        raise table.error("rho", f"[obstacle] rho must be 0 <= min <= max, got {list(rho)}")
    return ObstacleSpace(None, radius, rho, count=_read_count(table),
                         speed=_read_speed(table),
                         heading=_read_choice(table, "heading", HEADINGS, "any"))


def _read_count(table: Table) -> tuple[int, int]:
    """Read ``count = k`` or ``count = [min, max]`` (obstacles per episode)."""
    if isinstance(table.raw("count", 1), list):
        raw = table.raw("count")
        if (len(raw) != 2 or not all(isinstance(v, int) and not isinstance(v, bool)
                                     for v in raw)):
            raise table.error("count", "[obstacle] count must be an integer or a pair of "
                              f"integers [min, max], got {raw!r}")
        low, high = int(raw[0]), int(raw[1])
    else:
        low = high = table.integer("count", 1, minimum=1, maximum=MAX_OBSTACLES)
    if not 1 <= low <= high <= MAX_OBSTACLES:
        raise table.error("count", f"[obstacle] count must be 1 <= min <= max <= "
                          f"{MAX_OBSTACLES}, got [{low}, {high}]")
    return (low, high)


def _read_speed(table: Table) -> tuple[float, float] | None:
    """Read ``speed = v`` or ``speed = [min, max]`` [m/s] (None: static obstacles)."""
    if "speed" not in table:
        if "heading" in table:
            raise table.error("heading", "[obstacle] heading needs speed = [min, max]")
        return None
    if isinstance(table.raw("speed"), list):
        speed = _read_point(table, "speed")
    else:
        v = table.value("speed", nonnegative=True)
        speed = (v, v)
    if not 0 <= speed[0] <= speed[1]:
        raise table.error("speed", f"[obstacle] speed must be 0 <= min <= max, got "
                          f"{list(speed)}")
    return speed if speed[1] > 0 else None


def _read_sensor(table: Table, L: float) -> ProximitySensor:
    """Read the end-effector sensor of ``[sensor]``."""
    table.check_keys(SENSOR_KEYS)
    return ProximitySensor(table.value("range", 1.5 * L, positive=True),
                           table.integer("rays", 120, minimum=4, maximum=MAX_RAYS),
                           table.value("noise", 0.0, nonnegative=True))


def _read_controllers(spec: Spec, L: float) -> tuple[AvoidanceController, ...]:
    """Read the ``[[controllers]]`` rows (default: one of each scheme), with distinct names."""
    rows = spec.table().tables("controllers") if "controllers" in spec.data else []
    if not rows:
        return tuple(_default_controller(s, L) for s in SCHEMES)
    controllers: list[AvoidanceController] = []
    names: set[str] = set()
    for row in rows:
        controller = _read_controller(row, L)
        if controller.name in names:
            raise row.error("label", f"two controllers are named {controller.name!r}: give "
                            "each a distinct label = \"...\"")
        names.add(controller.name)
        controllers.append(controller)
    return tuple(controllers)


def _default_controller(scheme: Scheme, L: float) -> AvoidanceController:
    """Return the scheme at its defaults (what ``[[controllers]]`` omitted compares)."""
    own = SCHEME_DEFAULTS.get(scheme, {})
    return AvoidanceController(
        scheme, epsilon=own.get("epsilon", 0.1) * L, activation=own.get("activation", 0.3) * L,
        alpha=0.5, k_avoid=1.0, mu=own.get("mu", 0.1), gamma=own.get("gamma", 5.0),
        smoothing=0.05 * L, look_reach=1.3 * L, goal_side=0.3 * L)


def _read_controller(row: Table, L: float) -> AvoidanceController:
    """Read one ``[[controllers]]`` row."""
    row.check_keys(CONTROLLER_KEYS)
    scheme = _read_choice(row, "name", SCHEMES)
    own = SCHEME_DEFAULTS.get(scheme, {})
    label = row.string("label", "")
    epsilon = row.value("epsilon", own.get("epsilon", 0.1) * L, positive=True)
    controller = AvoidanceController(
        scheme=scheme, label=label,
        clearance=_read_choice(row, "clearance", CLEARANCE_KINDS, "skeleton"),
        epsilon=epsilon, alpha=row.value("alpha", 1.0, positive=True),
        Kp=tuple(map(tuple, row.gains("Kp", 2) if "Kp" in row else 5.0 * np.eye(2))),
        activation=row.value("activation", own["activation"] * L if "activation" in own
                             else 3.0 * epsilon, positive=True),
        k_avoid=row.value("k_avoid", 1.0, positive=True),
        gamma=row.value("gamma", own.get("gamma", 5.0), positive=True),
        mu=row.value("mu", own.get("mu", 0.1), positive=True),
        constraints=row.integer("constraints", 3, minimum=1, maximum=6),
        smoothing=row.value("smoothing", 0.05 * L, positive=True),
        horizon=row.value("horizon", 1.0, positive=True),
        horizon_steps=row.integer("horizon_steps", 4, minimum=1, maximum=20),
        side=_read_choice(row, "side", SIDES, "base"),
        look=row.value("look", 0.0, nonnegative=True),
        look_reach=row.value("look_reach", 1.3 * L, positive=True),
        manipulability=row.value("manipulability", 0.0, nonnegative=True),
        escape=row.value("escape", 0.5, nonnegative=True),
        clearance_steps=row.integer("clearance_steps", 2, minimum=0, maximum=20),
        goal_side=row.value("goal_side", 0.3 * L, nonnegative=True),
        stop_at_goal=row.boolean("stop_at_goal", True))
    if controller.activation <= controller.epsilon:
        raise row.error("activation", f"activation ({controller.activation:g}) must be "
                        f"larger than epsilon ({controller.epsilon:g})")
    Kp = np.array(controller.Kp)
    if np.any(np.linalg.eigvalsh(0.5 * (Kp + Kp.T)) <= 0):
        raise row.error("Kp", "Kp must be positive definite")
    return controller


class _Timing(NamedTuple):
    """The settings of ``[simulate]``."""

    dt: float
    T: float
    dq_max: tuple[float, ...]
    stuck_window: float
    stuck_distance: float


def _read_timing(table: Table, n: int, L: float, task: Task) -> _Timing:
    """Read sample period, duration, velocity limits and the stuck test of ``[simulate]``."""
    table.check_keys(SIMULATE_KEYS)
    dt = table.value("dt", 0.01, positive=True)
    T = table.value("T", 1.5 * task.duration, positive=True)
    if T / dt > 1e6:
        raise table.error("dt", f"[simulate] T/dt = {T / dt:.3g} steps is too many (at most "
                          "1e6)")
    if "dq_max" in table and isinstance(table.raw("dq_max"), list):
        dq_max = _read_values(table, "dq_max", n)
        if min(dq_max) <= 0:
            raise table.error("dq_max", "[simulate] dq_max entries must be > 0")
    else:
        dq_max = (table.value("dq_max", 2.0, positive=True),) * n
    return _Timing(dt, T, dq_max, table.value("stuck_window", 2.0, positive=True),
                   table.value("stuck_distance", 0.02 * L, positive=True))


def _check_work(spec: Spec, rays: int, controllers: int, timing: _Timing,
                sizes: _SweepSizes) -> None:
    """Refuse a solve-time sweep over :data:`SOLVE_WORK_LIMIT`, or chunks over memory."""
    sweep = spec.table("sweep")
    work = work_estimate(timing.T, timing.dt, rays, controllers, sizes.solve_episodes)
    if work > SOLVE_WORK_LIMIT:
        raise sweep.error("solve_episodes" if "solve_episodes" in sweep else None,
                          f"the sweep inside armkit solve would take {work:.3g} ray-steps "
                          f"(solve_episodes {sizes.solve_episodes} x T/dt "
                          f"{math.ceil(timing.T / timing.dt)} x rays {rays} x controllers "
                          f"{controllers}; expected at most {SOLVE_WORK_LIMIT:.0e}, about 5 "
                          "minutes): lower solve_episodes or T/dt, or use armkit sweep")
    if sizes.chunk * rays > MAX_CHUNK_RAYS:
        raise sweep.error("chunk" if "chunk" in sweep else None,
                          f"[sweep] chunk {sizes.chunk} x [sensor] rays {rays} = "
                          f"{sizes.chunk * rays:.3g} is too much memory per batch (expected "
                          f"at most {MAX_CHUNK_RAYS:.0e}): lower chunk")


class _SweepSizes(NamedTuple):
    """The settings of ``[sweep]``."""

    episodes: int
    seed: int
    chunk: int
    quick_episodes: int
    solve_episodes: int


def _read_sweep(table: Table) -> _SweepSizes:
    """Read the episode counts, seed and chunk size of ``[sweep]``."""
    table.check_keys(SWEEP_KEYS)
    return _SweepSizes(
        episodes=table.integer("episodes", 1000, minimum=1, maximum=MAX_EPISODES),
        seed=table.integer("seed", 0, minimum=0, maximum=2**63 - 1),
        chunk=table.integer("chunk", 1000, minimum=1, maximum=1_000_000),
        quick_episodes=table.integer("quick_episodes", 200, minimum=1,
                                     maximum=MAX_QUICK_EPISODES),
        solve_episodes=table.integer("solve_episodes", 1000, minimum=1,
                                     maximum=MAX_SOLVE_EPISODES))
