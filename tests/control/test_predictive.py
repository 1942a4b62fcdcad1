"""The predictive law picks the cheapest of its candidates (checked by brute force)."""

import numpy as np
import pytest

from armkit.control.predictive import path_normal, predictive_kernel
from armkit.world.kinematics import chain_points, end_effector_jacobian

GRID = (-4.0, -1.0, 0.0, 1.0, 4.0)


def segment_clearance(P, center, radius):
    """Smallest distance of the chain's segments to the disc, minus the radius."""
    a, b = P[:-1], P[1:]
    e = b - a
    u = np.clip(((center - a) * e).sum(-1) / (e * e).sum(-1), 0.0, 1.0)
    return np.min(np.hypot(*(a + u[:, None] * e - center).T)) - radius


def brute_force(q, lengths, p_d, v_d, B, u_perp, Kp, center, radius, known, velocity, prev_dq,
                state, dq_max, params):
    """Every candidate of the documented set and its cost, from the formulas (NumPy).

    ``center`` (K, 2), ``radius``, ``known`` (K,), ``velocity`` (K, 2): the estimates.
    """
    eps, d_safe, step, steps = params[0], params[1], params[2], int(params[3])
    w_b, w_v, w_u, w_jump, reach = params[9:14]
    escape_after, dt, progress, search, floor = params[15:20]
    extra, goal_side, w_far, stop_at_goal = int(params[20]), params[21], params[22], params[23]
    P = chain_points(q, lengths)
    # the goal-aware margins: arriving at B needs a clearance of about the gap g
    gaps = np.where(known, np.linalg.norm(B - center, axis=-1) - radius, np.inf)
    gap = gaps.min()
    # an obstacle near B on the base's side of B (nearest B): both sides of the path allowed
    nearest = int(np.argmin(gaps))
    beyond = (known.any() and gap < goal_side
              and (B - center[nearest]) @ u_perp < 0.0)
    if known.any() and gap >= 2.0 * floor * eps:
        eps, d_safe = min(eps, gap / 2), min(d_safe, max(gap, min(eps, gap / 2)))
    # a stall: no progress of `progress` since the best distance for escape_after
    distance = np.linalg.norm(P[-1] - B)
    idle = 0.0 if distance < state[3] - progress else state[4] + dt
    stalled = escape_after > 0.0 and idle >= escape_after and known.any()
    wide = search if stalled else 1.0
    J = end_effector_jacobian(P)
    J_pinv = J.T @ np.linalg.inv(J @ J.T + 1e-4 * np.eye(2))
    z = np.cross(J[0], J[1])
    z = z / np.linalg.norm(z)
    r = v_d + Kp @ (p_d - P[-1])
    low = 0.0 if params[14] == 1.0 and not stalled and not beyond else -params[7]
    out = []
    for ga in GRID:
        for gc in GRID:
            a = np.clip(state[0] + ga * params[4] * wide, low, params[7])
            c = np.clip(state[2] + gc * params[6] * wide, -params[8], params[8])
            dq = J_pinv @ (r + a * Kp @ u_perp) + c * z
            dq = dq / max(1.0, np.max(np.abs(dq) / dq_max))
            cost = w_u * (a * a + c * c) + w_jump * np.sum((dq - prev_dq) ** 2)
            lowest, lowest_far = np.inf, np.inf
            speed = np.linalg.norm(v_d)
            # stop_at_goal: the arm moves until the reference reaches B (>= one sample)
            cap = max(np.linalg.norm(B - p_d) / speed, step) if stop_at_goal else np.inf
            for i in range(1, steps + extra + 1):
                tau = i * step
                Pi = chain_points(q + min(tau, cap) * dq, lengths)
                if known.any():
                    moved = [(center[o] + tau * velocity[o], radius[o])
                             for o in np.flatnonzero(known)]
                    H = min(segment_clearance(Pi, c_o, r_o) for c_o, r_o in moved)
                if i > steps:   # beyond the horizon: the clearance only, a softer constraint
                    if known.any():
                        lowest_far = min(lowest_far, H)
                    continue
                target = p_d + min(tau * speed, np.linalg.norm(B - p_d)) * v_d / speed
                cost += np.sum((Pi[-1] - target) ** 2)
                far = np.linalg.norm(Pi[1:-1] - Pi[-1], axis=-1) - reach
                cost += w_v * 0.5 * np.sum(np.maximum(far, 0.0) ** 2)
                if known.any():
                    lowest = min(lowest, H)
                    cost += w_b * max(d_safe - H, 0.0) ** 2
            if lowest < eps:
                cost += 1e6 * (1.0 + eps - lowest)
            if lowest_far < eps:
                cost += w_far * (1.0 + eps - lowest_far)
            out.append((cost, dq))
    return out


