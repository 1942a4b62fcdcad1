r"""A short-horizon predictive avoidance law over joint velocities (sampling MPC).

At every sample the law builds a small set of candidate joint velocities around the one
it chose at the previous sample, rolls each one out over a short horizon on the
controller's own model (the arm's kinematics and its *estimate* of the obstacle, never
the true one) and applies the cheapest. A candidate is

.. math:: \dot q_c = \operatorname{sat}\big(J^\#(\dot r + a\,K_P u_\perp) + c\,z\big),
   \qquad (a, c) \in (a, c)_{prev} + (\delta_a, \delta_c)\,\{0, \pm 1, \pm 4\}^2,

with :math:`u_\perp` the unit normal of the path pointing to the base's side, ``a`` a
sideways offset of the reference [m], ``z`` a unit self-motion direction (the null
vector :math:`J_1 \times J_2` of J for n = 3, else the normalised null-space projection
of the clearance gradient, or of the last joint's axis while no obstacle is known) and
``c`` its speed [rad/s]. Moving the parameters by at most four steps per sample bounds
the change of the command, so the law cannot chatter. Holding :math:`\dot q_c` for the
horizon (``steps`` samples of ``step`` seconds), its cost is

.. math:: \sum_j \lVert p(q_j) - p_d(t + \tau_j)\rVert^2
   + w_b \sum_j \max(0, d_s - H(q_j))^2 + w_v \sum_j V(q_j)
   + w_u (a^2 + c^2) + w_\Delta \lVert \dot q_c - \dot q_{prev}\rVert^2
   + 10^6 [\min_j H(q_j) < \epsilon] (1 + \epsilon - \min_j H(q_j)),

the last term the clearance *constraint* (violating candidates are chosen only when
every candidate violates it, then the one violating least). ``clearance_steps`` more
samples past the horizon (same spacing) predict the clearance only, with a softer
constraint :math:`w_f [\min_j H(q_j) < \epsilon] (1 + \epsilon - \min_j H(q_j))` over
them (:math:`w_f = 10^3`: above any tracking cost, below the horizon's own constraint), so
a sweep of the inner links into the obstacle that the 1 s horizon sees too late ranks
the candidates that keep the horizon's constraint. With ``stop_at_goal`` the rollouts
move only until the reference reaches B (at least one sample), as the arm does, instead
of holding the velocity past B. :math:`V = \tfrac12
\sum_k \max(0, \lVert p_k - p_e\rVert - \rho_v)^2` over the joints is the *look* term:
it keeps the links within :math:`\rho_v` of the end-effector sensor, so an obstacle
that comes near a link is in the sensor's range first (it uses the sensor's range
only, not the obstacle). With ``side = "base"`` the sideways offset may only point
to the base's side (``a >= 0``): passing an obstacle on the path on the far side
wraps the links around it (docs/obstacle-avoidance.md). Except next to B: when the known
obstacle nearest B is within ``goal_side`` of B and on the base's side of B, both signs
are allowed (passing under it leaves the end effector below B, a trap).

Two rules concern the goal. The margins :math:`\epsilon, d_s` are lowered to what
arriving at B needs when the estimated obstacle is next to B (:func:`goal_margins`).
And when the end effector's distance to B has not shrunk for ``escape_after`` seconds
while an obstacle is known (a stall), the grid steps grow by ``escape_search`` and
both sides of the path are allowed, until it progresses again.

The kernel loops over episodes and gives the same bits for an episode whatever batch
it is in, so the one-episode and batched simulators agree exactly.
"""

from __future__ import annotations

import numba
import numpy as np

STATE_SIZE = 5
"""Length of the law's memory per episode: the parameters a and c chosen last, a flag
set after the first sample (no jump cost at the start, when there is no previous
command), the end effector's best distance to B so far [m] and the time without
progress [s]."""


