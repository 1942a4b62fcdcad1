r"""Sensor-based obstacle-avoidance laws for a redundant arm driven by joint velocities.

All laws share the Cartesian reference velocity of the seed's Exercise 1,
:math:`\dot r = \dot p_d + K_P (p_d - p)`, and a clearance :math:`H(q)` with gradient
:math:`\nabla_q H` computed from the controller's *estimate* of the obstacle.

``switching`` — the seed's law (3), exactly:

.. math:: \dot q = \begin{cases}
   J^\# \dot r + (I - J^\# J)\, \alpha \nabla_q H & H > \epsilon \\
   \alpha \nabla_q H & H \le \epsilon \end{cases}

``task-priority`` — footnote 1 of the seed: avoidance as a 1-D task along the
clearance direction (Jacobian :math:`J_o = \nabla_q H^T`, H the soft minimum over the
links, :func:`soft_clearance`) with the end-effector task in
its null space, blended in by a smooth activation :math:`\lambda(H)` (smoothstep, 1 at
:math:`H \le \epsilon`, 0 at :math:`H \ge d_{act}`) so the command has no jumps:

.. math:: \dot q = (1 - \lambda)\dot q_{track} + \lambda \left[J_o^\# \dot h^* +
   (J P_o)^\# (\dot r - J J_o^\# \dot h^*)\right], \quad
   \dot h^* = \max(k_o (d_{act} - H),\ J_o \dot q_{track}),

where :math:`\dot q_{track}` is the upper branch of (3).

``cbf-qp`` — a control-barrier-function quadratic program with one barrier per link,

.. math:: \min_{\dot q} \lVert J \dot q - \dot r \rVert^2
   + \mu \lVert \dot q - \dot q_{track} \rVert^2 \ \text{s.t.}\
   \nabla_q H_k^T \dot q \ge -\gamma (H_k - \epsilon),

solved exactly by active-set enumeration (:func:`barrier_qp`; the unconstrained
minimiser is :math:`\dot q_{track}`, and with one active barrier the solution is the
closed form :math:`\dot q_{track} + Q^{-1} \nabla H_k\, s / (\nabla H_k^T Q^{-1}
\nabla H_k)`, :math:`Q = J^T J + \mu I`, inverted by Woodbury with a 2x2 inverse).
``task-priority`` and ``cbf-qp`` use the soft minimum over links (:func:`soft_clearance`)
for the null-space gradient, so their commands do not jump when the critical link changes.

``predictive`` — a short-horizon sampling MPC over joint velocities with the clearance
as a constraint, side selection and a look term (:mod:`armkit.control.predictive`).

``neo`` — the NEO QP of Haviland & Corke (2021): slack on the path, velocity dampers on
every link within the influence distance, manipulability in the cost
(:mod:`armkit.control.neo`; solved by :func:`barrier_qp` around its nominal command).

Every law is then scaled uniformly into the joint-velocity limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal, NamedTuple

import numpy as np

from armkit.control.kernels import tracking_kernel
from armkit.control.neo import neo_nominal
from armkit.control.predictive import STATE_SIZE, path_normal, predictive_kernel
from armkit.control.redundancy import Task, task_priority
from armkit.control.redundancy.batched import (
    dot_last,
    matvec,
    pseudoinverse,
    saturate,
    singularity_damping,
)
from armkit.errors import ModelError
from armkit.world.clearance import Clearance, ClearanceKind, LinkClearances
from armkit.world.kinematics import chain_points

Scheme = Literal["switching", "task-priority", "cbf-qp", "predictive", "neo"]
SCHEMES: tuple[Scheme, ...] = ("switching", "task-priority", "cbf-qp", "predictive", "neo")
SIDES = ("away", "base", "free")


@dataclass(frozen=True)
class AvoidanceController:
    r"""Parameters of one avoidance law.

    Parameters
    ----------
    scheme : {"switching", "task-priority", "cbf-qp"}
    label : str
        Name used in results (defaults to the scheme).
    clearance : {"skeleton", "points"}
        Eq. (1) or eq. (2) of the seed.
    epsilon : float
        Clearance threshold :math:`\epsilon` [m].
    alpha : float
        Step size of the gradient :math:`\alpha` [rad²/(m s)].
    Kp : tuple of tuple of float
        Cartesian error gain (2x2) [1/s].
    activation : float
        ``task-priority``: :math:`d_{act}` where avoidance starts to blend in [m].
    k_avoid : float
        ``task-priority``: clearance-rate gain :math:`k_o` [1/s].
    gamma : float
        ``cbf-qp``: barrier rate :math:`\gamma` [1/s].
    mu : float
        ``cbf-qp``: weight :math:`\mu` of staying close to the tracking command.
    constraints : int
        ``cbf-qp``: how many of the most critical links carry a barrier constraint.
    smoothing : float
        ``task-priority``, ``cbf-qp``: length :math:`1/\kappa` of the soft minimum over
        links used for the avoidance task and the null-space gradient [m].
    horizon : float
        ``predictive``: prediction horizon [s] (``horizon_steps`` samples).
    horizon_steps : int
        ``predictive``: samples of the rollout.
    side : {"base", "free"}
        ``predictive``: sideways deviations only to the base's side of the path, or both.
    look : float
        ``predictive``: weight of the look term (links within ``look_reach`` of the sensor).
    look_reach : float
        ``predictive``: distance of the joints from the end effector beyond which the look
        term grows [m].
    manipulability : float
        ``neo``: weight of the manipulability gradient in the cost [1/s].
    escape : float
        ``predictive``: time without progress towards B [s] after which the law escapes
        (wider self-motion search, both sides, margins that let it reach B); 0 = never.
    clearance_steps : int
        ``predictive``: samples past the horizon (same spacing) where only the clearance
        is predicted, a softer constraint (sweeps of the inner links seen earlier).
    goal_side : float
        ``predictive``: when the known obstacle nearest B is within this gap of B [m] and
        on the base's side of B, both sides of the path are allowed (0 = never).
    stop_at_goal : bool
        ``predictive``: the rollouts stop moving when the reference reaches B (at least
        one sample of motion), instead of holding the velocity past B.
    """

    scheme: Scheme
    label: str = ""
    clearance: ClearanceKind = "skeleton"
    epsilon: float = 0.1
    alpha: float = 1.0
    Kp: tuple = ((5.0, 0.0), (0.0, 5.0))
    activation: float = 0.3
    k_avoid: float = 2.0
    gamma: float = 5.0
    mu: float = 1e-2
    constraints: int = 3
    smoothing: float = 0.05
    horizon: float = 1.0
    horizon_steps: int = 4
    side: str = "base"
    look: float = 0.0
    look_reach: float = 1.3
    manipulability: float = 0.0
    escape: float = 0.5
    clearance_steps: int = 2
    goal_side: float = 0.3
    stop_at_goal: bool = True
    extra: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def name(self) -> str:
        """The label, or the scheme if none was given."""
        return self.label or self.scheme


class Context(NamedTuple):
    """What the model-based laws (``predictive``, ``neo``) need beyond the Jacobian.

    Attributes
    ----------
    q : ndarray, shape (m, n)
        Joint angles [rad].
    lengths : ndarray, shape (n,)
        Link lengths [m].
    A, B : ndarray, shape (2,)
        Path end points [m].
    center, radius, known : ndarray, shapes (m, K, 2), (m, K), (m, K)
        The controller's estimate of each of K obstacles (never the true ones).
    prev_dq : ndarray, shape (m, n)
        Command of the previous sample [rad/s].
    state : ndarray, shape (m, STATE_SIZE)
        The law's memory (zeros at the start).
    dt : float
        Sample period [s] (the predictive law's stall timer; 0 turns its escape off).
    """

    q: np.ndarray
    lengths: np.ndarray
    A: np.ndarray
    B: np.ndarray
    center: np.ndarray
    radius: np.ndarray
    known: np.ndarray
    prev_dq: np.ndarray
    state: np.ndarray
    dt: float = 0.0
    velocity: np.ndarray | None = None
    """The estimated obstacle velocities (m, K, 2) [m/s] (None: static obstacles)."""


class Command(NamedTuple):
    """A joint-velocity command of a batch.

    Attributes
    ----------
    dq : ndarray, shape (..., n)
        Saturated joint velocities [rad/s].
    mode : ndarray of bool, shape (...)
        The law's discrete state: avoidance branch (``switching``), activation > 0
        (``task-priority``), barrier constraint active (``cbf-qp``).
    scale : ndarray, shape (...)
        Factor applied by the joint-velocity saturation.
    state : ndarray or None
        The law's memory after this sample (``predictive``), else None.
    """

    dq: np.ndarray
    mode: np.ndarray
    scale: np.ndarray
    state: np.ndarray | None = None


def smoothstep(x: np.ndarray) -> np.ndarray:
    """:math:`3x^2 - 2x^3` on [0, 1], 0 below and 1 above (C¹)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def tracking_command(controller: AvoidanceController, J: np.ndarray, reference: np.ndarray,
                     clearance: Clearance) -> np.ndarray:
    r"""Return the upper branch of law (3): :math:`J^\# \dot r + (I - J^\# J) \alpha \nabla_q H`."""
    gradient = np.asarray(clearance.gradient, dtype=float)
    if (J.ndim == 3 and J.shape[1] == 2 and reference.shape == (J.shape[0], 2)
            and gradient.shape == (J.shape[0], J.shape[2])):
        # a batch: the numba kernel of the same operations (identical bits)
        return tracking_kernel(J, reference, gradient, float(controller.alpha),
                               _DAMPING_THRESHOLD ** 2, _DAMPING_LARGEST)
    J_pinv = pseudoinverse(J, singularity_damping(J, _DAMPING_THRESHOLD, _DAMPING_LARGEST))
    gradient = controller.alpha * gradient
    return matvec(J_pinv, reference - matvec(J, gradient)) + gradient


_DAMPING_THRESHOLD, _DAMPING_LARGEST = 1e-2, 1e-2  # singularity_damping's defaults


def select_critical(links: LinkClearances) -> Clearance:
    """Return the critical link's clearance (the minimum over links) from per-link values."""
    link = np.argmin(links.H, axis=-1)
    if links.H.ndim == 2:  # a batch: a plain gather (the same values, less overhead)
        rows = np.arange(link.shape[0])
        return Clearance(links.H[rows, link], links.gradient[rows, link],
                         links.point[rows, link], links.direction[rows, link], link)
    pick = link[..., None, None]
    return Clearance(np.take_along_axis(links.H, link[..., None], axis=-1)[..., 0],
                     np.take_along_axis(links.gradient, pick, axis=-2)[..., 0, :],
                     np.take_along_axis(links.point, pick, axis=-2)[..., 0, :],
                     np.take_along_axis(links.direction, pick, axis=-2)[..., 0, :], link)


def soft_clearance(links: LinkClearances, smoothing: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Soft minimum of the link clearances and its gradient.

    .. math:: H_s = -\tfrac{1}{\kappa} \log \sum_k e^{-\kappa H_k} \le \min_k H_k, \qquad
       \nabla_q H_s = \sum_k w_k \nabla_q H_k, \quad w = \operatorname{softmax}(-\kappa H),

    with :math:`\kappa` = 1 / ``smoothing``. Unlike the minimum, its gradient does not jump
    when the critical link changes, and keeping :math:`H_s > 0` keeps every link clear.

    Returns
    -------
    H : ndarray, shape (...)
        [m] (``inf`` where no obstacle is known).
    gradient : ndarray, shape (..., n)
    """
    kappa = 1.0 / smoothing
    H_min = links.H.min(axis=-1)
    known = np.isfinite(H_min)
    shifted = np.where(known[..., None], links.H - np.where(known, H_min, 0.0)[..., None], 0.0)
    weights = np.exp(-kappa * shifted)
    total = weights.sum(-1)
    H = np.where(known, H_min - np.log(total) / kappa, np.inf)
    gradient = dot_last(np.swapaxes(links.gradient, -1, -2),
                        (weights / total[..., None])[..., None, :])
    return H, np.where(known[..., None], gradient, 0.0)


def solve_small(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``A x = b`` for batches of small systems, elementwise over the batch.

    Cramer's rule for 1x1, 2x2 and 3x3, Gaussian elimination with partial pivoting
    (:func:`_eliminate`) for larger ones (``[[controllers]] constraints`` up to 6 on
    arms of 4 or more links). Elementwise, so a batch of one gives exactly the numbers of
    a larger batch. Singular systems give non-finite entries (their candidates are then
    rejected by the caller), never an exception.
    """
    k = A.shape[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        if k == 1:
            return b / A[..., 0, :]
        if k == 2:
            det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
            x0 = (b[..., 0] * A[..., 1, 1] - A[..., 0, 1] * b[..., 1]) / det
            x1 = (A[..., 0, 0] * b[..., 1] - b[..., 0] * A[..., 1, 0]) / det
            return np.stack((x0, x1), axis=-1)
        if k == 3:
            def det3(M0, M1, M2):
                return (M0[..., 0] * (M1[..., 1] * M2[..., 2] - M1[..., 2] * M2[..., 1])
                        - M0[..., 1] * (M1[..., 0] * M2[..., 2] - M1[..., 2] * M2[..., 0])
                        + M0[..., 2] * (M1[..., 0] * M2[..., 1] - M1[..., 1] * M2[..., 0]))
            rows = [A[..., i, :] for i in range(3)]
            det = det3(*rows)
            out = []
            for j in range(3):
                replaced = [np.concatenate((r[..., :j], b[..., i:i + 1], r[..., j + 1:]), axis=-1)
                            for i, r in enumerate(rows)]
                out.append(det3(*replaced) / det)
            return np.stack(out, axis=-1)
        return _eliminate(A, b)


def _eliminate(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Gaussian elimination with partial pivoting on a batch (..., k, k), elementwise.

    Each system picks its own pivot rows (``np.take_along_axis``), so its numbers do not
    depend on the other systems of the batch. A zero pivot gives non-finite entries.
    """
    k = A.shape[-1]
    M = np.concatenate((A, b[..., None]), axis=-1).astype(float)   # (..., k, k + 1)
    rows = np.arange(k)
    for col in range(k):
        pivot = col + np.argmax(np.abs(M[..., col:, col]), axis=-1)  # (...)
        order = np.broadcast_to(rows, M.shape[:-1]).copy()
        order[..., col] = pivot
        np.put_along_axis(order, pivot[..., None], col, axis=-1)
        M = np.take_along_axis(M, order[..., None], axis=-2)
        for r in range(col + 1, k):
            factor = M[..., r, col] / M[..., col, col]
            M[..., r, :] = M[..., r, :] - factor[..., None] * M[..., col, :]
    x = np.zeros(M.shape[:-1])
    for r in range(k - 1, -1, -1):
        tail = (M[..., r, r + 1:k] * x[..., r + 1:]).sum(-1) if r + 1 < k else 0.0
        x[..., r] = (M[..., r, k] - tail) / M[..., r, r]
    return x


def barrier_qp(controller: AvoidanceController, J: np.ndarray, nominal: np.ndarray,
               links: LinkClearances, constraints: int = 3) -> tuple[np.ndarray, np.ndarray]:
    r"""Solve the CBF quadratic program, one barrier constraint per link, exactly.

    .. math:: \min_{\dot q} \tfrac12 (\dot q - \dot q_0)^T Q (\dot q - \dot q_0)
       \ \text{s.t.}\ \nabla_q H_k^T \dot q \ge -\gamma (H_k - \epsilon),

    with :math:`Q = J^T J + \mu I` and :math:`\dot q_0` = ``nominal``, which satisfies
    :math:`J \dot q_0 = \dot r`: so this is :math:`\min \lVert J\dot q - \dot r\rVert^2 +
    \mu \lVert \dot q - \dot q_0 \rVert^2`. The ``constraints`` most critical links
    carry a constraint. Active-set enumeration: for every subset S of them the KKT point
    :math:`\dot q_S = \dot q_0 + Q^{-1} G_S^T \lambda_S`,
    :math:`(G_S Q^{-1} G_S^T) \lambda_S = h_S - G_S \dot q_0`; the feasible one with
    :math:`\lambda_S \ge 0` is the optimum (the problem is strictly convex). With one
    constraint this is the closed form. :math:`Q^{-1} g = (g - J^T (\mu I + J J^T)^{-1} J g)
    /\mu` (Woodbury, a 2x2 inverse).

    Returns
    -------
    dq : ndarray, shape (..., n)
    active : ndarray of bool, shape (...)
        Some barrier constraint is active.
    """
    mu = controller.mu
    m = min(constraints, links.H.shape[-1])
    order = np.argsort(links.H, axis=-1, kind="stable")[..., :m]
    H = np.take_along_axis(links.H, order, axis=-1)
    G = np.take_along_axis(links.gradient, order[..., None], axis=-2)   # (..., m, n)
    finite = np.isfinite(H)
    h = np.where(finite, -controller.gamma * (np.where(finite, H, 0.0) - controller.epsilon),
                 -1e12)
    if links.rate is not None:   # a moving obstacle: dH/dt = grad H . dq + dH/dt|_q
        h = h - np.where(finite, np.take_along_axis(links.rate, order, axis=-1), 0.0)
    slack0 = h - dot_last(G, nominal[..., None, :])                     # (..., m)
    tolerance = 1e-9
    best = nominal.copy()
    best_cost = np.where(np.all(slack0 <= tolerance, axis=-1), 0.0, np.inf)
    active = np.zeros(H.shape[:-1], dtype=bool)
    violated = np.any(slack0 > tolerance, axis=-1)
    if violated.any():
        rows = np.nonzero(violated) if violated.ndim else ()
        # Q^-1 G only where a barrier is violated (row by row, so the same numbers)
        J_rows, G_rows = J[rows], G[rows]
        inner = pseudoinverse(J_rows, mu)
        JG = dot_last(J_rows[..., None, :, :], G_rows[..., :, None, :])  # (..., m, 2)
        MG = (G_rows - dot_last(inner[..., None, :, :], JG[..., :, None, :])) / mu
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            sub = _enumerate_active_sets(G_rows, MG, h[rows], slack0[rows],
                                         finite[rows], nominal[rows], best[rows],
                                         best_cost[rows], active[rows], tolerance)
        best[rows], best_cost[rows], active[rows] = sub
    active &= best_cost > 0.0
    return best, active


def _enumerate_active_sets(G, MG, h, slack0, finite, nominal, best, best_cost, active,
                           tolerance):
    m = G.shape[-2]
    for mask in range(1, 2 ** m):
        S = [k for k in range(m) if mask >> k & 1]
        GS, MGS = G[..., S, :], MG[..., S, :]
        gram = (GS[..., :, None, :] * MGS[..., None, :, :]).sum(-1)
        lam = solve_small(gram, slack0[..., S])
        dq = nominal + (lam[..., :, None] * MGS).sum(-2)
        feasible = (h - (G * dq[..., None, :]).sum(-1) <= tolerance).all(-1)
        valid = (feasible & (lam >= -tolerance).all(-1) & finite[..., S].all(-1)
                 & np.isfinite(lam).all(-1))
        cost = (lam * slack0[..., S]).sum(-1)
        better = valid & (cost < best_cost)
        best = np.where(better[..., None], dq, best)
        best_cost = np.where(better, cost, best_cost)
        active |= better
    return best, best_cost, active


def compute_command(controller: AvoidanceController, J: np.ndarray, p: np.ndarray,
                    p_desired: np.ndarray, v_desired: np.ndarray, links: LinkClearances,
                    dq_max: np.ndarray | float, context: Context | None = None) -> Command:
    """Joint velocities of ``controller`` for a batch of states.

    Parameters
    ----------
    controller : AvoidanceController
    J : ndarray, shape (..., 2, n)
        End-effector Jacobian.
    p, p_desired, v_desired : ndarray, shape (..., 2)
        End-effector position, desired position [m] and desired velocity [m/s].
    links : LinkClearances
        Per-link clearances from the controller's obstacle estimate (the laws use the
        critical one, :func:`select_critical`; ``cbf-qp`` uses all).
    dq_max : float or ndarray, shape (n,)
        Joint-velocity limits [rad/s].
    context : Context, optional
        Needed by ``predictive`` and ``neo``.

    Returns
    -------
    Command
    """
    if controller.scheme == "predictive":
        if context is None:
            raise ModelError("the predictive law needs the arm's state (a Context)")
        n = J.shape[-1]
        # its self-motion direction needs the clearance gradient only for n != 3
        gradient = (soft_clearance(links, controller.smoothing)[1] if n != 3
                    else np.zeros(J.shape[:-2] + (n,)))
        return _predictive(controller, p_desired, v_desired, gradient,
                           np.broadcast_to(np.asarray(dq_max, dtype=float), (n,)), context)
    clearance = select_critical(links)
    if controller.scheme != "switching":
        H_soft, gradient_soft = soft_clearance(links, controller.smoothing)
        clearance = clearance._replace(H=H_soft, gradient=gradient_soft)
    Kp = np.asarray(controller.Kp, dtype=float)
    reference = v_desired + matvec(Kp, p_desired - p)
    H = clearance.H
    dq_track = tracking_command(controller, J, reference, clearance)
    scheme = controller.scheme
    if scheme == "switching":
        mode = H <= controller.epsilon
        dq = np.where(mode[..., None], controller.alpha * clearance.gradient, dq_track)
    elif scheme == "task-priority":
        span = max(controller.activation - controller.epsilon, 1e-9)
        lam = smoothstep((controller.activation - np.where(np.isfinite(H), H, 1e9)) / span)
        mode = lam > 0.0
        J_o = clearance.gradient[..., None, :]
        wanted = controller.k_avoid * (controller.activation - np.where(mode, H, 0.0))
        h_rate = np.maximum(wanted, matvec(J_o, dq_track)[..., 0])
        tasks = (Task(J_o, h_rate[..., None], "clearance"), Task(J, reference, "track"))
        dq_prio = task_priority(tasks, damping=controller.mu, inverse="closed-form").dq
        dq = dq_track + lam[..., None] * (dq_prio - dq_track)
    elif scheme == "cbf-qp":
        dq, mode = barrier_qp(controller, J, dq_track, links, controller.constraints)
    elif scheme == "neo":
        if context is None:
            raise ModelError(f"the {scheme} law needs the arm's state (a Context)")
        dq, mode = _neo(controller, J, reference, links, context)
    else:
        raise ModelError(f"unknown scheme {scheme!r} (expected one of {SCHEMES})")
    dq, scale = saturate(dq, dq_max)
    return Command(dq, mode, scale)


def _neo(controller: AvoidanceController, J: np.ndarray, reference: np.ndarray,
         links: LinkClearances, context: Context) -> tuple[np.ndarray, np.ndarray]:
    """NEO: its nominal command, then velocity dampers on the links within ``activation``."""
    points = chain_points(context.q, context.lengths)
    nominal = neo_nominal(J, points, reference, controller.mu, controller.manipulability)
    d_s, d_i = controller.epsilon, controller.activation
    damper = replace(controller, gamma=controller.gamma / (d_i - d_s), epsilon=d_s)
    influenced = links._replace(H=np.where(links.H < d_i, links.H, np.inf))
    return barrier_qp(damper, J, nominal, influenced, controller.constraints)


def _predictive(controller: AvoidanceController, p_desired: np.ndarray,
                v_desired: np.ndarray, gradient: np.ndarray, dq_max: np.ndarray,
                context: Context) -> Command:
    """Run the sampling MPC of :mod:`armkit.control.predictive` (its own saturation)."""
    c = controller
    reach = c.look_reach
    w_barrier, w_effort, w_jump = PREDICTIVE_WEIGHTS
    params = np.array([c.epsilon, c.activation, c.horizon / c.horizon_steps, c.horizon_steps,
                       *PREDICTIVE_STEPS, w_barrier, c.look, w_effort, w_jump, reach,
                       float(("free", "base", "away").index(c.side)), c.escape,
                       float(context.dt), *PREDICTIVE_ESCAPE, c.clearance_steps,
                       c.goal_side, PREDICTIVE_FAR_WEIGHT, float(c.stop_at_goal)])
    m = context.q.shape[0]
    dq, state, _, mode = predictive_kernel(
        np.ascontiguousarray(context.q, dtype=float), np.asarray(context.lengths, float),
        np.ascontiguousarray(p_desired), np.ascontiguousarray(v_desired),
        np.asarray(context.B, float), path_normal(np.asarray(context.A, float),
                                                  np.asarray(context.B, float)),
        np.asarray(c.Kp, dtype=float), np.ascontiguousarray(context.center),
        np.ascontiguousarray(context.radius), np.ascontiguousarray(context.known),
        np.ascontiguousarray(np.zeros(context.center.shape) if context.velocity is None
                             else context.velocity),
        np.ascontiguousarray(gradient, dtype=float), np.ascontiguousarray(context.prev_dq),
        np.ascontiguousarray(context.state[:, :STATE_SIZE]), np.ascontiguousarray(dq_max),
        params)
    return Command(dq, mode, np.ones(m), state)


PREDICTIVE_STEPS = (0.005, 0.0, 0.02, 0.6, 1.0)
"""``predictive``: parameter steps per sample (delta_a [m], unused, delta_c [rad/s]) and
the bounds a_max [m] of the sideways offset of the reference, c_max [rad/s]."""
PREDICTIVE_WEIGHTS = (1e3, 1e-3, 0.1)
"""``predictive``: weights w_barrier, w_effort [m²s²], w_jump [m²s²/rad²] of the cost."""
PREDICTIVE_FAR_WEIGHT = 1e3
"""``predictive``: the weight of a predicted clearance below epsilon in the samples past
the horizon (``clearance_steps``): far above the tracking cost, far below the horizon's
own constraint (10⁶), so it ranks the candidates that keep the horizon's constraint."""
PREDICTIVE_ESCAPE = (0.01, 4.0, 0.2)
"""``predictive``: the progress [m] that resets the stall timer, the factor of the
parameter steps while stalled, and (as a fraction of epsilon) the gap between B and the
estimated obstacle below which the margins are not lowered (:func:`goal_margins`)."""
