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


@dataclass(frozen=True)
class ObstacleSpace:
    """One obstacle (``rho`` = None) or the distribution of obstacles of a sweep.

    Attributes
    ----------
    center : tuple of float or None
        The single case's centre [m].
    radius : tuple of float
        ``(R, R)`` or the range ``(R_min, R_max)`` [m].
    rho : tuple of float or None
        Range of distances from the base [m] (uniform), bearing uniform in [0, 2 pi).
    """

    center: tuple[float, float] | None
    radius: tuple[float, float]
    rho: tuple[float, float] | None = None

    @property
    def radius_bound(self) -> float:
        """The largest radius an obstacle may have [m] (known to the controller)."""
        return float(self.radius[1])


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
    radius : ndarray, shape (E,)
    excluded : ndarray of bool, shape (E,)
        The obstacle intersects the start configuration (not simulated, counted).
    """

    center: np.ndarray
    radius: np.ndarray
    excluded: np.ndarray


def sample_obstacles(scenario: Scenario, episodes: np.ndarray | Sequence[int]) -> Obstacles:
    """Obstacles of the given episode indices (a pure function of (seed, index)).

    Parameters
    ----------
    scenario : Scenario
    episodes : array-like of int, shape (E,)
        Episode indices.

    Returns
    -------
    Obstacles
        ``E`` entries; ``excluded`` marks those that intersect the start configuration.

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
    centers = np.empty((index.size, 2))
    radii = np.empty(index.size)
    for k, i in enumerate(index):
        if space.rho is None:
            centers[k] = space.center
            radii[k] = space.radius[0]
            continue
        rng = np.random.default_rng([scenario.seed, int(i)])
        rho, bearing, r = rng.random(3)
        rho = space.rho[0] + rho * (space.rho[1] - space.rho[0])
        bearing *= 2.0 * np.pi
        centers[k] = (rho * np.cos(bearing), rho * np.sin(bearing))
        radii[k] = space.radius[0] + r * (space.radius[1] - space.radius[0])
    start = chain_points(np.array(scenario.q0), np.array(scenario.lengths))
    H0 = compute_clearance(np.broadcast_to(start, (index.size,) + start.shape), centers,
                           radii).H
    return Obstacles(centers, radii, H0 <= 0.0)


def representative_obstacle(scenario: Scenario) -> Obstacles:
    """Return the single case of the spec, or (for a distribution) a representative one.

    For a distribution it is the largest obstacle on the path, centred 55 % of the way from
    A to B and 0.05 L off the path towards the base (L the first link's length).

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
    if space.center is not None:
        center = np.array(space.center, dtype=float)
    else:
        A, B = np.array(scenario.task.A), np.array(scenario.task.B)
        along = A + 0.55 * (B - A)
        normal = np.array([-(B - A)[1], (B - A)[0]]) / scenario.task.length
        if normal @ along > 0:
            normal = -normal
        center = along + 0.05 * scenario.lengths[0] * normal
    start = chain_points(np.array(scenario.q0), np.array(scenario.lengths))
    excluded = compute_clearance(start, center, space.radius_bound).H <= 0
    return Obstacles(center[None], np.array([space.radius_bound]), np.array([excluded]))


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
