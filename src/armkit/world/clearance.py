r"""Clearance functions H(q) between a planar chain and a disc, and their gradients.

Two clearance functions of the seed's Exercise 1:

``"skeleton"`` — eq. (1), the whole robot: the smallest distance between any link
segment and the obstacle,

.. math:: H(q) = \min_k \operatorname{dist}(\overline{p_k p_{k+1}}, O);

``"points"`` — eq. (2), control points only: joints 2 .. n and the end effector,

.. math:: H(q) = \min_{i = 1..n} \lVert p_i(q) - o \rVert - R.

Both are continuous; their gradients jump where the critical link (or point)
changes. Away from those places the gradient is exact: with the critical point
:math:`c` on link :math:`k` and the unit clearance direction
:math:`n = (c - o) / \lVert c - o \rVert`, the envelope theorem gives

.. math:: \nabla_q H = J_c^T n, \qquad
          \frac{\partial H}{\partial q_j} = (c - p_j) \times n \ (j \le k),
          \quad 0 \ (j > k).
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np

from armkit.errors import ModelError
from armkit.world.clearance_kernel import link_clearances_kernel, skeleton_value_kernel
from armkit.world.geometry import point_segment_distance
from armkit.world.kinematics import cross2

ClearanceKind = Literal["skeleton", "points"]
CLEARANCE_KINDS: tuple[ClearanceKind, ...] = ("skeleton", "points")


class Clearance(NamedTuple):
    r"""A clearance value with what its gradient is made of.

    Attributes
    ----------
    H : ndarray, shape (...)
        Clearance [m]; ``inf`` where no obstacle is known, negative inside the obstacle.
    gradient : ndarray, shape (..., n)
        :math:`\nabla_q H` [m/rad] (zeros where ``H`` is ``inf``).
    point : ndarray, shape (..., 2)
        The robot's critical (closest) point [m].
    direction : ndarray, shape (..., 2)
        Unit vector from the obstacle centre to the critical point (zeros if undefined).
    link : ndarray of int, shape (...)
        The link carrying the critical point (0-based).
    """

    H: np.ndarray
    gradient: np.ndarray
    point: np.ndarray
    direction: np.ndarray
    link: np.ndarray


class LinkClearances(NamedTuple):
    r"""Clearance of every link (``"skeleton"``) or control point (``"points"``).

    Attributes
    ----------
    H : ndarray, shape (..., n)
        [m]; ``inf`` where no obstacle is known.
    gradient : ndarray, shape (..., n, n)
        ``gradient[..., k, :]`` is :math:`\nabla_q H_k` [m/rad].
    point : ndarray, shape (..., n, 2)
        Closest point of each link (or the control point) [m].
    direction : ndarray, shape (..., n, 2)
        Unit vectors from the obstacle centre to those points.
    rate : ndarray, shape (..., n), optional
        :math:`\partial H_k / \partial t = -n_k \cdot v_o` [m/s] for an obstacle moving at
        :math:`v_o` (None: static obstacles).

    With several obstacles (:func:`obstacles_link_clearances`) the last axis runs over
    obstacles x links (obstacle-major), one entry per link and obstacle.
    """

    H: np.ndarray
    gradient: np.ndarray
    point: np.ndarray
    direction: np.ndarray
    rate: np.ndarray | None = None


def link_clearances(points: np.ndarray, center: np.ndarray, radius: np.ndarray | float,
                    kind: ClearanceKind = "skeleton", known: np.ndarray | None = None
                    ) -> LinkClearances:
    r"""Clearance and gradient of each link (or control point) separately.

    :math:`H = \min_k H_k` is :func:`compute_clearance`; the per-link terms are what a
    controller with one constraint per link needs. Parameters as there.
    """
    points = np.asarray(points, dtype=float)
    center = np.asarray(center, dtype=float)
    radius = np.asarray(radius, dtype=float)
    m = points.shape[0] if points.ndim == 3 else -1
    if m > 0 and center.shape == (m, 2) and kind in CLEARANCE_KINDS:
        # a batch (m, n + 1, 2): the numba kernel, same operations, same bits
        known_m = (np.ones(m, bool) if known is None
                   else np.broadcast_to(np.asarray(known, dtype=bool), (m,)))
        return LinkClearances(*link_clearances_kernel(
            np.ascontiguousarray(points), np.ascontiguousarray(center),
            np.ascontiguousarray(np.broadcast_to(radius, (m,))),
            np.ascontiguousarray(known_m), kind == "points"))
    return _link_clearances_numpy(points, center, radius, kind, known)


def _link_clearances_numpy(points: np.ndarray, center: np.ndarray, radius: np.ndarray,
                           kind: ClearanceKind, known: np.ndarray | None) -> LinkClearances:
    """:func:`link_clearances` for any batch shape, in NumPy."""
    n = points.shape[-2] - 1
    if kind == "skeleton":
        seg = point_segment_distance(center[..., None, :], points[..., :n, :], points[..., 1:, :])
        candidates, distances = seg.closest, seg.distance  # (..., n, 2), (..., n)
    elif kind == "points":
        candidates = points[..., 1:, :]
        diff = candidates - center[..., None, :]
        distances = np.sqrt(diff[..., 0] ** 2 + diff[..., 1] ** 2)
    else:
        raise ModelError(f"clearance kind must be one of {CLEARANCE_KINDS}, got {kind!r}")
    away = candidates - center[..., None, :]
    safe = np.where(distances > 0.0, distances, 1.0)
    direction = np.where((distances > 0.0)[..., None], away / safe[..., None], 0.0)
    # gradient[k, j] = (c_k - p_j) x n_k for j <= k
    rel = candidates[..., :, None, :] - points[..., None, :n, :]
    moves = np.arange(n)[None, :] <= np.arange(n)[:, None]
    gradient = np.where(moves, cross2(rel, direction[..., :, None, :]), 0.0)
    H = distances - radius[..., None]
    if known is not None:
        known = np.asarray(known, dtype=bool)
        H = np.where(known[..., None], H, np.inf)
        gradient = np.where(known[..., None, None], gradient, 0.0)
    return LinkClearances(H, gradient, candidates, direction)


def obstacles_link_clearances(points: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                              kind: ClearanceKind = "skeleton",
                              known: np.ndarray | None = None,
                              velocity: np.ndarray | None = None) -> LinkClearances:
    r"""Per-link clearances to each of K obstacles, as one axis of K x n entries.

    Entry ``j n + k`` is link k's clearance to obstacle j (:func:`link_clearances`), so a
    law's minimum (or soft minimum) over the last axis runs over links and obstacles, and
    a barrier per entry is a barrier per link and obstacle. With K = 1 it is exactly
    :func:`link_clearances`.

    Parameters
    ----------
    points : ndarray, shape (m, n + 1, 2)
    centers : ndarray, shape (m, K, 2)
    radii : ndarray, shape (m, K)
    kind : {"skeleton", "points"}
    known : ndarray of bool, shape (m, K), optional
    velocity : ndarray, shape (m, K, 2), optional
        The obstacles' velocities [m/s]: fills ``rate``.

    Returns
    -------
    LinkClearances
        Shapes (m, K n), (m, K n, n), (m, K n, 2), (m, K n, 2), (m, K n).
    """
    K = centers.shape[-2]
    parts = [link_clearances(points, centers[..., j, :], radii[..., j], kind,
                             None if known is None else known[..., j]) for j in range(K)]
    if K == 1:
        links = parts[0]
    else:
        links = LinkClearances(*(np.concatenate(field, axis=1)
                                 for field in zip(*(p[:4] for p in parts), strict=True)))
    if velocity is None:
        return links
    n = points.shape[-2] - 1
    v = np.repeat(velocity, n, axis=-2)                                  # (m, K n, 2)
    rate = -(links.direction[..., 0] * v[..., 0] + links.direction[..., 1] * v[..., 1])
    return links._replace(rate=np.where(np.isfinite(links.H), rate, 0.0))


def compute_clearance(points: np.ndarray, center: np.ndarray, radius: np.ndarray | float,
                      kind: ClearanceKind = "skeleton", known: np.ndarray | None = None
                      ) -> Clearance:
    """Clearance between the chain and the disc (``center``, ``radius``), with its gradient.

    Parameters
    ----------
    points : ndarray, shape (..., n + 1, 2)
        Chain points (:func:`armkit.world.kinematics.chain_points`) [m].
    center : ndarray, shape (..., 2)
        Obstacle centre [m].
    radius : float or ndarray, shape (...)
        Obstacle radius [m].
    kind : {"skeleton", "points"}
        Eq. (1) (whole skeleton) or eq. (2) (joints 2..n and the end effector).
    known : ndarray of bool, shape (...), optional
        Where an obstacle is known; elsewhere ``H = inf`` and the gradient is zero.

    Returns
    -------
    Clearance

    Examples
    --------
    >>> from armkit.world.kinematics import chain_points
    >>> P = chain_points([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])
    >>> c = compute_clearance(P, np.array([1.5, 1.0]), 0.25)
    >>> float(c.H), c.gradient.round(6).tolist()
    (0.75, [-1.5, -0.5, 0.0])
    """
    links = link_clearances(points, center, radius, kind, known)
    link = np.argmin(links.H, axis=-1)
    H = np.take_along_axis(links.H, link[..., None], axis=-1)[..., 0]
    gradient = np.take_along_axis(links.gradient, link[..., None, None], axis=-2)[..., 0, :]
    point = np.take_along_axis(links.point, link[..., None, None], axis=-2)[..., 0, :]
    direction = np.take_along_axis(links.direction, link[..., None, None], axis=-2)[..., 0, :]
    return Clearance(H, gradient, point, direction, link)


def skeleton_clearance_value(points: np.ndarray, center: np.ndarray,
                             radius: np.ndarray | float) -> np.ndarray:
    """Only the value of eq. (1) (no gradient): the collision check of the simulator.

    Returns
    -------
    ndarray, shape (...)
        [m].
    """
    center = np.asarray(center, dtype=float)
    if points.ndim == 3 and center.shape == (points.shape[0], 2):
        return skeleton_value_kernel(
            np.ascontiguousarray(points, dtype=float), np.ascontiguousarray(center),
            np.ascontiguousarray(np.broadcast_to(np.asarray(radius, dtype=float),
                                                 (points.shape[0],))))
    n = points.shape[-2] - 1
    seg = point_segment_distance(np.asarray(center)[..., None, :], points[..., :n, :],
                                 points[..., 1:, :])
    return seg.distance.min(axis=-1) - np.asarray(radius, dtype=float)
