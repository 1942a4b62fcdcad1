r"""The end-effector proximity sensor and the controller's memory of the obstacle.

The sensor is omnidirectional: ``rays`` rays leave the end effector at the absolute
angles :math:`k \Delta`, :math:`\Delta = 2\pi / \text{rays}`, and each returns the first
point where it meets the obstacle if that point is within the range :math:`\sigma`.
So it returns only the *visible* part of the obstacle within range, sampled at the
sensor's angular resolution. Range noise (standard deviation ``noise`` [m]) is added
along the ray. The links do not occlude the rays (a simplification, see
``docs/obstacle-avoidance.md``).

The controller never sees the true obstacle: it keeps a *memory* of every point the
sensor returned, as the sufficient statistics of an algebraic (Kåsa) circle fit, and
uses the fitted circle. With noise-free readings three points fix the circle exactly.
Several obstacles, each ray's first hit over all of them, and the constant-velocity fit of
a moving obstacle: :mod:`armkit.world.sensor_kernel` (``sense_and_remember_many``,
``estimate_moving_obstacle``).

Randomness: :func:`sense` draws noise from ``rng`` when given one. The simulators
instead pass ``normals`` made by :func:`counter_normals` from (seed, episode, step,
ray), so that an episode's noise does not depend on which other episodes share its
batch — the batched and one-episode simulators then agree exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


@dataclass(frozen=True)
class ProximitySensor:
    r"""An omnidirectional range sensor on the end effector.

    Parameters
    ----------
    range : float
        Sensing range :math:`\sigma` [m].
    rays : int
        Number of rays over the full circle (angular resolution ``2 pi / rays``).
    noise : float
        Standard deviation of the range noise [m] (0 = exact readings).
    """

    range: float
    rays: int = 120
    noise: float = 0.0

    @property
    def resolution(self) -> float:
        """Angle between neighbouring rays [rad]."""
        return 2.0 * np.pi / self.rays


class Readings(NamedTuple):
    """Sensor readings of a batch.

    Attributes
    ----------
    points : ndarray, shape (..., K, 2)
        Measured points [m] (meaningful only where ``hit``).
    hit : ndarray of bool, shape (..., K)
        Which of the K candidate rays returned a point.
    ray : ndarray of int, shape (..., K)
        The ray index (0 .. rays - 1) of each candidate.
    direction : ndarray, shape (..., K, 2)
        Unit vector of each candidate ray.
    """

    points: np.ndarray
    hit: np.ndarray
    ray: np.ndarray
    direction: np.ndarray


def _mix(x: np.ndarray) -> np.ndarray:
    """Apply the splitmix64 finaliser (a bijective 64-bit hash)."""
    with np.errstate(over="ignore"):  # arithmetic modulo 2**64 is the point
        x = (x + _GOLDEN)
        x = (x ^ (x >> np.uint64(30))) * _M1
        x = (x ^ (x >> np.uint64(27))) * _M2
    return x ^ (x >> np.uint64(31))


def counter_key(seed: int, episode: np.ndarray | int) -> np.ndarray:
    """Return a 64-bit key per episode for :func:`counter_normals` (a hash of (seed, episode))."""
    episode = np.asarray(episode, dtype=np.int64).astype(np.uint64)
    return _mix(_mix(np.full(episode.shape, seed, dtype=np.uint64)) ^ episode)


def counter_normals(key: np.ndarray, step: np.ndarray | int, ray: np.ndarray | int
                    ) -> np.ndarray:
    """Return standard normal numbers that are a pure function of (key, step, ray).

    Parameters
    ----------
    key : ndarray of uint64
        From :func:`counter_key`; broadcast with ``step`` and ``ray``.
    step, ray : int or array-like of int

    Returns
    -------
    ndarray
        One N(0, 1) number per broadcast element (Box–Muller on the two 32-bit halves of
        a splitmix64 hash).

    Examples
    --------
    >>> k = counter_key(7, np.arange(3))
    >>> a = counter_normals(k, 5, 2)
    >>> bool(np.all(a == counter_normals(k, 5, 2))), bool(a[0] != a[1])
    (True, True)
    """
    h = _mix(np.asarray(key, dtype=np.uint64) ^ np.asarray(step, dtype=np.int64).astype(np.uint64))
    h = _mix(h ^ np.asarray(ray, dtype=np.int64).astype(np.uint64))
    scale = 2.0 ** -32
    u1 = ((h >> np.uint64(32)).astype(float) + 1.0) * scale
    u2 = (h & np.uint64(0xFFFFFFFF)).astype(float) * scale
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


def max_candidate_rays(sensor: ProximitySensor, radius: float, clearance: float) -> int:
    """How many rays can meet a disc of ``radius`` seen from ``clearance`` off its surface."""
    beta = np.arcsin(min(1.0, radius / max(radius + clearance, 1e-12)))
    return min(sensor.rays, int(np.floor(2.0 * beta / sensor.resolution)) + 2)


def sense(sensor: ProximitySensor, origin: np.ndarray, center: np.ndarray,
          radius: np.ndarray | float, *, rng: np.random.Generator | None = None,
          counters: tuple[np.ndarray, int] | None = None, candidates: int | None = None
          ) -> Readings:
    r"""Read the sensor at ``origin`` facing the disc (``center``, ``radius``).

    Only the rays inside the cone of half-angle :math:`\arcsin(R/d)` towards the disc
    can hit it, so only those ``K`` candidates are cast.

    Parameters
    ----------
    sensor : ProximitySensor
    origin, center : ndarray, shape (..., 2)
        Sensor position (the end effector) and obstacle centre [m].
    radius : float or ndarray, shape (...)
        Obstacle radius [m].
    rng : numpy.random.Generator, optional
        Source of range noise when ``counters`` is not given.
    counters : (ndarray of uint64, shape (...), int), optional
        Episode keys (:func:`counter_key`) and the sample number: the noise is then
        :func:`counter_normals` of (key, step, ray), independent of the batch.
    candidates : int, optional
        K; by default enough for the closest disc of the batch.

    Returns
    -------
    Readings

    Examples
    --------
    >>> s = ProximitySensor(range=1.5, rays=360)
    >>> r = sense(s, np.array([0.0, 0.0]), np.array([1.0, 0.0]), 0.25)
    >>> int(r.hit.sum()), float(r.points[r.hit][:, 0].min()).__round__(12)
    (29, 0.75)
    """
    origin = np.asarray(origin, dtype=float)
    center = np.asarray(center, dtype=float)
    radius = np.broadcast_to(np.asarray(radius, dtype=float), origin.shape[:-1])
    cone = ray_cone(sensor, origin, center, radius)
    if candidates is None:
        candidates = max(1, int(np.max(cone.span, initial=1)))
    k = cone.first[..., None] + np.arange(candidates)
    ray = np.mod(k, sensor.rays).astype(np.int64)
    table = ray_table(sensor.rays)
    ux, uy = table[0][ray], table[1][ray]
    d = cone.offset
    along = d[..., None, 0] * ux + d[..., None, 1] * uy
    disc = radius[..., None] ** 2 - (cone.distance2[..., None] - along ** 2)
    t = along - np.sqrt(np.maximum(disc, 0.0))
    in_range = (cone.distance - radius <= sensor.range)[..., None]
    hit = ((disc >= 0.0) & (along > 0.0) & (t <= sensor.range) & cone.outside[..., None]
           & in_range)
    if sensor.noise > 0.0:
        if counters is not None:
            normals = counter_normals(counters[0][..., None], counters[1], ray)
        else:
            generator = rng if rng is not None else np.random.default_rng()
            normals = generator.standard_normal(t.shape)
        t = np.maximum(t + sensor.noise * normals, 0.0)
    points = np.stack((origin[..., None, 0] + t * ux, origin[..., None, 1] + t * uy), axis=-1)
    return Readings(points, hit, ray, np.stack((ux, uy), axis=-1))


class RayCone(NamedTuple):
    r"""The rays of one read that can meet the disc: those within :math:`\arcsin(R/d)` of it.

    Attributes
    ----------
    offset : ndarray, shape (..., 2)
        Obstacle centre minus sensor position [m].
    distance2, distance : ndarray, shape (...)
        Its squared length [m²] and length [m].
    outside : ndarray of bool, shape (...)
        The sensor is outside the disc.
    first : ndarray, shape (...)
        Index of the first candidate ray (a float, not yet taken modulo ``rays``).
    span : ndarray, shape (...)
        Number of candidate rays (may be 0 or less when none can meet the disc).
    """

    offset: np.ndarray
    distance2: np.ndarray
    distance: np.ndarray
    outside: np.ndarray
    first: np.ndarray
    span: np.ndarray


def ray_cone(sensor: ProximitySensor, origin: np.ndarray, center: np.ndarray,
             radius: np.ndarray) -> RayCone:
    """Return the cone of candidate rays from ``origin`` towards the disc (``center``, ``radius``).

    Shared by :func:`sense` and :func:`armkit.world.sensor_kernel.sense_and_remember`, so both
    cast the same rays.

    Parameters
    ----------
    sensor : ProximitySensor
    origin, center : ndarray, shape (..., 2)
        [m].
    radius : ndarray, shape (...)
        [m].
    """
    d = center - origin
    dist2 = d[..., 0] ** 2 + d[..., 1] ** 2
    dist = np.sqrt(dist2)
    outside = dist > radius
    ratio = np.where(outside, radius / np.where(dist > 0, dist, 1.0), 0.0)
    beta = np.arcsin(np.clip(ratio, 0.0, 1.0))
    phi = np.arctan2(d[..., 1], d[..., 0])
    step = sensor.resolution
    first = np.ceil((phi - beta) / step)
    span = np.floor((phi + beta) / step) - first + 1
    return RayCone(d, dist2, dist, outside, first, span)


_RAY_TABLES: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def ray_table(rays: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the unit vectors of the rays (cached per ray count)."""
    if rays not in _RAY_TABLES:
        angle = np.arange(rays) * (2.0 * np.pi / rays)
        _RAY_TABLES[rays] = (np.cos(angle), np.sin(angle))
    return _RAY_TABLES[rays]


