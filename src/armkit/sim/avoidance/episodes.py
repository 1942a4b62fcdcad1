r"""Obstacle-avoidance episodes: a batched simulator and a one-episode reference.

A sampled control loop at period ``dt``: at each sample the true robot–obstacle
clearance is checked (collision), then arrival at B, lack of progress (stuck) and the
time limit; otherwise the sensor reads, the controller updates its obstacle estimate,
computes :math:`\dot q` and holds it for one period (zero-order hold, so the joint
motion :math:`q_{k+1} = q_k + \dot q_k\,dt` is exact).

:func:`simulate_batch` steps every episode of a batch together, all arrays carrying the
episode as their leading axis, and drops finished episodes as it goes.
:func:`simulate_episode` runs one episode with plain control flow and can record its
trajectory. Both call the same kernels (:func:`_sample`), which are elementwise or
reduce along fixed per-episode axes only, so they produce the same metrics
(:class:`~armkit.sim.avoidance.metrics.EpisodeMetrics`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from armkit.control.avoidance import AvoidanceController, Context, compute_command
from armkit.control.predictive import STATE_SIZE
from armkit.sim.avoidance.metrics import (
    COLLISION,
    STUCK,
    SUCCESS,
    TIMEOUT,
    EpisodeMetrics,
    empty_metrics,
)
from armkit.sim.avoidance.scenario import Obstacles, Scenario, sample_obstacles
from armkit.world.clearance import obstacles_link_clearances, skeleton_clearance_value
from armkit.world.geometry import point_segment_distance
from armkit.world.kinematics import chain_points, end_effector_jacobian
from armkit.world.sensor import Readings, counter_key, empty_memory, estimate_obstacle
from armkit.world.sensor_kernel import (
    MOTION_SIZE,
    estimate_moving_obstacle,
    sense_and_remember_many,
)


@dataclass
class _State:
    """The live episodes of a batch (leading axis = live episode)."""

    slot: np.ndarray          # position in the output arrays
    episode: np.ndarray       # episode index
    key: np.ndarray           # noise key of the episode (counter_key)
    center: np.ndarray        # (m, K, 2) true centres at t = 0
    radius: np.ndarray        # (m, K) true radii (0: absent)
    velocity: np.ndarray      # (m, K, 2) true velocities
    q: np.ndarray
    memory: np.ndarray        # (m, K, 11) the static circle fits' sums, per obstacle
    motion: np.ndarray        # (m, K, MOTION_SIZE) the moving fits' sums (K x 0 if static)
    prev_dq: np.ndarray
    prev_mode: np.ndarray
    switches: np.ndarray
    sum_e2: np.ndarray
    samples: np.ndarray
    max_e: np.ndarray
    far_max: np.ndarray
    avoid_max: np.ndarray
    ever_active: np.ndarray
    min_clear: np.ndarray
    max_jump: np.ndarray
    jump_switch: np.ndarray
    jump_smooth: np.ndarray
    max_dq: np.ndarray
    avoid_steps: np.ndarray
    mark: np.ndarray
    mark_time: np.ndarray
    blind: np.ndarray
    est_center: np.ndarray    # the controller's obstacle estimates (updated when sensing),
    est_radius: np.ndarray    # (m, K, 2), (m, K), (m, K), (m, K, 2); centres at t = 0
    est_known: np.ndarray
    est_velocity: np.ndarray
    law_state: np.ndarray     # the controller's memory (predictive: its last parameters)

    def keep(self, keep: np.ndarray) -> "_State":
        return _State(**{k: v[keep] for k, v in self.__dict__.items()})


def _initial_state(scenario: Scenario, slots: np.ndarray, episodes: np.ndarray,
                   obstacles: Obstacles) -> _State:
    m = slots.size
    n = scenario.n
    B = np.array(scenario.task.B)
    A = np.array(scenario.task.A)
    centers, radii, velocity = obstacles.every()
    K = centers.shape[1]
    motion = MOTION_SIZE if scenario.obstacles.moving else 0
    return _State(
        slot=slots, episode=episodes, key=counter_key(scenario.seed, episodes),
        center=centers[slots], radius=radii[slots], velocity=velocity[slots],
        q=np.tile(np.array(scenario.q0), (m, 1)), memory=empty_memory((m, K)),
        motion=np.zeros((m, K, motion)), prev_dq=np.zeros((m, n)), prev_mode=np.zeros(m, bool),
        switches=np.zeros(m, np.int64), sum_e2=np.zeros(m), samples=np.zeros(m),
        max_e=np.zeros(m), far_max=np.zeros(m), avoid_max=np.zeros(m),
        ever_active=np.zeros(m, bool), min_clear=np.full(m, np.inf), max_jump=np.zeros(m),
        jump_switch=np.zeros(m), jump_smooth=np.zeros(m), max_dq=np.zeros(m),
        avoid_steps=np.zeros(m), mark=np.full(m, float(np.hypot(*(A - B)))),
        mark_time=np.zeros(m), blind=np.zeros(m, bool), est_center=np.zeros((m, K, 2)),
        est_radius=np.zeros((m, K)), est_known=np.zeros((m, K), bool),
        est_velocity=np.zeros((m, K, 2)), law_state=np.zeros((m, STATE_SIZE)))


class Sample(NamedTuple):
    """What one control sample computed (for recording)."""

    points: np.ndarray
    true_clearance: np.ndarray
    status: np.ndarray          # -1 = continue, else the end status
    dq: np.ndarray | None
    mode: np.ndarray | None
    estimate_clearance: np.ndarray | None     # only with want_readings
    readings: Readings | None                 # only with want_readings
    path_error: np.ndarray


def _sample(scenario: Scenario, controller: AvoidanceController, s: _State, k: int,
            want_readings: bool = False) -> Sample:
    """One control sample for every live episode; updates ``s`` in place."""
    t = k * scenario.dt
    P = chain_points(s.q, np.array(scenario.lengths))
    p = P[:, -1, :]
    centers = _true_centers(scenario, s, t)
    true_each = np.stack([skeleton_clearance_value(P, centers[:, j], s.radius[:, j])
                          for j in range(centers.shape[1])], axis=-1)
    true_H = true_each.min(axis=-1)
    e = _update_path_metrics(scenario, s, p, true_H)
    status = _end_status(scenario, s, p, true_H, k)
    live = status < 0
    if not live.any():
        return Sample(P, true_H, status, None, None, None, None, e)
    readings = _sense(scenario, controller, s, p, centers, true_each, live, k, want_readings)
    moving = scenario.obstacles.moving
    est_now = s.est_center + s.est_velocity * t if moving else s.est_center
    velocity = s.est_velocity if moving else None
    links = obstacles_link_clearances(P, est_now, s.est_radius, controller.clearance,
                                      known=s.est_known, velocity=velocity)
    p_d, v_d = scenario.task.desired(np.full(s.q.shape[0], t))
    context = None
    if controller.scheme in ("predictive", "neo"):
        context = Context(s.q, np.array(scenario.lengths), np.array(scenario.task.A),
                          np.array(scenario.task.B), est_now, s.est_radius, s.est_known,
                          s.prev_dq, s.law_state, scenario.dt, velocity)
    command = compute_command(controller, end_effector_jacobian(P), p, p_d, v_d, links,
                              np.array(scenario.dq_max), context)
    if command.state is not None:
        s.law_state = command.state
    _apply_command(scenario, s, command.dq, command.mode, e, live, k)
    estimate_H = links.H.min(axis=-1) if want_readings else None  # only recorded
    return Sample(P, true_H, status, command.dq, command.mode, estimate_H, readings, e)


def _true_centers(scenario: Scenario, s: _State, t: float) -> np.ndarray:
    """Return the true obstacle centres at time ``t``, shape (m, K, 2)."""
    return s.center + s.velocity * t if scenario.obstacles.moving else s.center


def _update_path_metrics(scenario: Scenario, s: _State, p: np.ndarray, true_H: np.ndarray
                         ) -> np.ndarray:
    """Add this sample's path error and clearance to ``s``; return the path error [m]."""
    A, B = np.array(scenario.task.A), np.array(scenario.task.B)
    e = point_segment_distance(p, A, B).distance
    s.sum_e2 += e * e
    s.samples += 1.0
    s.max_e = np.maximum(s.max_e, e)
    s.far_max = np.where(s.ever_active, s.far_max, np.maximum(s.far_max, e))
    s.min_clear = np.minimum(s.min_clear, true_H)
    return e