@pytest.mark.slow
def test_the_chosen_velocity_is_the_cheapest_candidate():
    """On random small cases the kernel's command is the brute-force argmin of its cost."""
    rng = np.random.default_rng(3)
    lengths = np.ones(3)
    A, B = np.array([2.0, 1.5]), np.array([-2.0, 1.5])
    u_perp = path_normal(A, B)
    Kp = 5.0 * np.eye(2)
    dq_max = np.full(3, 2.0)
    m = 16
    q = np.array([0.3, -1.2, 1.5]) + 0.3 * rng.standard_normal((m, 3))
    p = chain_points(q, lengths)[:, -1]
    p_d = p + 0.05 * rng.standard_normal((m, 2))
    v_d = np.tile([-0.5, 0.0], (m, 1))
    K = 2   # two estimated obstacles, the second one moving
    center = p[:, None] + rng.uniform(0.2, 0.6, (m, K, 1)) * rng.standard_normal((m, K, 2))
    radius = rng.uniform(0.1, 0.25, (m, K))
    known = rng.random((m, K)) < 0.7
    velocity = np.zeros((m, K, 2))
    velocity[:, 1] = 0.2 * rng.standard_normal((m, 2))
    prev_dq = 0.3 * rng.standard_normal((m, 3))
    # some near B (the margins shrink), some stalled (the wider search), some progressing
    center[:4, 0] = B + rng.uniform(0.15, 0.35, (4, 1)) * rng.standard_normal((4, 2))
    best = np.linalg.norm(p - B, axis=-1) + rng.choice([-0.05, 0.05], m)
    state = np.column_stack((rng.uniform(0.0, 0.3, m), np.ones(m), rng.uniform(-0.5, 0.5, m),
                             best, rng.uniform(0.0, 1.0, m)))
    # some known obstacles next to B on the base's side of B, the last offset a = 0: the
    # goal side rule allows a < 0 there
    center[4:8, 0] = B + np.column_stack((rng.uniform(-0.3, 0.3, 4), rng.uniform(-0.4, -0.25, 4)))
    radius[4:8, 0] = 0.1
    known[4:8, 0] = True
    state[4:8, 0] = 0.0
    # some static obstacles where the end effector is 1.5 s on (past the 1 s horizon) if
    # it holds the velocity chosen last: only the clearance-only samples see them
    for i in range(4):
        P = chain_points(q[i], lengths)
        J = end_effector_jacobian(P)
        r = v_d[i] + Kp @ (p_d[i] - P[-1])
        z = np.cross(J[0], J[1])
        held = (J.T @ np.linalg.inv(J @ J.T + 1e-4 * np.eye(2)) @ (r + state[i, 0] * Kp @ u_perp)
                + state[i, 2] * z / np.linalg.norm(z))
        held = held / max(1.0, np.max(np.abs(held) / dq_max))
        center[i, 1] = chain_points(q[i] + 1.5 * held, lengths)[-1]
        radius[i, 1], velocity[i, 1], known[i, 1] = 0.1, 0.0, True
    # some references next to B (the rollouts' stop at B matters)
    p_d[8:] = B + rng.uniform(0.02, 0.4, (m - 8, 1)) * rng.standard_normal((m - 8, 2))
    changed = {20: 0, 21: 0, 23: 0}   # how often each new mechanism changes the choice
    # (look, side, clearance-only samples, goal side distance, their weight, stop at B)
    for look, side, extra, goal_side, w_far, stop in ((0.0, 1.0, 0, 0.0, 1e3, 0.0),
                                                      (2.0, 0.0, 0, 0.0, 1e3, 0.0),
                                                      (0.0, 1.0, 2, 0.5, 1e3, 1.0),
                                                      (0.0, 1.0, 3, 0.3, 10.0, 1.0),
                                                      (2.0, 0.0, 2, 0.3, 1e3, 1.0)):
        params = np.array([0.05, 0.15, 0.25, 4, 0.005, 0.0, 0.02, 0.6, 1.0, 1e3, look, 1e-3,
                           0.1, 1.3, side, 0.5, 0.01, 0.01, 4.0, 0.2, extra, goal_side,
                           w_far, stop])
        dq, new_state, cost, _ = predictive_kernel(q, lengths, p_d, v_d, B, u_perp, Kp, center,
                                                   radius, known, velocity, np.zeros((m, 3)),
                                                   prev_dq, state, dq_max, params)
        for i in range(m):
            candidates = brute_force(q[i], lengths, p_d[i], v_d[i], B, u_perp, Kp, center[i],
                                     radius[i], known[i], velocity[i], prev_dq[i], state[i],
                                     dq_max, params)
            costs = np.array([c for c, _ in candidates])
            best = costs.min()
            assert np.isclose(cost[i], best, rtol=1e-9, atol=1e-12)
            # the command is (one of) the cheapest candidate(s)
            ties = [d for c, d in candidates if np.isclose(c, best, rtol=1e-9, atol=1e-12)]
            assert any(np.allclose(dq[i], d, atol=1e-12) for d in ties)
            for key in changed:   # the cases exercise it: without it another command wins
                if params[key] > 0.0:
                    off = params.copy()
                    off[key] = 0.0
                    other = min(brute_force(q[i], lengths, p_d[i], v_d[i], B, u_perp, Kp,
                                            center[i], radius[i], known[i], velocity[i],
                                            prev_dq[i], state[i], dq_max, off),
                                key=lambda x: x[0])[1]
                    changed[key] += not np.allclose(other, dq[i], atol=1e-9)
        # the stall memory: the idle time grows by dt unless the distance shrank
        distance = np.linalg.norm(p - B, axis=-1)
        idle = np.where(distance < state[:, 3] - 0.01, 0.0, state[:, 4] + 0.01)
        np.testing.assert_allclose(new_state[:, 4], idle, atol=1e-15)
    assert all(count > 0 for count in changed.values()), changed
