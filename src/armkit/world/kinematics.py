r"""Forward kinematics of planar nR chains, vectorized over leading batch axes.

This is armkit's own NumPy implementation, written for speed in the episode
simulator; :mod:`armkit.model` derives the same kinematics symbolically and the
tests check that the two agree.

Conventions (``docs/conventions.md``): link ``i`` lies along its own x axis; the
joint angles are relative, so the absolute angle of link ``i`` is
:math:`\theta_i = q_1 + \dots + q_i`. The points of the chain are the base
:math:`p_0 = 0`, the joints :math:`p_1, \dots, p_{n-1}` (joint 2 .. joint n) and the
end effector :math:`p_n`.
"""

from __future__ import annotations

import numpy as np


def chain_points(q: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Return the points of a planar nR chain.

    Parameters
    ----------
    q : array-like, shape (..., n)
        Joint angles [rad].
    lengths : array-like, shape (n,)
        Link lengths [m].

    Returns
    -------
    points : ndarray, shape (..., n + 1, 2)
        ``points[..., 0, :]`` is the base (the origin), ``points[..., i, :]`` the
        position of joint ``i + 1`` and ``points[..., n, :]`` the end effector [m].

    Examples
    --------
    >>> chain_points([0.0, np.pi / 2], [1.0, 1.0]).round(12)[-1]
    array([1., 1.])
    """
    q = np.asarray(q, dtype=float)
    lengths = np.asarray(lengths, dtype=float)
    n = q.shape[-1]
    points = np.zeros(q.shape[:-1] + (n + 1, 2))
    theta = np.zeros(q.shape[:-1])
    x = np.zeros(q.shape[:-1])
    y = np.zeros(q.shape[:-1])
    for i in range(n):  # left-to-right sums, as np.cumsum, but without strided passes
        theta = theta + q[..., i]
        x = x + lengths[i] * np.cos(theta)
        y = y + lengths[i] * np.sin(theta)
        points[..., i + 1, 0] = x
        points[..., i + 1, 1] = y
    return points


def point_jacobian(points: np.ndarray, point: np.ndarray, link: np.ndarray | int) -> np.ndarray:
    r"""Jacobian of a point carried by a link of the chain.

    The point is fixed on link ``link`` (0-based: link 0 goes from the base to joint 2),
    so joints ``0 .. link`` move it and the others do not. Column ``j`` is
    :math:`\partial p / \partial q_j = (p - p_j)^{\perp}` with
    :math:`(x, y)^{\perp} = (-y, x)`.

    Parameters
    ----------
    points : ndarray, shape (..., n + 1, 2)
        Chain points from :func:`chain_points` [m].
    point : ndarray, shape (..., 2)
        The point [m].
    link : int or ndarray of int, shape (...)
        Index of the link carrying it.

    Returns
    -------
    J : ndarray, shape (..., 2, n)
    """
    n = points.shape[-2] - 1
    rel = point[..., None, :] - points[..., :n, :]  # (..., n, 2)
    moves = np.arange(n) <= np.asarray(link)[..., None]
    J = np.stack((-rel[..., 1], rel[..., 0]), axis=-2)
    return J * moves[..., None, :]


def end_effector_jacobian(points: np.ndarray) -> np.ndarray:
    r"""Jacobian of the end-effector position, shape ``(..., 2, n)``.

    For the 3R arm this is the seed's matrix of Exercise 1,
    :math:`J_{1j} = -\sum_{i \ge j} l_i s_{1..i}`, :math:`J_{2j} = \sum_{i \ge j} l_i c_{1..i}`.
    """
    n = points.shape[-2] - 1
    rel = points[..., n:, :] - points[..., :n, :]
    return np.stack((-rel[..., 1], rel[..., 0]), axis=-2)


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the scalar cross product :math:`a_x b_y - a_y b_x` over the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