def _end_status(scenario: Scenario, s: _State, p: np.ndarray, true_H: np.ndarray, k: int
                ) -> np.ndarray:
    """Status of each episode at sample ``k``: -1 to go on, else how it ended.

    Updates the progress mark of ``s`` (the distance to B last improved upon).
    """
    t = k * scenario.dt
    B = scenario.task.B
    to_goal = np.hypot(p[:, 0] - B[0], p[:, 1] - B[1])
    progressed = to_goal < s.mark - scenario.stuck_distance
    s.mark = np.where(progressed, to_goal, s.mark)
    s.mark_time = np.where(progressed, t, s.mark_time)
    status = np.full(s.q.shape[0], -1, dtype=np.int64)
    status = np.where(t - s.mark_time > scenario.stuck_window, STUCK, status)
    status = np.where((status < 0) & (k >= scenario.steps), TIMEOUT, status)
    status = np.where(to_goal <= scenario.task.tolerance, SUCCESS, status)
    return np.where(true_H <= 0.0, COLLISION, status)


def _sense(scenario: Scenario, controller: AvoidanceController, s: _State, p: np.ndarray,
           centers: np.ndarray, true_each: np.ndarray, live: np.ndarray, k: int,
           want_readings: bool) -> Readings | None:
    """Read the sensor where a true obstacle is within range; update the estimates of ``s``.

    ``centers`` (m, K, 2) are the true centres now, ``true_each`` (m, K) the true skeleton
    clearance to each. Returns the readings when ``want_readings`` (and something was in
    range).
    """
    sensor = scenario.sensor
    gap = (np.hypot(centers[..., 0] - p[:, None, 0], centers[..., 1] - p[:, None, 1])
           - s.radius)
    near = gap <= sensor.range
    in_range = live & np.any(near, axis=-1)
    s.blind |= live & np.any(~near & (true_each <= controller.epsilon), axis=-1)
    if not in_range.any():
        return None
    idx = np.nonzero(in_range)[0]
    memory, motion = s.memory[idx], s.motion[idx]
    space = scenario.obstacles
    found = sense_and_remember_many(sensor, p[idx], centers[idx], s.radius[idx], memory,
                                    counters=(s.key[idx], k), readings=want_readings,
                                    motion=motion if space.moving else None,
                                    time=k * scenario.dt)
    s.memory[idx] = memory
    if space.moving:
        s.motion[idx] = motion
        moving = estimate_moving_obstacle(memory, motion, 0.0, space.radius_bound,
                                          space.speed_bound)
        s.est_center[idx], s.est_radius[idx] = moving.center, moving.radius
        s.est_known[idx], s.est_velocity[idx] = moving.known, moving.velocity
    else:
        estimate = estimate_obstacle(memory, space.radius_bound)
        s.est_center[idx], s.est_radius[idx] = estimate.center, estimate.radius
        s.est_known[idx] = estimate.known
    return found[0] if found is not None else None