# ------------------------------------------------------------------------------------------
# the controller's memory: Kåsa circle fit from accumulated points
# ------------------------------------------------------------------------------------------
MEMORY_SIZE = 11  # sums of x, y, 1, xx, xy, yy, zx, zy, z (z = x^2 + y^2), ray ux, uy


def empty_memory(shape: tuple[int, ...] = ()) -> np.ndarray:
    """Return a memory that has seen nothing, shape ``shape + (11,)``."""
    return np.zeros(shape + (MEMORY_SIZE,))


def remember(memory: np.ndarray, readings: Readings) -> np.ndarray:
    """Return ``memory`` with the points of ``readings`` added (a new array).

    Parameters
    ----------
    memory : ndarray, shape (..., 11)
    readings : Readings
        With leading shape ``(...)``.
    """
    w = readings.hit.astype(float)
    x = readings.points[..., 0] * w
    y = readings.points[..., 1] * w
    xs, ys = readings.points[..., 0], readings.points[..., 1]
    z = (xs * xs + ys * ys) * w
    ux = readings.direction[..., 0] * w
    uy = readings.direction[..., 1] * w
    terms = np.stack((x, y, w, x * xs, x * ys, y * ys, z * xs, z * ys, z, ux, uy), axis=0)
    # a sequential sum (cumsum), so padding the candidates with misses never changes it
    return memory + np.moveaxis(np.cumsum(terms, axis=-1)[..., -1], 0, -1)


