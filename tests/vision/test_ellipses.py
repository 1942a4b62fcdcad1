"""Ellipse features of circles and spheres: the five normalized moments and their J."""

import numpy as np
import pytest
import sympy as sp

from armkit.vision.camera import project
from armkit.vision.ellipses import ELLIPSE_FEATURE_NAMES, circle_ellipse, sphere_ellipse
from armkit.vision.moments import moment_features, moment_symbols, polygon_moments

FOCAL = 0.8
CENTRE = np.array([0.1, -0.05, 1.3])
NORMAL = np.array([0.2, 0.3, -1.0]) / np.linalg.norm([0.2, 0.3, -1.0])
RADIUS = 0.2


@pytest.fixture(scope="module")
def features():
    """Return (xg, yg, n20, n11, n02) with their symbolic J."""
    s = moment_symbols(sp.Symbol("lambda", positive=True))
    return moment_features(list(ELLIPSE_FEATURE_NAMES), s, compact=False), {s.focal: FOCAL}


def _ellipse(T, kind):
    centre = (CENTRE - T[:3, 3]) @ T[:3, :3]
    if kind == "circle":
        return circle_ellipse(centre, NORMAL @ T[:3, :3], RADIUS, FOCAL)
    return sphere_ellipse(centre, RADIUS, FOCAL)


def test_circle_moments_are_those_of_its_outline():
    """The ellipse's moments equal those of a 4000-gon on the circle (Green's theorem)."""
    e1 = np.cross(NORMAL, [1.0, 0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(NORMAL, e1)
    t = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    outline = CENTRE + RADIUS * (np.outer(np.cos(t), e1) + np.outer(np.sin(t), e2))
    polygon = polygon_moments(project(outline, FOCAL), 3)
    ellipse = _ellipse(np.eye(4), "circle").moments(3)
    for key, value in polygon.items():
        assert abs(value - ellipse[key]) <= 1e-5 * polygon[0, 0] * FOCAL ** sum(key)


@pytest.mark.parametrize("kind", ["circle", "sphere"])
def test_ellipse_matrix_matches_finite_differences(features, fd, kind):
    """J of the five normalized moments equals finite differences of the exact image."""
    F, constants = features
    e = _ellipse(np.eye(4), kind)
    J = F.interaction_matrix(e.moments(3), e.plane, constants)
    np.testing.assert_allclose(F.value(e.moments(3), constants), e.value, rtol=1e-12)
    J_fd = fd.twist_jacobian(lambda T: _ellipse(T, kind).value)
    np.testing.assert_allclose(J, J_fd, atol=1e-8 * np.abs(J).max())
