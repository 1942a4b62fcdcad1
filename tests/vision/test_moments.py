"""Image moments of planar objects: exact polygon moments, the derived interaction matrix."""

import numpy as np
import pytest
import sympy as sp

from armkit.errors import ModelError
from armkit.vision.camera import project, rotation_from_rpy
from armkit.vision.moments import (
    moment_features,
    moment_interaction_row,
    moment_symbols,
    plane_of_points,
    polygon_moments,
)

FOCAL = 0.8
NAMES = ["area", "xg", "yg", "alpha", "an", "xn", "yn", "px", "py", "mu20", "n11"]


@pytest.fixture(scope="module")
def features():
    """Return the moment features of NAMES with a symbolic focal length (built once)."""
    s = moment_symbols(sp.Symbol("lambda", positive=True))
    return moment_features(NAMES, s, compact=False), {s.focal: FOCAL, s.Z_d: 1.1, s.a_d: 0.05}


def _grid_moments(vertices, order, n=1000):
    """Moments integrated on an n x n grid of pixel centres over the bounding box."""
    from matplotlib.path import Path

    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    u = lo[0] + (np.arange(n) + 0.5) * (hi[0] - lo[0]) / n
    v = lo[1] + (np.arange(n) + 0.5) * (hi[1] - lo[1]) / n
    U, V = np.meshgrid(u, v)
    inside = Path(vertices).contains_points(np.column_stack([U.ravel(), V.ravel()]))
    cell = (hi[0] - lo[0]) * (hi[1] - lo[1]) / n**2
    U, V = U.ravel()[inside], V.ravel()[inside]
    return {(i, j): float(np.sum(U**i * V**j) * cell)
            for i in range(order + 1) for j in range(order + 1 - i)}


def _random_convex_polygon(rng, k=7):
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    radii = rng.uniform(0.8, 1.2, k)
    points = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    from scipy.spatial import ConvexHull

    return points[ConvexHull(points).vertices] * 0.1 + [0.03, -0.02]


@pytest.mark.parametrize("shape", ["rectangle", "convex"])
def test_polygon_moments_match_a_fine_grid(shape):
    """Green's-theorem moments equal the moments summed over a fine image grid."""
    if shape == "rectangle":
        P = np.array([[-0.1, -0.05], [0.2, -0.05], [0.2, 0.15], [-0.1, 0.15]])
    else:
        P = _random_convex_polygon(np.random.default_rng(5))
    exact, grid = polygon_moments(P, 3), _grid_moments(P, 3)
    scale = {k: np.max(np.abs(P)) ** (k[0] + k[1]) * exact[0, 0] for k in exact}
    for key in exact:
        assert abs(exact[key] - grid[key]) <= 2e-3 * scale[key], key
    if shape == "rectangle":  # closed form of a rectangle
        assert exact[0, 0] == pytest.approx(0.06)
        assert exact[1, 0] / exact[0, 0] == pytest.approx(0.05)
        assert exact[0, 2] == pytest.approx(0.3 * (0.15**3 + 0.05**3) / 3)


def test_orientation_and_vertex_order():
    """Clockwise vertices give the same moments; α of a rotated rectangle is its angle."""
    P = np.array([[-0.2, -0.05], [0.2, -0.05], [0.2, 0.05], [-0.2, 0.05]])
    a = 0.4
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    m_ccw, m_cw = polygon_moments(P @ R.T, 2), polygon_moments((P @ R.T)[::-1], 2)
    assert m_ccw == pytest.approx(m_cw)
    mu20 = m_ccw[2, 0] - m_ccw[1, 0] ** 2 / m_ccw[0, 0]
    mu02 = m_ccw[0, 2] - m_ccw[0, 1] ** 2 / m_ccw[0, 0]
    mu11 = m_ccw[1, 1] - m_ccw[1, 0] * m_ccw[0, 1] / m_ccw[0, 0]
    assert 0.5 * np.arctan2(2 * mu11, mu20 - mu02) == pytest.approx(a)