def _apply_command(scenario: Scenario, s: _State, dq: np.ndarray, mode: np.ndarray,
                   e: np.ndarray, live: np.ndarray, k: int) -> None:
    """Record the command's jumps and mode in ``s`` and move the live episodes by ``dq dt``."""
    if k > 0:
        jump = np.max(np.abs(dq - s.prev_dq), axis=-1)
        switched = mode != s.prev_mode
        s.switches += (switched & live)
        s.max_jump = np.maximum(s.max_jump, np.where(live, jump, 0.0))
        s.jump_switch = np.maximum(s.jump_switch, np.where(live & switched, jump, 0.0))
        s.jump_smooth = np.maximum(s.jump_smooth, np.where(live & ~switched, jump, 0.0))
    s.ever_active |= mode & live
    s.avoid_max = np.where(mode & live, np.maximum(s.avoid_max, e), s.avoid_max)
    s.avoid_steps += mode & live
    s.max_dq = np.maximum(s.max_dq, np.where(live, np.max(np.abs(dq), axis=-1), 0.0))
    s.prev_dq = dq
    s.prev_mode = mode
    s.q = s.q + np.where(live[:, None], dq, 0.0) * scenario.dt


def _finish(out: dict[str, np.ndarray], s: _State, ended: np.ndarray, status: np.ndarray,
            t: float, dt: float) -> None:
    slots = s.slot[ended]
    out["status"][slots] = status[ended]
    out["end_time"][slots] = t
    out["completion_time"][slots] = np.where(status[ended] == SUCCESS, t, np.nan)
    out["path_error_rms"][slots] = np.sqrt(s.sum_e2[ended] / s.samples[ended])
    out["path_error_max"][slots] = s.max_e[ended]
    out["path_error_far_max"][slots] = s.far_max[ended]
    out["path_error_avoid_max"][slots] = np.where(s.avoid_steps[ended] > 0,
                                                  s.avoid_max[ended], np.nan)
    out["min_clearance"][slots] = s.min_clear[ended]
    out["switches"][slots] = s.switches[ended]
    out["max_dq_jump"][slots] = s.max_jump[ended]
    out["max_dq_jump_at_switch"][slots] = s.jump_switch[ended]
    out["max_dq_jump_smooth"][slots] = s.jump_smooth[ended]
    out["max_dq"][slots] = s.max_dq[ended]
    out["avoid_time"][slots] = s.avoid_steps[ended] * dt
    out["blind_near"][slots] = s.blind[ended]
    out["sensed"][slots] = np.any(s.memory[ended, :, 2] > 0, axis=-1)


