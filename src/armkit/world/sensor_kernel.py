"""Fused sensor read + memory update for the episode simulators (numba kernels).

:func:`sense_and_remember` gives the memory of ``remember(memory, sense(...))`` bit for
bit: the per-episode geometry (cone, first ray) is :func:`armkit.world.sensor.ray_cone`,
as in :func:`armkit.world.sensor.sense`; a numba loop casts only each episode's own
candidate rays (those of a one-episode read); the noise of the hits comes from
:func:`armkit.world.sensor.counter_normals` (NumPy, so the same numbers); and the memory
sums are added sequentially in candidate order, as ``remember`` does (a miss adds zero).
Only multiplications, additions, ``sqrt`` and comparisons happen in the kernels, which
IEEE rounding fixes exactly.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from armkit.errors import ModelError
from armkit.world.sensor import (
    MEMORY_SIZE,
    ProximitySensor,
    Readings,
    counter_normals,
    estimate_obstacle,
    ray_cone,
    ray_table,
)


@numba.njit(cache=True)
def _cast(dx, dy, dist2, radius, first, count, ok, rays, ux, uy, reach):  # pragma: no cover
    m = dx.shape[0]
    total = 0
    for i in range(m):
        if ok[i]:
            total += count[i]
    owner = np.empty(total, np.int64)
    ray = np.empty(total, np.int64)
    t = np.empty(total)
    h = 0
    for i in range(m):
        if not ok[i]:
            continue
        r2 = radius[i] * radius[i]
        for j in range(count[i]):
            k = first[i] + j
            kk = k % rays
            along = dx[i] * ux[kk] + dy[i] * uy[kk]
            disc = r2 - (dist2[i] - along * along)
            if disc >= 0.0 and along > 0.0:
                tt = along - np.sqrt(max(disc, 0.0))
                if tt <= reach:
                    owner[h] = i
                    ray[h] = kk
                    t[h] = tt
                    h += 1
    return owner[:h], ray[:h], t[:h]


def _hit_points(sensor, origin, owner, ray, t, ux, uy, counters):
    """Return the return points (x, y): ranges ``t`` along ``ray`` from ``origin[owner]``.

    A noisy sensor adds its seeded range noise first (clipped at 0).
    """
    if sensor.noise > 0.0:
        if counters is None:
            raise ModelError("a noisy sensor needs counters here")
        normals = counter_normals(counters[0][owner], counters[1], ray)
        t = np.maximum(t + sensor.noise * normals, 0.0)
    return origin[owner, 0] + t * ux[ray], origin[owner, 1] + t * uy[ray]


@numba.njit(cache=True)
def _accumulate(memory, owner, px, py, ux, uy, ray):  # pragma: no cover
    m = memory.shape[0]
    acc = np.zeros((m, 11))
    for h in range(owner.shape[0]):
        i = owner[h]
        xs = px[h]
        ys = py[h]
        z = xs * xs + ys * ys
        acc[i, 0] += xs
        acc[i, 1] += ys
        acc[i, 2] += 1.0
        acc[i, 3] += xs * xs
        acc[i, 4] += xs * ys
        acc[i, 5] += ys * ys
        acc[i, 6] += z * xs
        acc[i, 7] += z * ys
        acc[i, 8] += z
        acc[i, 9] += ux[ray[h]]
        acc[i, 10] += uy[ray[h]]
    for i in range(m):
        for c in range(11):
            memory[i, c] = memory[i, c] + acc[i, c]


def sense_and_remember(sensor: ProximitySensor, origin: np.ndarray, center: np.ndarray,
                       radius: np.ndarray, memory: np.ndarray,
                       counters: tuple[np.ndarray, int] | None = None,
                       readings: bool = False) -> Readings | None:
    """Read the sensor for a batch and add the hits to ``memory`` (in place).

    Parameters
    ----------
    sensor : ProximitySensor
    origin, center : ndarray, shape (m, 2)
    radius : ndarray, shape (m,)
    memory : ndarray, shape (m, 11)
        Updated in place.
    counters : (ndarray of uint64, shape (m,), int), optional
        Noise keys and sample number (needed when the sensor is noisy).
    readings : bool
        Also return the hits as :class:`Readings` (one candidate column per hit).

    Returns
    -------
    Readings or None
    """
    if memory.shape[-1] != MEMORY_SIZE:
        raise ModelError(f"memory must have last axis {MEMORY_SIZE}, got shape {memory.shape}")
    radius = np.asarray(radius, dtype=float)
    cone = ray_cone(sensor, origin, center, radius)
    count = np.maximum(cone.span, 1.0).astype(np.int64)  # the candidates of a one-episode read
    ok = cone.outside & (cone.distance - radius <= sensor.range)
    ux, uy = ray_table(sensor.rays)
    d = cone.offset
    owner, ray, t = _cast(d[:, 0], d[:, 1], cone.distance2, radius, cone.first.astype(np.int64),
                          count, ok, sensor.rays, ux, uy, float(sensor.range))
    px, py = _hit_points(sensor, origin, owner, ray, t, ux, uy, counters)
    _accumulate(memory, owner, px, py, ux, uy, ray)
    if not readings:
        return None
    return _hit_readings(origin.shape[0], owner, ray, px, py, ux[ray], uy[ray])


def _hit_readings(m: int, owner: np.ndarray, ray: np.ndarray, px: np.ndarray, py: np.ndarray,
                  rx: np.ndarray, ry: np.ndarray) -> Readings:
    """Pack the hits of a batch of ``m`` reads into :class:`Readings` (one column per hit)."""
    hits = np.bincount(owner, minlength=m)
    width = max(1, int(hits.max(initial=0)))
    column = np.arange(owner.size) - np.concatenate(([0], np.cumsum(hits)[:-1]))[owner]
    points = np.zeros((m, width, 2))
    hit = np.zeros((m, width), bool)
    rays_out = np.zeros((m, width), np.int64)
    direction = np.zeros((m, width, 2))
    points[owner, column, 0], points[owner, column, 1] = px, py
    hit[owner, column] = True
    rays_out[owner, column] = ray
    direction[owner, column, 0], direction[owner, column, 1] = rx, ry
    return Readings(points, hit, rays_out, direction)


# ------------------------------------------------------------------------------------------
# several obstacles: the first hit of each ray over all of them, labelled with its obstacle
# ------------------------------------------------------------------------------------------
@numba.njit(cache=True)
def _cast_many(dx, dy, dist2, radius, first, count, ok, rays, ux, uy, reach):  # pragma: no cover
    """Cast every (episode, obstacle)'s candidate rays; keep each ray's nearest hit.

    Arrays are (m, K). A hit is kept only when no other obstacle of the episode meets the
    same ray nearer (ties: the lower obstacle index), so obstacles occlude each other.
    Returns (owner, obstacle, ray, t) in obstacle-then-candidate order per episode.
    """
    m, K = dx.shape
    total = 0
    for i in range(m):
        for j in range(K):
            if ok[i, j]:
                total += count[i, j]
    owner = np.empty(total, np.int64)
    label = np.empty(total, np.int64)
    ray = np.empty(total, np.int64)
    t = np.empty(total)
    best = np.full(rays, np.inf)
    best_j = np.full(rays, -1, np.int64)
    h = 0
    for i in range(m):
        for stage in range(3):    # 0: nearest hit per ray, 1: emit, 2: reset
            for j in range(K):
                if not ok[i, j]:
                    continue
                r2 = radius[i, j] * radius[i, j]
                for c in range(count[i, j]):
                    kk = (first[i, j] + c) % rays
                    if stage == 2:
                        best[kk] = np.inf
                        best_j[kk] = -1
                        continue
                    along = dx[i, j] * ux[kk] + dy[i, j] * uy[kk]
                    disc = r2 - (dist2[i, j] - along * along)
                    if disc >= 0.0 and along > 0.0:
                        tt = along - np.sqrt(max(disc, 0.0))
                        if tt <= reach:
                            if stage == 0:
                                if tt < best[kk]:
                                    best[kk] = tt
                                    best_j[kk] = j
                            elif best_j[kk] == j:
                                owner[h] = i
                                label[h] = j
                                ray[h] = kk
                                t[h] = tt
                                h += 1
    return owner[:h], label[:h], ray[:h], t[:h]


MOTION_SIZE = 35
"""Statistics of the constant-velocity circle fit: the upper triangle of F^T F (28) and
F^T z (7), features f = (x, x t, y, y t, 1, t, t^2), z = x^2 + y^2."""


@numba.njit(cache=True)
def _features(x, y, t, f):  # pragma: no cover
    f[0] = x
    f[1] = x * t
    f[2] = y
    f[3] = y * t
    f[4] = 1.0
    f[5] = t
    f[6] = t * t


@numba.njit(cache=True)
def _accumulate_motion(motion, owner, px, py, t):  # pragma: no cover
    f = np.empty(7)
    for h in range(owner.shape[0]):
        i = owner[h]
        _features(px[h], py[h], t, f)
        z = px[h] * px[h] + py[h] * py[h]
        c = 0
        for a in range(7):
            for b in range(a, 7):
                motion[i, c] += f[a] * f[b]
                c += 1
        for a in range(7):
            motion[i, 28 + a] += f[a] * z


def sense_and_remember_many(sensor: ProximitySensor, origin: np.ndarray, centers: np.ndarray,
                            radii: np.ndarray, memory: np.ndarray,
                            counters: tuple[np.ndarray, int] | None = None,
                            readings: bool = False, motion: np.ndarray | None = None,
                            time: float = 0.0) -> tuple[Readings, np.ndarray] | None:
    """Read the sensor among K obstacles; add each hit to its obstacle's memory (in place).

    Each ray returns its first hit over all obstacles (they occlude each other); the hit
    is *labelled* with the obstacle it met (data association is given, a simulation
    assumption, ``docs/obstacle-avoidance.md``). With K = 1 the memory receives exactly
    what :func:`sense_and_remember` adds.

    Parameters
    ----------
    sensor : ProximitySensor
    origin : ndarray, shape (m, 2)
    centers : ndarray, shape (m, K, 2)
        The obstacles' centres now [m].
    radii : ndarray, shape (m, K)
    memory : ndarray, shape (m, K, 11)
        Updated in place.
    counters : (ndarray of uint64, shape (m,), int), optional
        Noise keys and sample number.
    readings : bool
        Also return the hits (and their labels, shape (m, width)).
    motion : ndarray, shape (m, K, MOTION_SIZE), optional
        Statistics of the moving-circle fit, updated in place with the hits at ``time``.
    time : float
        The sample's time [s] (for ``motion``).

    Returns
    -------
    (Readings, ndarray of int) or None
    """
    m, K = radii.shape
    if memory.shape != (m, K, MEMORY_SIZE):
        raise ModelError(f"memory must have shape {(m, K, MEMORY_SIZE)}, got {memory.shape}")
    radii = np.asarray(radii, dtype=float)
    cone = ray_cone(sensor, origin[:, None, :], centers, radii)
    count = np.maximum(cone.span, 1.0).astype(np.int64)
    ok = cone.outside & (cone.distance - radii <= sensor.range) & (radii > 0.0)
    ux, uy = ray_table(sensor.rays)
    d = cone.offset
    owner, label, ray, t = _cast_many(
        np.ascontiguousarray(d[..., 0]), np.ascontiguousarray(d[..., 1]), cone.distance2,
        radii, cone.first.astype(np.int64), count, ok, sensor.rays, ux, uy,
        float(sensor.range))
    px, py = _hit_points(sensor, origin, owner, ray, t, ux, uy, counters)
    slot = owner * K + label
    flat = memory.reshape(m * K, MEMORY_SIZE)
    _accumulate(flat, slot, px, py, ux, uy, ray)
    memory[...] = flat.reshape(m, K, MEMORY_SIZE)
    if motion is not None:
        moving = motion.reshape(m * K, MOTION_SIZE)
        _accumulate_motion(moving, slot, px, py, float(time))
        motion[...] = moving.reshape(m, K, MOTION_SIZE)
    if not readings:
        return None
    found = _hit_readings(m, owner, ray, px, py, ux[ray], uy[ray])
    labels = np.full(found.hit.shape, -1, np.int64)
    labels[found.hit] = label  # _hit_readings keeps the hits' order within each episode
    return found, labels


@numba.njit(cache=True, error_model="numpy")
def _moving_fit(motion, pivot):  # pragma: no cover
    """Solve the 7 x 7 normal equations of each row of ``motion`` (Jacobi-scaled Cholesky).

    Returns (theta (N, 7), ok (N,)): ``ok`` False where a scaled pivot is below ``pivot``
    (the points do not determine a moving circle: fewer than three sample times, ...).
    """
    N = motion.shape[0]
    theta = np.zeros((N, 7))
    ok = np.zeros(N, np.bool_)
    A = np.empty((7, 7))
    b = np.empty(7)
    s = np.empty(7)
    for i in range(N):
        c = 0
        for a in range(7):
            for e in range(a, 7):
                A[a, e] = motion[i, c]
                A[e, a] = motion[i, c]
                c += 1
            b[a] = motion[i, 28 + a]
        good = True
        for a in range(7):
            if A[a, a] <= 0.0:
                good = False
                break
            s[a] = 1.0 / np.sqrt(A[a, a])
        if not good:
            continue
        for a in range(7):
            b[a] *= s[a]
            for e in range(7):
                A[a, e] *= s[a] * s[e]
        for a in range(7):            # Cholesky A = L L^T in the lower triangle
            for e in range(a):
                A[a, a] -= A[a, e] * A[a, e]
            if A[a, a] <= pivot:
                good = False
                break
            A[a, a] = np.sqrt(A[a, a])
            for r in range(a + 1, 7):
                for e in range(a):
                    A[r, a] -= A[r, e] * A[a, e]
                A[r, a] /= A[a, a]
        if not good:
            continue
        for a in range(7):            # L y = b, then L^T x = y
            for e in range(a):
                b[a] -= A[a, e] * b[e]
            b[a] /= A[a, a]
        for a in range(6, -1, -1):
            for e in range(a + 1, 7):
                b[a] -= A[e, a] * b[e]
            b[a] /= A[a, a]
        for a in range(7):
            theta[i, a] = b[a] * s[a]
        ok[i] = True
    return theta, ok


class MovingEstimate(NamedTuple):
    """A circle moving at constant velocity, as the controller believes it.

    Attributes
    ----------
    center : ndarray, shape (..., 2)
        Centre at the time of the estimate [m].
    radius : ndarray, shape (...)
    known : ndarray of bool, shape (...)
    velocity : ndarray, shape (..., 2)
        [m/s] (zero while the motion is not determined).
    moving_fit : ndarray of bool, shape (...)
        The constant-velocity fit determined the circle (else the static one was used).
    """

    center: np.ndarray
    radius: np.ndarray
    known: np.ndarray
    velocity: np.ndarray
    moving_fit: np.ndarray


def estimate_moving_obstacle(memory: np.ndarray, motion: np.ndarray, time: float,
                             radius_bound: float, speed_bound: float, *,
                             pivot: float = 1e-10) -> MovingEstimate:
    r"""Fit a circle moving at constant velocity to the remembered points (Kåsa, linear).

    A point :math:`(x, y)` seen at time :math:`t` on the circle of centre
    :math:`c + v t` and radius R satisfies
    :math:`x^2 + y^2 = 2 c_x x + 2 v_x x t + 2 c_y y + 2 v_y y t - K_0 - K_1 t - K_2 t^2`
    with :math:`K_0 = |c|^2 - R^2`, :math:`K_1 = 2 c \cdot v`, :math:`K_2 = |v|^2`: linear
    in the seven unknowns :math:`(c_x, v_x, c_y, v_y, K_0, K_1, K_2)`, so least squares on
    accumulated sums (``motion``) fits it, exactly without noise. While those sums do not
    determine it (points from fewer than three sample times) the static fit of
    ``memory`` (:func:`armkit.world.sensor.estimate_obstacle`) is used, velocity zero.
    The radius is clipped to ``radius_bound`` and the speed to ``speed_bound``.

    Parameters
    ----------
    memory : ndarray, shape (..., 11)
    motion : ndarray, shape (..., MOTION_SIZE)
    time : float
        When the centre is wanted [s] (the clock of the recorded times).
    radius_bound, speed_bound : float
        [m], [m/s].
    pivot : float
        Smallest scaled Cholesky pivot of a determined fit.

    Returns
    -------
    MovingEstimate
    """
    static = estimate_obstacle(memory, radius_bound)
    shape = memory.shape[:-1]
    flat = np.ascontiguousarray(motion.reshape(-1, MOTION_SIZE))
    theta, ok = _moving_fit(flat, pivot)
    ok = ok.reshape(shape) & static.known
    theta = theta.reshape(shape + (7,))
    c = 0.5 * np.stack((theta[..., 0], theta[..., 2]), axis=-1)
    v = 0.5 * np.stack((theta[..., 1], theta[..., 3]), axis=-1)
    r2 = c[..., 0] ** 2 + c[..., 1] ** 2 + theta[..., 4]
    radius = np.clip(np.sqrt(np.maximum(r2, 0.0)), 0.0, radius_bound)
    now = c + v * time
    speed = np.hypot(v[..., 0], v[..., 1])
    v = v * np.where(speed > speed_bound, speed_bound / np.where(speed > 0, speed, 1.0),
                     1.0)[..., None]
    center = np.where(ok[..., None], now, static.center)
    return MovingEstimate(center, np.where(ok, radius, static.radius), static.known,
                          np.where(ok[..., None], v, 0.0), ok)
