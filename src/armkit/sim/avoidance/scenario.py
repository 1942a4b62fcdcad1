"""The obstacle-avoidance scenario: robot, task, obstacles, sensor, controllers.

A :class:`Scenario` is read from a spec by
:func:`armkit.kinds.obstacle_avoidance.read_scenario`. :func:`sample_obstacles` draws
episode ``i``'s obstacle from ``numpy.random.default_rng([seed, i])`` only, so every
engine and every chunking of a sweep sees the same obstacles;
:func:`representative_obstacle` is the one case ``armkit solve`` records and draws.
See ``docs/obstacle-avoidance.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from armkit.control.avoidance import AvoidanceController
from armkit.world.clearance import compute_clearance
from armkit.world.kinematics import chain_points
from armkit.world.sensor import ProximitySensor

MAX_EPISODES = 10_000_000
"""Most episodes of ``[sweep] episodes`` and ``armkit sweep --episodes N`` (a sweep is
chunked into the store and resumable)."""
MAX_SOLVE_EPISODES = 100_000
"""Most episodes of ``[sweep] solve_episodes`` (run inside ``armkit solve``, not resumable:
with the four built-in controllers that is 400,000 episode runs, tens of minutes at the
~360 runs/s measured in docs/obstacle-avoidance.md)."""
MAX_QUICK_EPISODES = 10_000
"""Most episodes of ``[sweep] quick_episodes`` (``--quick`` runs)."""
MAX_RAYS = 3600
"""Most rays of ``[sensor] rays`` (0.1 degree of angular resolution)."""
MAX_CHUNK_RAYS = 4_000_000
"""Most ``[sweep] chunk`` x ``[sensor] rays``: the batched simulator holds a few arrays of
that many numbers per chunk (4e6 doubles are 32 MB each)."""
SOLVE_WORK_LIMIT = 2e10
"""Most ray-steps (episodes x T/dt x rays x controllers) of the sweep inside ``armkit
solve``: about 5 minutes at the rate measured for the built-in ex1 (6e7 ray-steps/s);
the built-in ex1 needs 4e8."""
SWEEP_WORK_LIMIT = 1e12
"""Most ray-steps of ``armkit sweep`` without ``--allow-long`` (hours at the measured rate;
the built-in ex1's 10,000-episode sweep needs 6.7e9)."""


def work_estimate(T: float, dt: float, rays: int, controllers: int, episodes: int) -> float:
    """Return the ray-steps of a sweep: episodes x ceil(T/dt) x rays x controllers.

    Examples
    --------
    >>> f"{work_estimate(14.0, 0.01, 120, 4, 600):.3g}"
    '4.03e+08'
    """
    return float(episodes) * math.ceil(T / dt) * rays * controllers


@dataclass(frozen=True)
class Task:
    """The end-effector task: the straight path A -> B at constant speed.

    Attributes
    ----------
    A, B : tuple of float
        End points [m].
    speed : float
        v [m/s].
    tolerance : float
        Distance to B that counts as arrived [m].
    """

    A: tuple[float, float]
    B: tuple[float, float]
    speed: float
    tolerance: float

    @property
    def length(self) -> float:
        """|B - A| [m]."""
        return float(np.hypot(self.B[0] - self.A[0], self.B[1] - self.A[1]))

    @property
    def duration(self) -> float:
        """|B - A| / v [s]."""
        return self.length / self.speed

    def desired(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Desired position and velocity at times ``t``, shapes ``t.shape + (2,)``."""
        t = np.asarray(t, dtype=float)
        A, B = np.array(self.A), np.array(self.B)
        u = (B - A) / self.length
        s = np.minimum(t, self.duration)[..., None]
        moving = (t < self.duration)[..., None]
        return A + self.speed * s * u, np.where(moving, self.speed * u, 0.0)


ABSENT = 1e6
"""Where an absent obstacle sits (an episode with fewer obstacles than the scenario's
slots): centre (0, -ABSENT) and radius 0, never in range, never the closest [m]."""
MAX_OBSTACLES = 5
"""Most obstacles of an episode (``count``, ``[[obstacles]]`` rows)."""
HEADINGS = ("any", "path")


@dataclass(frozen=True)
class ObstacleSpace:
    """The obstacles of a spec: explicit cases (``rho`` = None) or a distribution.

    Attributes
    ----------
    center : tuple of float or None
        The single case's centre [m] (the first case's with ``cases``).
    radius : tuple of float
        ``(R, R)`` or the range ``(R_min, R_max)`` [m].
    rho : tuple of float or None
        Range of distances from the base [m] (uniform), bearing uniform in [0, 2 pi).
    count : tuple of int
        Obstacles per episode of a distribution, ``(k, k)`` or a range drawn uniformly.
    speed : tuple of float or None
        Range of obstacle speeds [m/s] (uniform); None = static.
    heading : {"any", "path"}
        Direction of motion: uniform, or towards a point drawn uniformly on A -> B.
    velocity : tuple of float
        The single case's velocity [m/s].
    cases : tuple or None
        Explicit cases ``((cx, cy), R, (vx, vy))`` of ``[[obstacles]]`` (all in one episode).
    """

    center: tuple[float, float] | None
    radius: tuple[float, float]
    rho: tuple[float, float] | None = None
    count: tuple[int, int] = (1, 1)
    speed: tuple[float, float] | None = None
    heading: str = "any"
    velocity: tuple[float, float] = (0.0, 0.0)
    cases: tuple[tuple[tuple[float, float], float, tuple[float, float]], ...] | None = None

    @property
    def radius_bound(self) -> float:
        """The largest radius an obstacle may have [m] (known to the controller)."""
        if self.cases is not None:
            return max(float(self.radius[1]), max(case[1] for case in self.cases))
        return float(self.radius[1])

    @property
    def slots(self) -> int:
        """Obstacles per episode in the simulator's arrays (the most an episode has)."""
        return len(self.cases) if self.cases is not None else int(self.count[1])

    @property
    def speed_bound(self) -> float:
        """The largest speed an obstacle may have [m/s] (known to the controller)."""
        if self.cases is not None:
            return max(float(np.hypot(*case[2])) for case in self.cases)
        if self.speed is not None:
            return float(self.speed[1])
        return float(np.hypot(*self.velocity))

    @property
    def moving(self) -> bool:
        """Whether obstacles may move (the controllers then fit a moving circle)."""
        return self.speed_bound > 0.0


@dataclass(frozen=True)
class Scenario:
    """Everything needed to simulate episodes of one spec."""

    lengths: tuple[float, ...]
    task: Task
    q0: tuple[float, ...]
    obstacles: ObstacleSpace
    sensor: ProximitySensor
    controllers: tuple[AvoidanceController, ...]
    dt: float
    T: float
    dq_max: tuple[float, ...]
    stuck_window: float
    stuck_distance: float
    episodes: int
    seed: int
    chunk: int
    quick_episodes: int
    solve_episodes: int
    elbow: str = "up"
    start: str = "radial"

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.lengths)

    @property
    def steps(self) -> int:
        """Number of control samples in ``T``."""
        return int(round(self.T / self.dt))

    def controller(self, name: str) -> AvoidanceController:
        """Return the controller labelled ``name``."""
        for controller in self.controllers:
            if controller.name == name:
                return controller
        raise KeyError(name)