def test_derived_rows_are_chaumettes_closed_form():
    """The symbolically derived L_mij equal Chaumette's (2004) closed form, i + j <= 3."""
    s = moment_symbols(sp.Integer(1))
    A, B, C = s.A, s.B, s.C

    def m(i, j):
        return s.m(i, j) if i >= 0 and j >= 0 else 0

    for i in range(4):
        for j in range(4 - i):
            k = i + j + 3
            closed = [-i * (A * m(i, j) + B * m(i - 1, j + 1) + C * m(i - 1, j)) - A * m(i, j),
                      -j * (A * m(i + 1, j - 1) + B * m(i, j) + C * m(i, j - 1)) - B * m(i, j),
                      k * (A * m(i + 1, j) + B * m(i, j + 1) + C * m(i, j)) - C * m(i, j),
                      k * m(i, j + 1) + j * m(i, j - 1), -k * m(i + 1, j) - i * m(i - 1, j),
                      i * m(i - 1, j + 1) - j * m(i + 1, j - 1)]
            row = moment_interaction_row(i, j, s)
            assert all(sp.expand(a - b) == 0 for a, b in zip(row, closed, strict=True)), (i, j)


def _tilted_polygon():
    R = rotation_from_rpy([0.3, -0.2, 0.4])
    local = np.array([[-0.2, -0.1, 0], [0.25, -0.15, 0], [0.3, 0.2, 0], [-0.1, 0.25, 0],
                      [-0.25, 0.05, 0]])
    return local @ R.T + np.array([0.05, -0.03, 1.2])


@pytest.mark.slow
def test_moment_features_match_finite_differences(features, fd):
    """J of every moment feature equals finite differences of the projected polygon."""
    F, constants = features
    P = _tilted_polygon()

    def value(T):
        return F.value(polygon_moments(project(fd.in_camera(T, P), FOCAL), F.order + 1),
                       constants)

    moments = polygon_moments(project(P, FOCAL), F.order + 1)
    J = F.interaction_matrix(moments, plane_of_points(P), constants)
    np.testing.assert_allclose(J, fd.twist_jacobian(value), atol=2e-8 * np.abs(J).max())


def test_decoupling_for_a_parallel_plane(features):
    """For a plane parallel to the image, (xn, yn, an) see only V and px, py only Ωx, Ωy."""
    F, constants = features
    P = _tilted_polygon()
    P[:, 2] = 1.2                       # the same outline, now parallel to the image plane
    moments = polygon_moments(project(P, FOCAL), F.order + 1)
    # the desired area and depth of the same object: a_d Z_d^2 = a Z^2
    constants = {**constants, F.symbols.a_d: moments[0, 0] * (1.2 / 1.1) ** 2}
    J = F.interaction_matrix(moments, plane_of_points(P), constants)
    rows = {name: J[i] for i, name in enumerate(F.names)}
    an = rows["an"]
    np.testing.assert_allclose(rows["xn"][:3], [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rows["yn"][:3], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(an[:3], [0, 0, -1], atol=1e-12)
    for name in ("px", "py"):
        np.testing.assert_allclose(rows[name][[0, 1, 2, 5]], 0.0, atol=1e-12)
    np.testing.assert_allclose(rows["alpha"][[0, 1, 2]], 0.0, atol=1e-12)
    assert rows["alpha"][5] == pytest.approx(-1.0)


def test_bad_polygons_are_refused():
    """Collinear, non-coplanar or edge-on vertices are errors."""
    with pytest.raises(ModelError, match="collinear"):
        plane_of_points([[0, 0, 1], [1, 0, 1], [2, 0, 1]])
    with pytest.raises(ModelError, match="not coplanar"):
        plane_of_points([[0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 2]])
    with pytest.raises(ModelError, match="camera centre"):
        plane_of_points([[0, 0, 1], [1, 0, 1], [0, 0, 2]])
    with pytest.raises(ModelError, match="unknown moment"):
        moment_features(["area", "beta"], moment_symbols(sp.Integer(1)))