@numba.njit(cache=True, error_model="numpy")
def _points(q, dq, tau, lengths, out):  # pragma: no cover
    """Chain points of q + tau dq into ``out`` (n + 1, 2)."""
    n = lengths.shape[0]
    theta = 0.0
    out[0, 0] = 0.0
    out[0, 1] = 0.0
    for k in range(n):
        theta = theta + (q[k] + tau * dq[k])
        out[k + 1, 0] = out[k, 0] + lengths[k] * np.cos(theta)
        out[k + 1, 1] = out[k, 1] + lengths[k] * np.sin(theta)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _clearance(P, cx, cy, r):  # pragma: no cover
    """Smallest distance of the chain's segments to the disc (cx, cy, r) [m].

    The minimum is taken over squared distances, then one square root: the same value
    as the minimum of the per-segment distances (both operations are monotonic).
    """
    n = P.shape[0] - 1
    best = np.inf
    for k in range(n):
        ax, ay = P[k, 0], P[k, 1]
        ex, ey = P[k + 1, 0] - ax, P[k + 1, 1] - ay
        den = ex * ex + ey * ey
        u = ((cx - ax) * ex + (cy - ay) * ey) / den if den > 0.0 else 0.0
        u = min(max(u, 0.0), 1.0)
        dx, dy = ax + u * ex - cx, ay + u * ey - cy
        best = min(best, dx * dx + dy * dy)
    return np.sqrt(best) - r


@numba.njit(cache=True, error_model="numpy")
def _look(P, reach):  # pragma: no cover
    """V = 1/2 sum_k max(0, |p_k - p_e| - reach)^2 over the joints 1..n-1."""
    n = P.shape[0] - 1
    value = 0.0
    for k in range(1, n):
        d = np.hypot(P[k, 0] - P[n, 0], P[k, 1] - P[n, 1]) - reach
        if d > 0.0:
            value += 0.5 * d * d
    return value


_GRID = np.array([-4.0, -1.0, 0.0, 1.0, 4.0])


@numba.njit(cache=True, error_model="numpy", inline="always")
def candidate_velocity(Jp, r, Kp, u_perp, z, a, c, dq_max, out):  # pragma: no cover
    """q_c = sat(J# (r + K_P a u_perp) + c z) into ``out``; returns nothing."""
    n = out.shape[0]
    x0 = r[0] + a * (Kp[0, 0] * u_perp[0] + Kp[0, 1] * u_perp[1])
    x1 = r[1] + a * (Kp[1, 0] * u_perp[0] + Kp[1, 1] * u_perp[1])
    ratio = 0.0
    for j in range(n):
        out[j] = Jp[j, 0] * x0 + Jp[j, 1] * x1 + c * z[j]
        ratio = max(ratio, abs(out[j]) / dq_max[j])
    if ratio > 1.0:
        for j in range(n):
            out[j] = out[j] / ratio