class ObstacleEstimate(NamedTuple):
    """The circle the controller believes in.

    Attributes
    ----------
    center : ndarray, shape (..., 2)
        [m].
    radius : ndarray, shape (...)
        [m].
    known : ndarray of bool, shape (...)
        False until the sensor has returned at least one point.
    """

    center: np.ndarray
    radius: np.ndarray
    known: np.ndarray


def estimate_obstacle(memory: np.ndarray, radius_bound: float, *,
                      conditioning: float = 1e-9) -> ObstacleEstimate:
    r"""Fit a circle to the remembered points (algebraic least squares, Kåsa's method).

    Solves :math:`\min_{D,E,F} \sum_i (x_i^2 + y_i^2 + D x_i + E y_i + F)^2`; the centre is
    :math:`(-D/2, -E/2)` and :math:`R^2 = (D^2 + E^2)/4 - F`. The radius is clipped to
    ``[0, radius_bound]`` (the task says :math:`R \le R_{max}`). While the points do not
    determine a circle (fewer than three, or collinear: the 2x2 centred normal matrix has
    a relative determinant below ``conditioning``) the estimate is the largest possible
    obstacle behind them: radius ``radius_bound``, centre at the points' centroid moved
    by ``radius_bound`` along the mean direction of the rays that saw them.

    Parameters
    ----------
    memory : ndarray, shape (..., 11)
    radius_bound : float
        Largest radius the obstacle may have [m].
    conditioning : float
        Threshold on the normalised determinant of the normal equations.

    Returns
    -------
    ObstacleEstimate
    """
    sx, sy, n, sxx, sxy, syy, szx, szy, sz, sux, suy = np.moveaxis(memory, -1, 0)
    known = n > 0
    safe_n = np.where(known, n, 1.0)
    mx, my = sx / safe_n, sy / safe_n
    # central moments make the 3x3 system a 2x2 one (better conditioned)
    cxx = sxx / safe_n - mx * mx
    cxy = sxy / safe_n - mx * my
    cyy = syy / safe_n - my * my
    mz = sz / safe_n
    czx = szx / safe_n - mz * mx
    czy = szy / safe_n - mz * my
    det = cxx * cyy - cxy * cxy
    scale = (cxx + cyy) ** 2
    fits = known & (n >= 3) & (det > conditioning * np.where(scale > 0, scale, 1.0)) & (scale > 0)
    safe_det = np.where(fits, det, 1.0)
    D = -(cyy * czx - cxy * czy) / safe_det
    E = -(cxx * czy - cxy * czx) / safe_det
    F = -mz - D * mx - E * my
    cx, cy = -D / 2.0, -E / 2.0
    r2 = cx * cx + cy * cy - F
    radius = np.where(fits, np.clip(np.sqrt(np.maximum(r2, 0.0)), 0.0, radius_bound),
                      radius_bound)
    norm = np.hypot(sux, suy)
    safe_norm = np.where(norm > 0, norm, 1.0)
    bx = mx + radius_bound * np.where(norm > 0, sux / safe_norm, 0.0)
    by = my + radius_bound * np.where(norm > 0, suy / safe_norm, 0.0)
    center = np.stack((np.where(fits, cx, bx), np.where(fits, cy, by)), axis=-1)
    return ObstacleEstimate(center, radius, known)