def simulate_batch(scenario: Scenario, controller: AvoidanceController,
                   episodes: np.ndarray | Sequence[int], obstacles: Obstacles | None = None
                   ) -> EpisodeMetrics:
    """Simulate many episodes together.

    Parameters
    ----------
    scenario : Scenario
    controller : AvoidanceController
    episodes : array-like of int, shape (E,)
        Episode indices (their obstacles come from :func:`sample_obstacles`).
    obstacles : Obstacles, optional
        Override the sampled obstacles (same length as ``episodes``).

    Returns
    -------
    EpisodeMetrics
        Excluded episodes have status 4 and NaN metrics.
    """
    index = np.asarray(episodes, dtype=np.int64)
    if obstacles is None:
        obstacles = sample_obstacles(scenario, index)
    out = empty_metrics(index.size)
    slots = np.nonzero(~obstacles.excluded)[0]
    s = _initial_state(scenario, slots, index[slots], obstacles)
    for k in range(scenario.steps + 1):
        if s.slot.size == 0:
            break
        sample = _sample(scenario, controller, s, k)
        ended = sample.status >= 0
        if ended.any():
            _finish(out, s, ended, sample.status, k * scenario.dt, scenario.dt)
            s = s.keep(~ended)
    return EpisodeMetrics(**out)


class Trajectory(NamedTuple):
    """A recorded episode (``K`` samples).

    Attributes
    ----------
    t : ndarray, shape (K,)
    q : ndarray, shape (K, n)
    points : ndarray, shape (K, n + 1, 2)
    dq : ndarray, shape (K, n)
        Command held after each sample (zeros at the last one).
    mode : ndarray of bool, shape (K,)
    true_clearance, estimate_clearance, path_error : ndarray, shape (K,)
    sensed : list of ndarray
        The points the sensor returned at each sample, each (m_k, 2).
    center, radius :
        The true (first) obstacle, at t = 0.
    centers, radii, velocity : ndarray, shapes (K, 2), (K,), (K, 2), optional
        Every true obstacle (absent ones have radius 0): centres at t = 0 and velocities.
    """

    t: np.ndarray
    q: np.ndarray
    points: np.ndarray
    dq: np.ndarray
    mode: np.ndarray
    true_clearance: np.ndarray
    estimate_clearance: np.ndarray
    path_error: np.ndarray
    sensed: list[np.ndarray]
    center: np.ndarray
    radius: float
    centers: np.ndarray | None = None
    radii: np.ndarray | None = None
    velocity: np.ndarray | None = None

    def obstacles_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the present obstacles' centres (k, 2) and radii (k,) at time ``t``."""
        if self.centers is None or self.radii is None:
            return self.center[None], np.array([self.radius])
        v = np.zeros(self.centers.shape) if self.velocity is None else self.velocity
        present = self.radii > 0
        return (self.centers + v * t)[present], self.radii[present]


