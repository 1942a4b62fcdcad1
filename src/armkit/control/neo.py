r"""The nominal command of a NEO-style QP (Haviland & Corke, RA-L 2021).

NEO ("a novel expeditious optimisation algorithm for reactive motion control of
manipulators") solves, at every sample,

.. math:: \min_{\dot q, \delta}\ \tfrac12 \lambda_q \lVert\dot q\rVert^2
   + \tfrac12 \lambda_\delta \lVert\delta\rVert^2 - k_m J_m^T \dot q
   \quad \text{s.t.}\quad J \dot q + \delta = \dot r,\quad
   \nabla H_k^T \dot q \ge -\xi \frac{H_k - d_s}{d_i - d_s}\ (H_k < d_i),

with a slack :math:`\delta` on the path (the end effector may leave it when the
constraints demand), velocity dampers on every link within the influence distance
:math:`d_i` (stopping distance :math:`d_s`, gain :math:`\xi`) and the gradient
:math:`J_m` of the manipulability :math:`w = \sqrt{\det J J^T}` in the cost. Eliminating
:math:`\delta` leaves :math:`\min \lVert J\dot q - \dot r\rVert^2 + \mu \lVert\dot q\rVert^2
- (2 k_m/\lambda_\delta) J_m^T \dot q` with :math:`\mu = \lambda_q/\lambda_\delta`, whose
unconstrained minimiser (this module) is

.. math:: \dot q_0 = J^T (J J^T + \mu I)^{-1} \dot r + k (J^T J + \mu I)^{-1} J_m ,

and the constrained one is the barrier QP of :mod:`armkit.control.avoidance` around
:math:`\dot q_0`. The joint-velocity limits are applied afterwards by uniform scaling
(as for the other laws), not as QP bounds.
"""

from __future__ import annotations

import numpy as np

from armkit.control.redundancy.batched import dot_last, matvec, pseudoinverse


def manipulability_gradient(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""Return the manipulability :math:`w = \sqrt{\det J J^T}` of a planar chain, its gradient.

    With :math:`J_i = R_{90}(p_e - p_{i-1})`, :math:`\partial J_i / \partial q_j =
    -(p_e - p_{\max(i, j) - 1})` and :math:`\partial w / \partial q_j = w\,
    \operatorname{tr}(J^\# \partial J / \partial q_j)`.

    Parameters
    ----------
    points : ndarray, shape (..., n + 1, 2)

    Returns
    -------
    w : ndarray, shape (...)
        [m²].
    gradient : ndarray, shape (..., n)
        [m²/rad].
    """
    n = points.shape[-2] - 1
    rel = points[..., n:, :] - points[..., :n, :]                 # (..., n, 2): p_e - p_i
    J = np.stack((-rel[..., 1], rel[..., 0]), axis=-2)            # (..., 2, n)
    gram = dot_last(J[..., :, None, :], J[..., None, :, :])       # (..., 2, 2)
    det = gram[..., 0, 0] * gram[..., 1, 1] - gram[..., 0, 1] * gram[..., 1, 0]
    w = np.sqrt(np.maximum(det, 0.0))
    J_pinv = pseudoinverse(J)                                     # (..., n, 2)
    gradient = np.zeros(points.shape[:-2] + (n,))
    for j in range(n):
        # dJ/dq_j: column i is -(p_e - p_max(i,j)) (0-based points index max(i, j))
        index = np.maximum(np.arange(n), j)
        dJ = -np.swapaxes(rel[..., index, :], -1, -2)             # (..., 2, n)
        gradient[..., j] = w * sum(dot_last(J_pinv[..., i, :], dJ[..., :, i])
                                   for i in range(n))
    return w, gradient


def neo_nominal(J: np.ndarray, points: np.ndarray, reference: np.ndarray, mu: float,
                gain: float) -> np.ndarray:
    r"""Unconstrained minimiser :math:`\dot q_0` of the NEO cost (module docstring).

    Parameters
    ----------
    J : ndarray, shape (..., 2, n)
    points : ndarray, shape (..., n + 1, 2)
    reference : ndarray, shape (..., 2)
        :math:`\dot r` [m/s].
    mu : float
        :math:`\lambda_q / \lambda_\delta`.
    gain : float
        Weight k of the manipulability gradient [1/s].
    """
    inner = pseudoinverse(J, mu)                                  # J^T (J J^T + mu I)^-1
    dq = matvec(inner, reference)
    if gain > 0.0:
        _, g = manipulability_gradient(points)
        # (J^T J + mu I)^-1 g = (g - J^T (J J^T + mu I)^-1 J g) / mu   (Woodbury)
        dq = dq + gain * (g - matvec(inner, matvec(J, g))) / mu
    return dq
