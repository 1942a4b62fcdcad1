"""The avoidance laws' small inverses on nR arms: larger systems, more constraints, more links."""

import numpy as np
import pytest

from armkit.control.avoidance import AvoidanceController, barrier_qp, solve_small
from armkit.control.redundancy.batched import null_projector, pseudoinverse
from armkit.world.clearance import link_clearances
from armkit.world.kinematics import chain_points, end_effector_jacobian

RNG = 21


@pytest.mark.parametrize("k", [4, 5, 6])
def test_solve_small_eliminates_larger_systems_like_numpy(k):
    """Gaussian elimination (4x4 to 6x6) equals numpy.linalg.solve, whatever the batch."""
    rng = np.random.default_rng(RNG + k)
    A, b = rng.normal(size=(200, k, k)), rng.normal(size=(200, k))
    x = solve_small(A, b)
    np.testing.assert_allclose(x, np.linalg.solve(A, b[..., None])[..., 0], rtol=1e-9,
                               atol=1e-9)
    for i in (0, 57, 199):  # a batch of one gives the same bits
        np.testing.assert_array_equal(solve_small(A[i:i + 1], b[i:i + 1])[0], x[i])
    # a singular system gives non-finite entries, not an exception, and spoils no other
    A[3, 1] = A[3, 0]
    y = solve_small(A, b)
    assert not np.all(np.isfinite(y[3]))
    np.testing.assert_array_equal(np.delete(y, 3, 0), np.delete(x, 3, 0))


@pytest.mark.parametrize("n", [5, 7])
def test_pseudoinverse_and_projector_of_long_chains(n):
    """J# of a 2 x n Jacobian equals numpy.linalg.pinv; the projector spans n - 2 dimensions."""
    rng = np.random.default_rng(RNG + n)
    P = chain_points(rng.uniform(-2.5, 2.5, (100, n)), np.full(n, 3.0 / n))
    J = end_effector_jacobian(P)
    J_pinv = pseudoinverse(J)
    np.testing.assert_allclose(J_pinv, np.linalg.pinv(J), atol=1e-9)
    N = null_projector(J, J_pinv)
    np.testing.assert_allclose(J @ N, 0.0, atol=1e-10)
    np.testing.assert_allclose(np.trace(N, axis1=-2, axis2=-1), n - 2, atol=1e-9)


def test_barrier_qp_with_five_barriers_on_a_7r_arm_is_the_quadprog_optimum():
    """Five barrier constraints (subsets up to 5x5, by elimination) on a 7R: quadprog's optimum."""
    quadprog = pytest.importorskip("quadprog")
    rng = np.random.default_rng(RNG)
    n = 7
    controller = AvoidanceController("cbf-qp", epsilon=0.1, gamma=5.0, mu=0.1)
    checked = large = 0
    for _ in range(100):
        P = chain_points(rng.uniform(-1.5, 1.5, n), np.full(n, 3.0 / n))
        center = P[rng.integers(1, n + 1)] + rng.normal(scale=0.3, size=2)
        links = link_clearances(P, center, 0.2)
        if np.any(links.H < -0.15):
            continue
        J = end_effector_jacobian(P)
        nominal = rng.normal(size=n)
        dq, _ = barrier_qp(controller, J, nominal, links, constraints=5)
        order = np.argsort(links.H, kind="stable")[:5]
        Q = J.T @ J + controller.mu * np.eye(n)
        G = links.gradient[order]
        h = -controller.gamma * (links.H[order] - controller.epsilon)
        try:
            ref = quadprog.solve_qp(Q, Q @ nominal, G.T, h)[0]
        except ValueError:  # infeasible or degenerate
            continue
        np.testing.assert_allclose(dq, ref, atol=1e-7)
        checked += 1
        large += int(np.sum(G @ ref - h < 1e-9) >= 4)  # four or more active barriers
    assert checked > 40 and large > 0