@numba.njit(cache=True, error_model="numpy", inline="always")
def rollout_cost(q, dq, lengths, p_d, v_d, B, center, radius, known, velocity, prev_dq,
                 started, a, c, params, P, W, bound, C0, S0, epsilon,
                 d_safe):  # pragma: no cover
    """Cost of holding ``dq`` over the horizon (see the module); ``P``, ``W`` are scratch.

    ``center`` (K, 2), ``radius`` (K,), ``known`` (K,), ``velocity`` (K, 2): the estimated
    obstacles; the clearance is the minimum over them, each moved by its estimated
    velocity to the rollout's time.

    ``C0``, ``S0`` are the cosines and sines of the absolute link angles at q (the same
    for every candidate); the angles advance by rotations (one cosine and sine per link
    and candidate). ``epsilon`` and ``d_safe`` are this sample's margins (the escape may
    lower them). All terms are non-negative and the constraint's penalty only grows with
    the rollout, so the sum stops (returning a value above ``bound``) as soon as the cost
    so far plus the penalty so far exceeds ``bound``: the cheapest candidate is unchanged.
    """
    step, steps = params[2], int(params[3])
    w_b, w_v, w_u, w_jump, reach = params[9], params[10], params[11], params[12], params[13]
    extra, w_far, stop_at_goal = int(params[20]), params[22], params[23] > 0.0
    n = lengths.shape[0]
    speed = np.hypot(v_d[0], v_d[1])
    remaining = np.hypot(B[0] - p_d[0], B[1] - p_d[1])
    ux = v_d[0] / speed if speed > 0.0 else 0.0
    uy = v_d[1] / speed if speed > 0.0 else 0.0
    cost = w_u * (a * a + c * c)
    if started:
        for j in range(n):
            cost += w_jump * (dq[j] - prev_dq[j]) ** 2
    cth, sth, cw, sw = W[0], W[1], W[2], W[3]
    omega = 0.0
    for k in range(n):
        omega += dq[k]
        cth[k], sth[k] = C0[k], S0[k]
        cw[k], sw[k] = np.cos(step * omega), np.sin(step * omega)
    lowest = np.inf
    lowest_far = np.inf
    penalty = 0.0
    far = 0.0
    P[0, 0] = 0.0
    P[0, 1] = 0.0
    cap = np.inf   # stop_at_goal: the arm stops when the reference reaches B
    if stop_at_goal and speed > 0.0:
        cap = max(remaining / speed, step)
    frozen = False
    for o in range(known.shape[0]):   # the clearance-only samples need a known obstacle
        if known[o]:
            break
    else:
        extra = 0
    for i in range(1, steps + extra + 1):
        if cost + penalty + far > bound:
            return cost + penalty + far
        if i * step <= cap:
            for k in range(n):
                ck = cth[k] * cw[k] - sth[k] * sw[k]
                sth[k] = sth[k] * cw[k] + cth[k] * sw[k]
                cth[k] = ck
                P[k + 1, 0] = P[k, 0] + lengths[k] * cth[k]
                P[k + 1, 1] = P[k, 1] + lengths[k] * sth[k]
        elif not frozen:   # the configuration at the cap, held for the rest
            frozen = True
            omega = 0.0
            for k in range(n):
                omega += dq[k]
                cc, ss = np.cos(cap * omega), np.sin(cap * omega)
                cth[k], sth[k] = C0[k] * cc - S0[k] * ss, S0[k] * cc + C0[k] * ss
                P[k + 1, 0] = P[k, 0] + lengths[k] * cth[k]
                P[k + 1, 1] = P[k, 1] + lengths[k] * sth[k]
        if i <= steps:   # the samples beyond `steps` check the clearance only
            shift = min(i * step * speed, remaining)
            ex = P[n, 0] - (p_d[0] + shift * ux)
            ey = P[n, 1] - (p_d[1] + shift * uy)
            cost += ex * ex + ey * ey
            if w_v > 0.0:
                cost += w_v * _look(P, reach)
        # -- several (moving) obstacles: the minimum over the known ones ----------------
        H = np.inf
        for o in range(known.shape[0]):
            if known[o]:
                tau = i * step
                H = min(H, _clearance(P, center[o, 0] + tau * velocity[o, 0],
                                      center[o, 1] + tau * velocity[o, 1], radius[o]))
        if H < np.inf and i > steps:   # beyond the horizon: a softer constraint only
            lowest_far = min(lowest_far, H)
            if lowest_far < epsilon:
                far = w_far * (1.0 + epsilon - lowest_far)
        elif H < np.inf:
            lowest = min(lowest, H)
            if H < d_safe:
                cost += w_b * (d_safe - H) ** 2
            if lowest < epsilon:
                penalty = 1e6 * (1.0 + epsilon - lowest)
    return cost + penalty + far


PARAMS = ("epsilon", "d_safe", "step", "steps", "delta_a", "unused", "delta_c", "a_max",
          "c_max", "w_barrier", "w_look", "w_effort", "w_jump", "look_reach", "side",
          "escape_after", "dt", "progress", "escape_search", "margin_floor", "clearance_steps",
          "goal_side", "w_far", "stop_at_goal")
"""Order of the entries of the kernel's parameter vector (side: 0 free, 1 base, 2 away;
escape_after [s] = 0 turns the escape off)."""


