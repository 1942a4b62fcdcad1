"""Eye-in-hand servoing on a 6-DOF DH arm (Puma-like geometry) and a redundant planar arm."""

import numpy as np
import pytest
import sympy as sp

from armkit.model.robot import DHLink, PlanarLink, dh_chain, planar_chain
from armkit.vision.camera import pose, rotation_exp, se3_exp
from armkit.vision.eye_in_hand import (
    EyeInHandSettings,
    arm_kinematics,
    simulate_eye_in_hand,
    twist_transform,
)
from armkit.vision.features import stacked_interaction_matrix

PUMA = [  # standard DH (a, alpha, d) of the Puma 560, kinematics only
    (0.0, sp.pi / 2, 0.0), (0.4318, 0, 0.0), (0.0203, -sp.pi / 2, 0.15005),
    (0.0, sp.pi / 2, 0.4318), (0.0, -sp.pi / 2, 0.0), (0.0, 0, 0.0)]
Q_GOAL = np.array([0.1, 0.6, -0.4, 0.2, -0.7, 0.3])
HAND_CAMERA = pose([0.02, -0.01, 0.06], rotation_exp([0.0, 0.0, 0.3]))
FOCAL = 1.0


def _log_twist(T):
    """Return the body twist (V, Ω) of a small relative pose T (first order)."""
    W = (T[:3, :3] - T[:3, :3].T) / 2
    return np.array([*T[:3, 3], W[2, 1], W[0, 2], W[1, 0]])


def _scene(settings_like, q_goal, distance=0.6, half=0.08):
    T = settings_like.camera_pose(q_goal)
    corners = np.array([[-half, -half, distance], [half, -half, distance],
                        [half, half, distance], [-half, half, distance]])
    return corners @ T[:3, :3].T + T[:3, 3]


@pytest.fixture(scope="module")
def puma_run():
    """Return a Puma-like arm servoing four points from a perturbed start."""
    arm = arm_kinematics(dh_chain([DHLink("R", a, alpha, d) for a, alpha, d in PUMA]))
    probe = EyeInHandSettings(arm, HAND_CAMERA, np.zeros((1, 3)), Q_GOAL, Q_GOAL, FOCAL)
    points = _scene(probe, Q_GOAL)
    q0 = Q_GOAL + np.array([0.08, -0.06, 0.05, 0.1, -0.08, 0.12])
    limits = Q_GOAL + 0.5, Q_GOAL - 0.5
    settings = EyeInHandSettings(arm, HAND_CAMERA, points, q0, Q_GOAL, FOCAL, gain=1.0,
                                 dt=0.02, duration=3.0, q_min=limits[1], q_max=limits[0])
    return settings, simulate_eye_in_hand(settings)


def test_hand_camera_twist_transform_matches_the_poses():
    """ᶜV_e maps a tip twist to the camera twist of the rigidly attached camera."""
    rng = np.random.default_rng(2)
    xi_tip = rng.normal(size=6)
    h = 1e-6
    T_c = np.linalg.inv(HAND_CAMERA) @ se3_exp(h * xi_tip) @ HAND_CAMERA
    np.testing.assert_allclose(_log_twist(T_c) / h, twist_transform(HAND_CAMERA) @ xi_tip,
                               atol=1e-6)


def test_tip_twist_through_the_mount_is_the_commanded_camera_twist(puma_run):
    """At every sample without an active limit: ᶜV_e (tip twist from the FK) = -k J_s⁺ e.

    The tip twist is measured by finite differences of the forward kinematics along q̇
    (no Jacobian), and the commanded camera twist is the IBVS law computed from the image
    alone; for a nonsingular 6-DOF arm (J_s J_c)⁺ = J_c⁻¹ J_s⁺, so the two must agree.
    """
    settings, run = puma_run
    h = 1e-7
    checked = 0
    for k in range(0, len(run.t), 10):
        if run.limit_active[k]:
            continue
        q, dq = run.q[k], run.dq[k]
        T0, T1 = settings.arm.tip_pose(q - h * dq), settings.arm.tip_pose(q + h * dq)
        tip = _log_twist(np.linalg.inv(T0) @ T1) / (2 * h)
        s = run.image[k]
        Z = (np.linalg.inv(settings.camera_pose(q)) @ np.column_stack(
            [settings.points_world, np.ones(4)]).T)[2]
        J_s = stacked_interaction_matrix(s[:, 0], s[:, 1], Z, FOCAL)
        commanded = -settings.gain * np.linalg.pinv(J_s) @ run.error[k]
        np.testing.assert_allclose(twist_transform(HAND_CAMERA) @ tip, commanded,
                                   atol=1e-6 * max(1.0, np.abs(commanded).max()))
        np.testing.assert_allclose(run.camera_twist[k], commanded, atol=1e-9)
        checked += 1
    assert checked >= 10


def test_the_arm_converges_to_the_goal_image(puma_run):
    """The image error decays at about the commanded rate; the joints reach the goal."""
    _, run = puma_run
    assert run.error_norm[-1] < 0.08 * run.error_norm[0]
    rate = -np.polyfit(run.t, np.log(run.error_norm), 1)[0]
    assert rate == pytest.approx(1.0, rel=0.05)
    np.testing.assert_allclose(run.q[-1], Q_GOAL, atol=0.02)


def test_redundant_arm_uses_its_null_space_for_the_limits():
    """A planar 4R arm, its camera looking along the last link, sees two points.

    The camera moves in the arm's plane (3 DOF), so the image task has rank at most 3 on
    4 joints: the joint-centring gradient acts in its null space, brings the joints nearer
    the middle of their ranges, and leaves the image error as it was.
    """
    arm = arm_kinematics(planar_chain([PlanarLink("R", 0.4)] * 4))
    look_along_x = pose([0, 0, 0], np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]]))
    q_goal = np.array([0.3, 0.4, -0.3, 0.2])
    probe = EyeInHandSettings(arm, look_along_x, np.zeros((1, 3)), q_goal, q_goal, FOCAL)
    T = probe.camera_pose(q_goal)
    points = (np.array([[-0.1, 0.0, 0.8], [0.1, 0.0, 1.0]]) @ T[:3, :3].T) + T[:3, 3]
    common = dict(focal=FOCAL, dt=0.02, duration=3.0, q_min=q_goal - 1.0, q_max=q_goal + 1.0)
    q0 = q_goal + np.array([0.05, -0.05, 0.05, 0.05])
    plain = simulate_eye_in_hand(EyeInHandSettings(arm, look_along_x, points, q0, q_goal,
                                                   **common))
    shaped = simulate_eye_in_hand(EyeInHandSettings(arm, look_along_x, points, q0, q_goal,
                                                    limit_gain=2.0, **common))
    for run in (plain, shaped):
        assert run.error_norm[-1] < 0.1 * run.error_norm[0]
    middle = q_goal
    assert np.linalg.norm(shaped.q[-1] - middle) < np.linalg.norm(plain.q[-1] - middle)
    np.testing.assert_allclose(plain.error_norm[:20], shaped.error_norm[:20], rtol=0.05)