def simulate_episode(scenario: Scenario, controller: AvoidanceController, episode: int,
                     obstacles: Obstacles | None = None, record: bool = False
                     ) -> tuple[EpisodeMetrics, Trajectory | None]:
    """Simulate one episode; optionally record its trajectory.

    Parameters
    ----------
    scenario : Scenario
    controller : AvoidanceController
    episode : int
        Episode index (its obstacle comes from :func:`sample_obstacles`, its sensor noise
        from the index too).
    obstacles : Obstacles, optional
        A one-entry override of the sampled obstacle.
    record : bool
        Also return the :class:`Trajectory`.

    Returns
    -------
    metrics : EpisodeMetrics
        One entry.
    trajectory : Trajectory or None
        None unless ``record`` (and None for an excluded episode).
    """
    if obstacles is None:
        obstacles = sample_obstacles(scenario, [episode])
    out = empty_metrics(1)
    if obstacles.excluded[0]:
        return EpisodeMetrics(**out), None
    s = _initial_state(scenario, np.array([0]), np.array([episode], dtype=np.int64), obstacles)
    recorder = _Recorder()
    for k in range(scenario.steps + 1):
        q_before = s.q[0].copy()
        sample = _sample(scenario, controller, s, k, want_readings=record)
        if record:
            recorder.add(k * scenario.dt, q_before, sample, scenario.n)
        if sample.status[0] >= 0:
            _finish(out, s, np.array([True]), sample.status, k * scenario.dt, scenario.dt)
            break
    trajectory = recorder.trajectory(obstacles) if record else None
    return EpisodeMetrics(**out), trajectory


class _Recorder:
    """The samples of one episode, appended as they come (for :class:`Trajectory`)."""

    def __init__(self) -> None:
        self.columns: dict[str, list] = {k: [] for k in ("t", "q", "points", "dq", "mode",
                                                         "true", "est", "e")}
        self.sensed: list[np.ndarray] = []

    def add(self, t: float, q: np.ndarray, sample: Sample, n: int) -> None:
        """Append the sample at time ``t`` taken at joint angles ``q`` (shape (n,))."""
        rec = self.columns
        rec["t"].append(t)
        rec["q"].append(q)
        rec["points"].append(sample.points[0])
        rec["true"].append(sample.true_clearance[0])
        rec["e"].append(sample.path_error[0])
        if (sample.status[0] >= 0 or sample.dq is None or sample.mode is None
                or sample.estimate_clearance is None):  # the episode ended here
            rec["dq"].append(np.zeros(n))
            rec["mode"].append(False)
            rec["est"].append(np.nan)
            self.sensed.append(np.zeros((0, 2)))
            return
        rec["dq"].append(sample.dq[0])
        rec["mode"].append(bool(sample.mode[0]))
        rec["est"].append(sample.estimate_clearance[0])
        r = sample.readings
        self.sensed.append(r.points[0][r.hit[0]] if r is not None else np.zeros((0, 2)))

    def trajectory(self, obstacles: Obstacles) -> Trajectory:
        """Return the recorded samples with the episode's true obstacle."""
        rec = {k: np.array(v) for k, v in self.columns.items()}
        centers, radii, velocity = obstacles.every()
        return Trajectory(rec["t"], rec["q"], rec["points"], rec["dq"], rec["mode"],
                          rec["true"], rec["est"], rec["e"], self.sensed, obstacles.center[0],
                          float(obstacles.radius[0]), centers[0], radii[0], velocity[0])