@numba.njit(cache=True, error_model="numpy")
def _frame(q, lengths, p_d, v_d, Kp, gradient, P, J, Jp, r, z, g):  # pragma: no cover
    """Fill P, J, J# (damped 2x2 Gram inverse), r = v_d + Kp (p_d - p) and the direction z."""
    n = lengths.shape[0]
    _points(q, q, 0.0, lengths, P)
    for j in range(n):
        J[0, j] = -(P[n, 1] - P[j, 1])
        J[1, j] = P[n, 0] - P[j, 0]
    a = 0.0
    b = 0.0
    d = 0.0
    for j in range(n):
        a += J[0, j] * J[0, j]
        b += J[0, j] * J[1, j]
        d += J[1, j] * J[1, j]
    damping = 1e-4
    ga, gd = a + damping, d + damping
    det = ga * gd - b * b
    i00, i01, i11 = gd / det, -b / det, ga / det
    for j in range(n):
        Jp[j, 0] = J[0, j] * i00 + J[1, j] * i01
        Jp[j, 1] = J[0, j] * i01 + J[1, j] * i11
    ex, ey = p_d[0] - P[n, 0], p_d[1] - P[n, 1]
    r[0] = v_d[0] + Kp[0, 0] * ex + Kp[0, 1] * ey
    r[1] = v_d[1] + Kp[1, 0] * ex + Kp[1, 1] * ey
    if n == 3:
        z[0] = J[0, 1] * J[1, 2] - J[0, 2] * J[1, 1]
        z[1] = J[0, 2] * J[1, 0] - J[0, 0] * J[1, 2]
        z[2] = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
    else:
        g[:] = gradient
        if np.sqrt(np.sum(g * g)) == 0.0:
            g[n - 1] = 1.0
        x0 = 0.0
        x1 = 0.0
        for j in range(n):
            x0 += J[0, j] * g[j]
            x1 += J[1, j] * g[j]
        for j in range(n):
            z[j] = g[j] - (Jp[j, 0] * x0 + Jp[j, 1] * x1)
    norm = np.sqrt(np.sum(z * z))
    for j in range(n):
        z[j] = z[j] / norm if norm > 1e-12 else 0.0


@numba.njit(cache=True, error_model="numpy")
def goal_margins(B, center, radius, known, epsilon, d_safe, floor):  # pragma: no cover
    """Margins (epsilon, d_safe) that let the end effector reach B beside the estimate.

    With g = |B - c| - R the estimated gap between B and the obstacle, arriving at B
    needs a clearance of about g: epsilon becomes min(epsilon, g / 2) and d_safe
    min(d_safe, max(g, epsilon)). Unchanged if no obstacle is known or if g < 2 ``floor``
    (B is on or inside the estimated obstacle: approaching it would not help).
    """
    if not known:
        return epsilon, d_safe
    gap = np.hypot(B[0] - center[0], B[1] - center[1]) - radius
    if gap < 2.0 * floor:
        return epsilon, d_safe
    eps = min(epsilon, 0.5 * gap)
    return eps, min(d_safe, max(gap, eps))


@numba.njit(cache=True, error_model="numpy")
def nearest_to_goal(B, center, radius, known):  # pragma: no cover
    """Index of the known estimated obstacle with the smallest gap |B - c| - R to B (-1: none)."""
    best, nearest = np.inf, -1
    for o in range(known.shape[0]):
        if known[o]:
            gap = np.hypot(B[0] - center[o, 0], B[1] - center[o, 1]) - radius[o]
            if gap < best:
                best, nearest = gap, o
    return nearest


@numba.njit(cache=True, error_model="numpy")
def _progress(state, p, B, dt, progress, escape_after):  # pragma: no cover
    """Update the stall memory (best distance to B, idle time); return whether stalled."""
    distance = np.hypot(p[0] - B[0], p[1] - B[1])
    if state[1] == 0.0 or distance < state[3] - progress:
        state[3], state[4] = distance, 0.0
    else:
        state[4] += dt
    return state[4] >= escape_after and escape_after > 0.0


