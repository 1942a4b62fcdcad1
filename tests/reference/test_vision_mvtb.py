"""The point interaction matrix against the Machine Vision Toolbox's ``visjac_p``.

The toolbox works in pixels: ``p = K (x, y, 1)`` with normalized coordinates
``x = X/Z, y = Y/Z`` and ``K = [[f/rho_u, 0, u0], [0, f/rho_v, v0], [0, 0, 1]]``, and returns
``dp/dt = K[:2, :2] L(x, y, Z) (v, omega)`` for the camera velocity in the camera frame.
armkit's image-plane coordinates are ``u = lambda x, v = lambda y``, so
``J_armkit = lambda * inv(K[:2, :2]) @ J_toolbox`` (the principal point drops out).
"""

import numpy as np
import pytest

mvtb = pytest.importorskip("machinevisiontoolbox")

from armkit.vision.camera import move_camera, points_in_camera, pose, project  # noqa: E402
from armkit.vision.features import (  # noqa: E402
    image_symbols,
    point_interaction_matrices,
    points_feature,
    stacked_interaction_matrix,
)

pytestmark = pytest.mark.slow  # another library as the oracle

FOCAL = 0.008  # [m]


@pytest.fixture(scope="module")
def camera():
    """Return a toolbox camera with non-square pixels and an off-centre principal point."""
    # non-square pixels and an off-centre principal point exercise the conversion
    return mvtb.CentralCamera(f=FOCAL, rho=(10e-6, 12e-6), pp=(512.0, 384.0),
                              imagesize=(1024, 768))


def test_point_jacobian_matches_visjac_p(camera):
    """The point matrix is the toolbox's visjac_p converted from pixels."""
    rng = np.random.default_rng(42)
    K = np.asarray(camera.K)
    scale = np.linalg.inv(K[:2, :2]) * FOCAL
    for _ in range(20):
        P = np.array([*rng.uniform(-0.5, 0.5, 2), rng.uniform(0.5, 3.0)])
        pixel = K @ (P / P[2])
        J_toolbox = camera.visjac_p(pixel[:2], P[2])
        u, v = FOCAL * P[0] / P[2], FOCAL * P[1] / P[2]
        np.testing.assert_allclose(point_interaction_matrices(u, v, P[2], FOCAL),
                                   scale @ J_toolbox, rtol=1e-9, atol=1e-15)


def test_stacked_jacobian_matches_visjac_p(camera):
    """The stacked matrix is the toolbox's stacked visjac_p converted from pixels."""
    rng = np.random.default_rng(7)
    P = np.column_stack([rng.uniform(-0.4, 0.4, 4), rng.uniform(-0.4, 0.4, 4),
                         rng.uniform(1.0, 2.0, 4)])
    pixels = np.asarray(camera.project_point(P.T))  # (2, N) for the camera at the origin
    J_toolbox = camera.visjac_p(pixels, P[:, 2])
    K_inv = np.kron(np.eye(4), np.linalg.inv(np.asarray(camera.K)[:2, :2]))
    uv = FOCAL * P[:, :2] / P[:, 2:]
    np.testing.assert_allclose(stacked_interaction_matrix(uv[:, 0], uv[:, 1], P[:, 2], FOCAL),
                               FOCAL * K_inv @ J_toolbox, rtol=1e-9, atol=1e-15)


def test_toolbox_projection_moves_as_the_interaction_matrix_says(camera):
    """The toolbox's projection, moved by armkit's SE(3) motion, moves as its Jacobian says.

    Both libraries agree on the velocity convention.
    """
    from spatialmath import SE3

    rng = np.random.default_rng(3)
    T = pose([0.1, -0.2, 0.05], np.eye(3))
    P_w = np.column_stack([rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.3, 0.3, 3),
                           rng.uniform(1.0, 2.0, 3)])
    xi = rng.normal(size=6)
    h = 1e-6

    def pixels(T_):
        return np.asarray(camera.project_point(P_w.T, pose=SE3(T_, check=False)))

    p_dot = (pixels(move_camera(T, xi, h)) - pixels(move_camera(T, xi, -h))) / (2 * h)
    Z = points_in_camera(T, P_w)[:, 2]
    J_toolbox = camera.visjac_p(pixels(T), Z)
    np.testing.assert_allclose(J_toolbox @ xi, p_dot.T.ravel(), rtol=1e-5, atol=1e-3)
    # and armkit's feature of the same points, converted to pixels, moves the same way
    sym = image_symbols(3)
    compiled = points_feature(sym).compile({sym.focal: FOCAL})
    s = project(points_in_camera(T, P_w), FOCAL)
    J = compiled.interaction_matrix(s[:, 0], s[:, 1], Z)
    to_pixels = np.kron(np.eye(3), np.asarray(camera.K)[:2, :2] / FOCAL)
    np.testing.assert_allclose(to_pixels @ J @ xi, p_dot.T.ravel(), rtol=1e-5, atol=1e-3)