class Obstacles(NamedTuple):
    """Obstacles of a set of episodes.

    Attributes
    ----------
    center : ndarray, shape (E, 2)
        The first obstacle of each episode (recorded in the store and the maps).
    radius : ndarray, shape (E,)
    excluded : ndarray of bool, shape (E,)
        Some obstacle intersects the start configuration (not simulated, counted).
    centers : ndarray, shape (E, K, 2), optional
        Every obstacle's centre at t = 0 (absent ones at (0, -ABSENT)); default ``center``.
    radii : ndarray, shape (E, K), optional
        Their radii (0 for absent ones).
    velocity : ndarray, shape (E, K, 2), optional
        Their constant velocities [m/s]; default zero.
    """

    center: np.ndarray
    radius: np.ndarray
    excluded: np.ndarray
    centers: np.ndarray | None = None
    radii: np.ndarray | None = None
    velocity: np.ndarray | None = None

    def every(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (centers (E, K, 2), radii (E, K), velocity (E, K, 2)) of all obstacles."""
        centers = self.center[:, None, :] if self.centers is None else self.centers
        radii = self.radius[:, None] if self.radii is None else self.radii
        velocity = np.zeros(centers.shape) if self.velocity is None else self.velocity
        return centers, radii, velocity

    def present(self) -> np.ndarray:
        """Return the number of (present) obstacles of each episode, shape (E,)."""
        return np.sum(self.every()[1] > 0.0, axis=-1)


def sample_obstacles(scenario: Scenario, episodes: np.ndarray | Sequence[int]) -> Obstacles:
    """Obstacles of the given episode indices (a pure function of (seed, index)).

    Episode i's generator ``default_rng([seed, i])`` draws, for each of the ``count[1]``
    obstacles in turn, (rho, bearing, R) and, when they move, (speed, heading); then,
    when ``count`` is a range, the number k of them present (the first k). One static
    obstacle draws exactly what armkit 0.2 drew.

    Parameters
    ----------
    scenario : Scenario
    episodes : array-like of int, shape (E,)
        Episode indices.

    Returns
    -------
    Obstacles
        ``E`` entries; ``excluded`` marks those where an obstacle intersects the start
        configuration.

    Examples
    --------
    >>> from armkit import load_spec
    >>> from armkit.kinds.obstacle_avoidance import read_scenario
    >>> s = read_scenario(load_spec("exam-2020-09-11/ex1"))
    >>> a = sample_obstacles(s, range(10, 13)).center
    >>> bool(np.all(a[1] == sample_obstacles(s, [11]).center[0]))
    True
    """
    index = np.asarray(episodes, dtype=int)
    space = scenario.obstacles
    K = space.slots
    centers = np.empty((index.size, K, 2))
    radii = np.empty((index.size, K))
    velocity = np.zeros((index.size, K, 2))
    for k, i in enumerate(index):
        if space.rho is None:
            _explicit_cases(space, centers[k], radii[k], velocity[k])
            continue
        _draw_episode(scenario, int(i), centers[k], radii[k], velocity[k])
    start = chain_points(np.array(scenario.q0), np.array(scenario.lengths))
    H0 = np.stack([compute_clearance(np.broadcast_to(start, (index.size,) + start.shape),
                                     centers[:, j], radii[:, j]).H for j in range(K)], -1)
    excluded = np.any((H0 <= 0.0) & (radii > 0.0), axis=-1)
    if K == 1 and not space.moving:
        return Obstacles(centers[:, 0], radii[:, 0], excluded)
    return Obstacles(centers[:, 0], radii[:, 0], excluded, centers, radii, velocity)


def _explicit_cases(space: ObstacleSpace, centers: np.ndarray, radii: np.ndarray,
                    velocity: np.ndarray) -> None:
    """Fill one episode's arrays with the spec's explicit case(s)."""
    if space.cases is None:
        centers[0], radii[0], velocity[0] = space.center, space.radius[0], space.velocity
        return
    for j, (center, radius, v) in enumerate(space.cases):
        centers[j], radii[j], velocity[j] = center, radius, v


def _draw_episode(scenario: Scenario, episode: int, centers: np.ndarray, radii: np.ndarray,
                  velocity: np.ndarray) -> None:
    """Draw episode ``episode``'s obstacles into its arrays (see :func:`sample_obstacles`)."""
    space = scenario.obstacles
    rho_range = space.rho if space.rho is not None else (0.0, 0.0)
    rng = np.random.default_rng([scenario.seed, episode])
    A, B = np.array(scenario.task.A), np.array(scenario.task.B)
    for j in range(space.slots):
        rho, bearing, r = rng.random(3)
        rho = rho_range[0] + rho * (rho_range[1] - rho_range[0])
        bearing *= 2.0 * np.pi
        centers[j] = (rho * np.cos(bearing), rho * np.sin(bearing))
        radii[j] = space.radius[0] + r * (space.radius[1] - space.radius[0])
        if space.speed is not None:
            u, w = rng.random(2)
            speed = space.speed[0] + u * (space.speed[1] - space.speed[0])
            if space.heading == "path":
                towards = A + w * (B - A) - centers[j]
                angle = np.arctan2(towards[1], towards[0])
            else:
                angle = 2.0 * np.pi * w
            velocity[j] = (speed * np.cos(angle), speed * np.sin(angle))
    if space.count[0] < space.count[1]:
        present = space.count[0] + int(rng.integers(space.count[1] - space.count[0] + 1))
        centers[present:] = (0.0, -ABSENT)
        radii[present:] = 0.0
        velocity[present:] = 0.0


def representative_obstacle(scenario: Scenario) -> Obstacles:
    """Return the single case of the spec, or (for a distribution) a representative one.

    For a distribution it is the largest obstacle on the path, centred 55 % of the way from
    A to B and 0.05 L off the path towards the base (L the first link's length). With
    several obstacles per episode, the others sit on alternate sides of the path, 0.7 L
    off it, spread along it (left out where within L/2 of the start configuration);
    moving obstacles have the largest speed, the first one crossing the path towards the
    base so that it is at that spot when the desired point passes it, the others moving
    parallel to the path towards A.

    Returns
    -------
    Obstacles
        One entry; ``excluded`` when it intersects the start configuration.

    Examples
    --------
    >>> from armkit import load_spec
    >>> from armkit.kinds.obstacle_avoidance import read_scenario
    >>> case = representative_obstacle(read_scenario(load_spec("exam-2020-09-11/ex1")))
    >>> case.center.shape, float(case.radius[0]), bool(case.excluded[0])
    ((1, 2), 0.25, False)
    """
    space = scenario.obstacles
    if space.cases is not None:
        return sample_obstacles(scenario, [0])
    if space.center is not None:
        center = np.array(space.center, dtype=float)
        start = chain_points(np.array(scenario.q0), np.array(scenario.lengths))
        excluded = compute_clearance(start, center, space.radius_bound).H <= 0
        if not space.moving:
            return Obstacles(center[None], np.array([space.radius_bound]),
                             np.array([excluded]))
        return Obstacles(center[None], np.array([space.radius_bound]), np.array([excluded]),
                         center[None, None], np.array([[space.radius_bound]]),
                         np.array([[space.velocity]], dtype=float))
    A, B = np.array(scenario.task.A), np.array(scenario.task.B)
    along = A + 0.55 * (B - A)
    normal = np.array([-(B - A)[1], (B - A)[0]]) / scenario.task.length
    if normal @ along > 0:
        normal = -normal
    L = scenario.lengths[0]
    K = space.slots
    centers = np.empty((1, K, 2))
    velocity = np.zeros((1, K, 2))
    centers[0, 0] = along + 0.05 * L * normal
    speed = space.speed_bound
    if speed > 0:
        meet = 0.55 * scenario.task.duration
        velocity[0, 0] = speed * normal
        centers[0, 0] -= meet * velocity[0, 0]
    for j in range(1, K):
        fraction = 0.15 + 0.75 * j / K
        side = 1.0 if j % 2 else -1.0
        centers[0, j] = A + fraction * (B - A) + side * 0.7 * L * normal
        velocity[0, j] = -speed * (B - A) / scenario.task.length
    radii = np.full((1, K), space.radius_bound)
    start = chain_points(np.array(scenario.q0), np.array(scenario.lengths))
    for j in range(1, K):   # an extra obstacle within L/2 of the start arm is left out
        if compute_clearance(start, centers[0, j], radii[0, j]).H <= 0.5 * L:
            centers[0, j], radii[0, j], velocity[0, j] = (0.0, -ABSENT), 0.0, 0.0
    blocked = bool(compute_clearance(start, centers[0, 0], radii[0, 0]).H <= 0)
    if K == 1 and speed == 0:
        return Obstacles(centers[:, 0], radii[:, 0], np.array([blocked]))
    return Obstacles(centers[:, 0], radii[:, 0], np.array([blocked]), centers, radii,
                     velocity)


def start_configuration(lengths: Sequence[float], A: np.ndarray, phi: float, elbow: str
                        ) -> np.ndarray | None:
    """Inverse kinematics at A with the last link at absolute angle ``phi``.

    The first ``n - 1`` links are the 2R (n = 3) or a chain folded equally (n > 3)
    reaching the wrist ``W = A - l_n (cos phi, sin phi)``. ``elbow = "up"`` puts the elbow
    to the left of the line base -> wrist (``q2 < 0``), ``"down"`` to the right.

    Parameters
    ----------
    lengths : sequence of float, shape (n,)
        Link lengths [m].
    A : ndarray, shape (2,)
        End-effector position [m].
    phi : float
        Absolute angle of the last link [rad].
    elbow : {"up", "down"}

    Returns
    -------
    ndarray, shape (n,) or None
        Joint angles [rad]; ``None`` when A is out of reach with that ``phi``.
    """
    links = np.asarray(lengths, dtype=float)
    n = links.size
    W = np.asarray(A, dtype=float) - links[-1] * np.array([np.cos(phi), np.sin(phi)])
    first = links[: n - 1]
    # treat links 1 and 2..n-1 (kept straight) as a 2R arm
    l1, l2 = first[0], first[1:].sum()
    r2 = W @ W
    c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        return None
    s2 = np.sqrt(1.0 - c2 * c2) * (-1.0 if elbow == "up" else 1.0)
    q2 = np.arctan2(s2, c2)
    q1 = np.arctan2(W[1], W[0]) - np.arctan2(l2 * s2, l1 + l2 * c2)
    q = np.zeros(n)
    q[0], q[1] = q1, q2
    q[n - 1] = phi - q1 - q2
    return q


START_RULES = ("radial", "uniform", "arc")
"""The rules of ``[task] start`` when ``q0`` is omitted: the last link at ``phi`` and a 2R
elbow with the middle links straight (the exam's 3R choice, :func:`start_configuration`);
the last link at ``phi`` and the links before it bent uniformly (``uniform``, the same
as ``radial`` for 3R); every link bent uniformly (``arc``), see :func:`uniform_bend`."""


def uniform_bend(lengths: Sequence[float], A: np.ndarray, elbow: str,
                 phi: float | None = None) -> np.ndarray | None:
    r"""Inverse kinematics at A with every relative angle after the first equal.

    The chain with :math:`q_2 = \dots = q_n = \beta` has its end effector at
    :math:`p(\beta) = e^{i q_1} \sum_k l_k e^{i k \beta}` (complex notation, k = 0..n-1):
    for equal links an arc of a regular polygon, :math:`|p| = l \sin(n\beta/2) /
    \sin(\beta/2)`. :math:`|\beta|` is the smallest bend with :math:`|p(\beta)| = |A|`
    (scanned on [0, pi] in 4,096 steps, then bisected to round-off), its sign from
    ``elbow`` (``"up"``: :math:`\beta < 0`, the chain bulging to the left of the line from
    the base to A, as the exam's elbow up), and :math:`q_1 = \operatorname{atan2}(A) -
    \arg \sum_k l_k e^{i k \beta}`. The redundancy is spread evenly over the joints,
    far from the folded and the stretched singularities.

    Parameters
    ----------
    lengths : sequence of float, shape (n,)
        Link lengths [m].
    A : ndarray, shape (2,)
        End-effector position [m].
    elbow : {"up", "down"}

    Returns
    -------
    ndarray, shape (n,) or None
        Joint angles [rad]; ``None`` when no bend in [0, pi] reaches |A|.

    Examples
    --------
    >>> q = uniform_bend([0.6] * 5, np.array([2.0, 1.5]), "up")
    >>> chain_points(q, [0.6] * 5)[-1].round(12).tolist(), bool(np.all(q[1:] == q[1]))
    ([2.0, 1.5], True)
    """
    if phi is not None:  # the last link at phi, the others bent uniformly to its wrist
        head = np.asarray(lengths, dtype=float)
        W = np.asarray(A, dtype=float) - head[-1] * np.array([np.cos(phi), np.sin(phi)])
        first = uniform_bend(tuple(head[:-1]), W, elbow)
        if first is None:
            return None
        return np.append(first, phi - first.sum())
    links = np.asarray(lengths, dtype=float)
    target = float(np.hypot(A[0], A[1]))
    k = np.arange(links.size)

    def reach(beta: np.ndarray) -> np.ndarray:
        return np.abs(np.exp(1j * np.multiply.outer(beta, k)) @ links)

    grid = np.linspace(0.0, np.pi, 4097)
    below = np.nonzero(reach(grid) <= target)[0]
    if target >= links.sum() or below.size == 0:
        return None
    lo, hi = grid[below[0] - 1], grid[below[0]]
    for _ in range(100):  # |p| decreases through the bracket; halve it to round-off
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        lo, hi = (mid, hi) if reach(np.array(mid)) > target else (lo, mid)
    beta = -hi if elbow == "up" else hi
    tip = np.exp(1j * k * beta) @ links
    q = np.full(links.size, beta)
    q[0] = np.arctan2(A[1], A[0]) - np.angle(tip)
    return q