@numba.njit(cache=True, error_model="numpy")
def predictive_kernel(q, lengths, p_d, v_d, B, u_perp, Kp, center, radius, known, velocity,
                      gradient, prev_dq, state, dq_max, params):  # pragma: no cover
    """Choose every episode's command; returns (dq, state, cost, mode).

    ``center`` (m, K, 2), ``radius``, ``known`` (m, K), ``velocity`` (m, K, 2): the
    estimated obstacles (``side = "away"`` looks at the first one; the goal margins at
    the one nearest B).

    ``state`` (m, STATE_SIZE): a, started, c, best distance to B, time without progress.
    While the distance to B has not shrunk by ``progress`` for ``escape_after`` seconds
    (a stall) the law escapes: the steps of both parameters grow by ``escape_search`` and
    both sides of the path are allowed, until the distance shrinks again. The margins
    are always those of :func:`goal_margins`.
    """
    m, n = q.shape
    delta = params[4:7]
    a_max, c_max, side = params[7], params[8], params[14]
    escape_after, dt, progress = params[15], params[16], params[17]
    search, floor, goal_side = params[18], params[19], params[21]
    out = np.zeros((m, n))
    new_state = state.copy()
    best_cost = np.full(m, np.inf)
    mode = np.zeros(m, dtype=np.bool_)
    P = np.empty((n + 1, 2))
    Jp = np.empty((n, 2))
    r = np.empty(2)
    z = np.empty(n)
    dq = np.empty(n)
    W = np.empty((4, n))
    J = np.empty((2, n))
    g = np.empty(n)
    C0 = np.empty(n)
    S0 = np.empty(n)
    values = np.empty((2, 5))
    canon = np.empty((2, 5), dtype=np.int64)
    done = np.zeros((5, 5), dtype=np.bool_)
    for i in range(m):
        _frame(q[i], lengths, p_d[i], v_d[i], Kp, gradient[i], P, J, Jp, r, z, g)
        any_known = False
        for o in range(known.shape[1]):
            any_known = any_known or known[i, o]
        stalled = _progress(new_state[i], P[n], B, dt, progress, escape_after) and any_known
        theta = 0.0
        for k in range(n):
            theta += q[i, k]
            C0[k], S0[k] = np.cos(theta), np.sin(theta)
        o = nearest_to_goal(B, center[i], radius[i], known[i])
        epsilon, d_safe = goal_margins(B, center[i, max(o, 0)], radius[i, max(o, 0)], o >= 0,
                                       params[0], params[1], floor * params[0])
        low, high = -a_max, a_max
        beyond = False   # an obstacle near B on the base's side of B: pass on B's side
        if o >= 0 and goal_side > 0.0:
            gap = (np.hypot(B[0] - center[i, o, 0], B[1] - center[i, o, 1]) - radius[i, o])
            offset = ((B[0] - center[i, o, 0]) * u_perp[0]
                      + (B[1] - center[i, o, 1]) * u_perp[1])
            beyond = gap < goal_side and offset < 0.0
        if side == 1.0 and not stalled and not beyond:   # "base": the base's side only
            low = 0.0
        elif side == 2.0 and known[i, 0]:   # "away": away from the estimated centre
            offset = ((center[i, 0, 0] - B[0]) * u_perp[0]
                      + (center[i, 0, 1] - B[1]) * u_perp[1])
            if offset > 0.0:
                high = 0.0
            else:
                low = 0.0
        wide = search if stalled else 1.0
        for h in range(5):
            values[0, h] = min(max(state[i, 0] + _GRID[h] * delta[0] * wide, low), high)
            values[1, h] = min(max(state[i, 2] + _GRID[h] * delta[2] * wide, -c_max), c_max)
            canon[0, h], canon[1, h] = h, h   # the first grid step with the same value
            for e in range(h):
                if values[0, e] == values[0, h] and canon[0, h] == h:
                    canon[0, h] = e
                if values[1, e] == values[1, h] and canon[1, h] == h:
                    canon[1, h] = e
        done[:, :] = False
        for kk in range(25):   # the grid around the previous choice: steps 0, +-1, +-4
            k = (kk + 12) % 25    # the previous choice first: a tight bound early
            ia, ic = canon[0, k // 5], canon[1, k % 5]
            if done[ia, ic]:      # clipped to a candidate already costed: the same cost
                continue
            done[ia, ic] = True
            a = values[0, ia]
            c = values[1, ic]
            candidate_velocity(Jp, r, Kp, u_perp, z, a, c, dq_max, dq)
            cost = rollout_cost(q[i], dq, lengths, p_d[i], v_d[i], B, center[i], radius[i],
                                known[i], velocity[i], prev_dq[i], state[i, 1] > 0.0, a, c,
                                params, P, W, best_cost[i], C0, S0, epsilon, d_safe)
            if cost < best_cost[i]:
                best_cost[i] = cost
                out[i] = dq
                new_state[i, 0], new_state[i, 1], new_state[i, 2] = a, 1.0, c
        mode[i] = new_state[i, 0] != 0.0
    return out, new_state, best_cost, mode


def path_normal(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Return the unit normal of the path A -> B pointing to the base's side (the origin)."""
    u = (B - A) / np.hypot(*(B - A))
    normal = np.array([-u[1], u[0]])
    return normal if normal @ (-A) >= 0.0 else -normal
