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


def brute_force(q, lengths, p_d, v_d, B, u_perp, Kp, center, radius, known, prev_dq, state,
                dq_max, params):
    """Every candidate of the documented set and its cost, from the formulas (NumPy)."""
    eps, d_safe, step, steps = params[0], params[1], params[2], int(params[3])
    w_b, w_v, w_u, w_jump, reach = params[9:14]
    P = chain_points(q, lengths)
    J = end_effector_jacobian(P)
    J_pinv = J.T @ np.linalg.inv(J @ J.T + 1e-4 * np.eye(2))
    z = np.cross(J[0], J[1])
    z = z / np.linalg.norm(z)
    r = v_d + Kp @ (p_d - P[-1])
    low = 0.0 if params[14] == 1.0 else -params[7]
    out = []
    for ga in GRID:
        for gc in GRID:
            a = np.clip(state[0] + ga * params[4], low, params[7])
            c = np.clip(state[2] + gc * params[6], -params[8], params[8])
            dq = J_pinv @ (r + a * Kp @ u_perp) + c * z
            dq = dq / max(1.0, np.max(np.abs(dq) / dq_max))
            cost = w_u * (a * a + c * c) + w_jump * np.sum((dq - prev_dq) ** 2)
            lowest = np.inf
            for i in range(1, steps + 1):
                tau = i * step
                Pi = chain_points(q + tau * dq, lengths)
                speed = np.linalg.norm(v_d)
                target = p_d + min(tau * speed, np.linalg.norm(B - p_d)) * v_d / speed
                cost += np.sum((Pi[-1] - target) ** 2)
                far = np.linalg.norm(Pi[1:-1] - Pi[-1], axis=-1) - reach
                cost += w_v * 0.5 * np.sum(np.maximum(far, 0.0) ** 2)
                if known:
                    H = segment_clearance(Pi, center, radius)
                    lowest = min(lowest, H)
                    cost += w_b * max(d_safe - H, 0.0) ** 2
            if lowest < eps:
                cost += 1e6 * (1.0 + eps - lowest)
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
    m = 12
    q = np.array([0.3, -1.2, 1.5]) + 0.3 * rng.standard_normal((m, 3))
    p = chain_points(q, lengths)[:, -1]
    p_d = p + 0.05 * rng.standard_normal((m, 2))
    v_d = np.tile([-0.5, 0.0], (m, 1))
    center = p + rng.uniform(0.2, 0.6, (m, 1)) * rng.standard_normal((m, 2))
    radius = rng.uniform(0.1, 0.25, m)
    known = rng.random(m) < 0.8
    prev_dq = 0.3 * rng.standard_normal((m, 3))
    state = np.column_stack((rng.uniform(0.0, 0.3, m), np.ones(m), rng.uniform(-0.5, 0.5, m)))
    for look, side in ((0.0, 1.0), (2.0, 0.0)):
        params = np.array([0.05, 0.15, 0.25, 4, 0.005, 0.0, 0.02, 0.6, 1.0, 1e3, look, 1e-3,
                           0.1, 1.3, side])
        dq, _, cost, _ = predictive_kernel(q, lengths, p_d, v_d, B, u_perp, Kp, center[:, None],
                                           radius[:, None], known[:, None],
                                           np.zeros((m, 1, 2)), np.zeros((m, 3)), prev_dq,
                                           state, dq_max, params)
        for i in range(m):
            candidates = brute_force(q[i], lengths, p_d[i], v_d[i], B, u_perp, Kp, center[i],
                                     radius[i], known[i], prev_dq[i], state[i], dq_max, params)
            costs = np.array([c for c, _ in candidates])
            best = costs.min()
            assert np.isclose(cost[i], best, rtol=1e-9, atol=1e-12)
            # the command is (one of) the cheapest candidate(s)
            ties = [d for c, d in candidates if np.isclose(c, best, rtol=1e-9, atol=1e-12)]
            assert any(np.allclose(dq[i], d, atol=1e-12) for d in ties)
