"""Line features: (rho, theta) of a 3-D line and its interaction matrix."""

import numpy as np
import pytest
import sympy as sp

from armkit.errors import ModelError
from armkit.vision.lines import (
    line_from_planes,
    line_from_points,
    line_interaction_matrix,
    line_interaction_matrix_symbolic,
    line_symbols,
)

FOCAL = 0.8


def _random_lines(rng, count):
    for _ in range(count):
        P1 = np.array([*rng.uniform(-0.4, 0.4, 2), rng.uniform(1.0, 2.0)])
        P2 = P1 + rng.normal(size=3) * 0.5
        P2[2] = abs(P2[2]) + 0.8
        yield np.vstack([P1, P2])


def test_image_line_contains_the_projected_points():
    """Both projected points satisfy u cos θ + v sin θ = ρ."""
    for P in _random_lines(np.random.default_rng(3), 5):
        line = line_from_points(P, FOCAL)
        uv = FOCAL * P[:, :2] / P[:, 2:]
        residual = uv @ [np.cos(line.theta), np.sin(line.theta)] - line.rho
        np.testing.assert_allclose(residual, 0.0, atol=1e-12)


def test_line_matrix_matches_finite_differences(fd):
    """J of (ρ, θ) equals the finite differences of the image line under a camera twist."""
    for P in _random_lines(np.random.default_rng(11), 6):
        J = line_interaction_matrix(line_from_points(P, FOCAL))
        J_fd = fd.twist_jacobian(
            lambda T, P=P: line_from_points(fd.in_camera(T, P), FOCAL).value)
        np.testing.assert_allclose(J, J_fd, atol=1e-7)


def test_symbolic_matrix_is_the_numeric_one():
    """The symbolic J evaluated at a line is the numeric J."""
    sym = line_symbols(sp.Symbol("lambda", positive=True))
    J_sym = line_interaction_matrix_symbolic(sym)
    line = line_from_points([[-0.3, 0.2, 1.5], [0.4, -0.1, 2.5]], FOCAL)
    values = {**sym.values(line), sym.focal: FOCAL}
    np.testing.assert_allclose(np.array(J_sym.subs(values), dtype=float),
                               line_interaction_matrix(line), atol=1e-12)


def test_two_planes_give_the_same_line():
    """The line where two planes meet is the line through two of its points."""
    P = np.array([[-0.3, 0.2, 1.5], [0.4, -0.1, 2.5]])
    d = P[1] - P[0]
    n1 = np.cross(d, [0.0, 0.0, 1.0])
    n2 = np.cross(d, n1)
    planes = [[*n1, -n1 @ P[0]], [*n2, -n2 @ P[0]]]
    a, b = line_from_points(P, FOCAL), line_from_points(line_from_planes(planes), FOCAL)
    same = np.allclose([a.rho, a.theta], [b.rho, b.theta]) or np.allclose(
        [a.rho, np.cos(a.theta)], [-b.rho, -np.cos(b.theta)])
    assert same
    np.testing.assert_allclose(np.abs(line_interaction_matrix(a)),
                               np.abs(line_interaction_matrix(b)), atol=1e-9)


def test_line_through_the_camera_centre_is_refused():
    """A line through the optical centre images to a point."""
    with pytest.raises(ModelError, match="camera centre"):
        line_from_points([[0.1, 0.1, 1.0], [0.2, 0.2, 2.0]], FOCAL)