def _line_points(rng):
    P1 = np.array([*rng.uniform(-0.4, 0.4, 2), rng.uniform(1.0, 2.0)])
    return np.vstack([P1, P1 + [*rng.uniform(-0.5, 0.5, 2), rng.uniform(0.3, 1.0)]])


def test_line_jacobian_matches_visjac_l(camera):
    """The line matrix is the toolbox's visjac_l with its rows swapped and ρ scaled.

    The toolbox orders the rows (θ, ρ) and works in normalized coordinates, ρ_n = ρ/λ, with
    the plane ``a X + b Y + c Z + d = 0`` through the line; armkit's ``1/Z = A x + B y + C``
    is that plane with ``(a, b, c, d) = (A, B, C, -1)``. So
    ``J_armkit = diag(λ, 1) · J_visjac_l[[1, 0]]`` with the same θ.
    """
    from armkit.vision.lines import line_from_points, line_interaction_matrix

    rng = np.random.default_rng(5)
    for _ in range(10):
        line = line_from_points(_line_points(rng), FOCAL)
        J_toolbox = camera.visjac_l((line.theta, line.rho / FOCAL), (*line.plane, -1.0))
        np.testing.assert_allclose(line_interaction_matrix(line),
                                   np.diag([FOCAL, 1.0]) @ J_toolbox[[1, 0]], rtol=1e-9,
                                   atol=1e-15)


def _conic_parameters(T, centre, normal, radius):
    """Toolbox ellipse parameters E of the circle seen from T, and its plane (A, B, C)."""
    P0 = (centre - T[:3, 3]) @ T[:3, :3]
    n = normal @ T[:3, :3]
    d = n @ P0
    Q = d**2 * np.eye(3) - d * (np.outer(n, P0) + np.outer(P0, n)) + (P0 @ P0 - radius**2) \
        * np.outer(n, n)
    # u^2 + E0 v^2 - 2 E1 u v + 2 E2 u + 2 E3 v + E4 = 0 (normalized coordinates)
    return np.array([Q[1, 1], -Q[0, 1], Q[0, 2], Q[1, 2], Q[2, 2]]) / Q[0, 0], n / d


@pytest.mark.xfail(reason="visjac_e (toolbox 2.4) disagrees with finite differences of the "
                   "exact image conic: translational columns are halved by its final "
                   "diag(0.5, 0.5, 0.5, 1, 1, 1) and several Ω entries differ in sign; "
                   "armkit's ellipse features are checked against finite differences "
                   "instead (tests/vision/test_ellipses.py)", strict=True)
def test_visjac_e_against_finite_differences(camera):
    """The toolbox's ellipse Jacobian against central differences of its own parameters."""
    from armkit.vision.camera import se3_exp

    centre = np.array([0.1, -0.05, 1.3])
    normal = np.array([0.2, 0.3, -1.0]) / np.linalg.norm([0.2, 0.3, -1.0])
    E, plane = _conic_parameters(np.eye(4), centre, normal, 0.2)
    h = 1e-6
    J_fd = np.column_stack([
        (_conic_parameters(se3_exp(h * np.eye(6)[k]), centre, normal, 0.2)[0]
         - _conic_parameters(se3_exp(-h * np.eye(6)[k]), centre, normal, 0.2)[0]) / (2 * h)
        for k in range(6)])
    np.testing.assert_allclose(camera.visjac_e(E, (*plane, -1.0)), J_fd, atol=1e-6)
