r"""Eye-in-hand visual servoing on an arm: joint velocities from the image error.

The camera is fixed to the arm's tip (end-effector frame ``e``) by the hand–camera
transform :math:`{}^eT_c = (R_{ec}, p_{ec})`. The arm's geometric Jacobian :math:`J(q)`
(linear over angular velocity of the tip, base frame) gives the tip twist; in the tip frame
it is :math:`\mathrm{diag}(R_{0e}^T, R_{0e}^T) J(q)\,\dot q`, and the camera twist in the
camera frame is

.. math::

    \xi_c = {}^cV_e\, \mathrm{diag}(R_{0e}^T, R_{0e}^T)\, J(q)\, \dot q,\qquad
    {}^cV_e = \begin{pmatrix} R_{ce} & -R_{ce}[p_{ec}]_\times \\ 0 & R_{ce}\end{pmatrix}.

With the point features' :math:`J_s` the task Jacobian is :math:`J_t = J_s\, J_c(q)` and

.. math::

    \dot q = -k J_t^{+} e + (I - J_t^{+} J_t)\, \dot q_0,\qquad
    \dot q_0 = -k_0 \nabla H(q),\quad H = \tfrac12 \sum_i
       \Big(\frac{q_i - \bar q_i}{q_{i,\max} - q_{i,\min}}\Big)^2,

the secondary motion keeping the joints near the middle of their ranges without disturbing
the image (Chaumette & Marchand 2001). A joint at a limit that the command pushes further
is stopped there for the sample (that sample is marked *limit active*).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import sympy as sp
from numpy.typing import ArrayLike

from armkit.errors import ModelError
from armkit.model.kinematics import geometric_jacobian
from armkit.model.robot import Robot
from armkit.numeric.arrays import frozen
from armkit.vision.camera import points_in_camera, project, skew
from armkit.vision.features import stacked_interaction_matrix


@dataclass(frozen=True)
class ArmKinematics:
    """Numeric tip pose and geometric Jacobian of a robot (made by :func:`arm_kinematics`)."""

    n: int
    pose_function: Callable
    jacobian_function: Callable

    def tip_pose(self, q: ArrayLike) -> np.ndarray:
        """Return ``T_0e(q)``, shape (4, 4)."""
        return np.asarray(self.pose_function(*np.asarray(q, float)), dtype=float)

    def jacobian(self, q: ArrayLike) -> np.ndarray:
        """Return the geometric Jacobian ``J(q)``, shape (6, n), base frame."""
        return np.asarray(self.jacobian_function(*np.asarray(q, float)),
                          dtype=float).reshape(6, self.n)


def arm_kinematics(robot: Robot) -> ArmKinematics:
    """Compile the tip pose and the geometric Jacobian of ``robot`` (its params substituted).

    Raises
    ------
    armkit.errors.ModelError
        If a symbol other than the joint variables has no value.
    """
    T = sp.Matrix(robot.tip_rotation).row_join(sp.Matrix(robot.tip)).col_join(
        sp.Matrix([[0, 0, 0, 1]]))
    T, J = robot.numeric(T), robot.numeric(sp.Matrix(geometric_jacobian(robot)))
    left = (T.free_symbols | J.free_symbols) - set(robot.q)
    if left:
        raise ModelError("the arm's kinematics needs values for "
                         + ", ".join(sorted(map(str, left))))
    return ArmKinematics(robot.n, sp.lambdify(robot.q, T, modules="numpy"),
                         sp.lambdify(robot.q, J, modules="numpy"))


def twist_transform(T_ec: ArrayLike) -> np.ndarray:
    """Return ``ᶜV_e`` (6x6) that maps a tip-frame twist to the camera-frame twist."""
    T_ec = np.asarray(T_ec, dtype=float)
    R_ce, p_ec = T_ec[:3, :3].T, T_ec[:3, 3]
    V = np.zeros((6, 6))
    V[:3, :3] = R_ce
    V[:3, 3:] = -R_ce @ skew(p_ec)
    V[3:, 3:] = R_ce
    return V


@dataclass(frozen=True)
class EyeInHandSettings:
    """Everything an eye-in-hand run needs (arrays read-only).

    Parameters
    ----------
    arm : ArmKinematics
    hand_camera : array-like, shape (4, 4)
        ``ᵉT_c``: the camera frame in the tip frame.
    points_world : array-like, shape (N, 3)
        The observed points in the robot's base frame [m].
    q0 : array-like, shape (n,)
        Initial joints [rad or m].
    q_goal : array-like, shape (n,)
        Joints at which the camera sees the goal image (the goal is its image).
    focal, gain, dt, duration : float
    q_min, q_max : array-like, shape (n,), optional
        Joint limits (default: none).
    limit_gain : float
        k₀ of the null-space joint-limit avoidance [1/s] (0: none).
    damping : float
        Damping of the pseudoinverse near singularities.
    """

    arm: ArmKinematics
    hand_camera: np.ndarray
    points_world: np.ndarray
    q0: np.ndarray
    q_goal: np.ndarray
    focal: float
    gain: float = 1.0
    dt: float = 0.01
    duration: float = 5.0
    q_min: np.ndarray | None = None
    q_max: np.ndarray | None = None
    limit_gain: float = 0.0
    damping: float = 0.0

    def __post_init__(self) -> None:
        for name in ("hand_camera", "points_world", "q0", "q_goal", "q_min", "q_max"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, frozen(np.asarray(value, dtype=float)))

    def camera_pose(self, q: ArrayLike) -> np.ndarray:
        """Return the camera pose in the base frame, ``T_0e(q) ᵉT_c``."""
        return self.arm.tip_pose(q) @ self.hand_camera

    def camera_jacobian(self, q: ArrayLike) -> np.ndarray:
        """Return ``J_c(q)`` (6 x n): joint velocities to the camera twist (camera frame)."""
        R = self.arm.tip_pose(q)[:3, :3]
        to_tip = np.kron(np.eye(2), R.T)
        return twist_transform(self.hand_camera) @ to_tip @ self.arm.jacobian(q)


@dataclass(frozen=True)
class EyeInHandRun:
    """One eye-in-hand run, one row per sample (arrays read-only)."""

    t: np.ndarray                # (K,)
    q: np.ndarray                # (K, n)
    dq: np.ndarray               # (K, n) held from t[k] to t[k] + dt
    image: np.ndarray            # (K, N, 2)
    error: np.ndarray            # (K, 2N)
    camera_twist: np.ndarray     # (K, 6) J_c(q) dq, camera frame
    camera_poses: np.ndarray     # (K, 4, 4)
    limit_active: np.ndarray     # (K,) bool
    desired_image: np.ndarray    # (N, 2)
    gain: float

    @property
    def error_norm(self) -> np.ndarray:
        """‖e‖ per sample."""
        return np.linalg.norm(self.error, axis=1)


def _pinv(J: np.ndarray, damping: float) -> np.ndarray:
    if damping <= 0:
        return np.linalg.pinv(J, rcond=1e-10)
    return J.T @ np.linalg.inv(J @ J.T + damping**2 * np.eye(len(J)))


def _joint_command(st: EyeInHandSettings, q: np.ndarray, e: np.ndarray, J_t: np.ndarray
                   ) -> tuple[np.ndarray, bool]:
    """Return ``q̇`` of the law (module docstring) and whether a joint limit stopped it."""
    Jp = _pinv(J_t, st.damping)
    dq = -st.gain * Jp @ e
    if st.q_min is not None and st.q_max is not None and st.limit_gain > 0:
        middle, span = (st.q_min + st.q_max) / 2, st.q_max - st.q_min
        dq0 = -st.limit_gain * (q - middle) / span**2
        dq = dq + (np.eye(len(q)) - Jp @ J_t) @ dq0
    active = False
    if st.q_min is not None and st.q_max is not None:
        stop = ((q <= st.q_min) & (dq < 0)) | ((q >= st.q_max) & (dq > 0))
        if stop.any():
            dq = np.where(stop, 0.0, dq)
            active = True
    return dq, active


def simulate_eye_in_hand(st: EyeInHandSettings) -> EyeInHandRun:
    """Run the sampled eye-in-hand IBVS loop (module docstring); joints by Euler steps.

    Raises
    ------
    armkit.errors.ModelError
        If a point is behind the camera at the start or the goal.
    """
    P_world = np.atleast_2d(st.points_world)
    P_goal = points_in_camera(st.camera_pose(st.q_goal), P_world)
    if np.any(P_goal[:, 2] <= 0):
        raise ModelError("a point is not in front of the camera at the goal joints")
    s_goal = project(P_goal, st.focal)
    q = np.array(st.q0, dtype=float)
    rows: dict[str, list] = {k: [] for k in ("t", "q", "dq", "s", "e", "xi", "T", "lim")}
    for step in range(int(round(st.duration / st.dt)) + 1):
        T = st.camera_pose(q)
        P = points_in_camera(T, P_world)
        if np.any(P[:, 2] <= 0):
            raise ModelError(f"a point went behind the camera at t = {step * st.dt:.3g} s")
        s = project(P, st.focal)
        e = (s - s_goal).ravel()
        J_c = st.camera_jacobian(q)
        J_t = stacked_interaction_matrix(s[:, 0], s[:, 1], P[:, 2], st.focal) @ J_c
        dq, active = _joint_command(st, q, e, J_t)
        for key, value in (("t", step * st.dt), ("q", q), ("dq", dq), ("s", s), ("e", e),
                           ("xi", J_c @ dq), ("T", T), ("lim", active)):
            rows[key].append(np.array(value))
        q = q + dq * st.dt
        if st.q_min is not None and st.q_max is not None:
            q = np.clip(q, st.q_min, st.q_max)
    return EyeInHandRun(frozen(rows["t"]), frozen(rows["q"]), frozen(rows["dq"]),
                        frozen(rows["s"]), frozen(rows["e"]), frozen(rows["xi"]),
                        frozen(rows["T"]), frozen(rows["lim"]), frozen(s_goal), float(st.gain))


__all__ = ["ArmKinematics", "EyeInHandRun", "EyeInHandSettings", "arm_kinematics",
           "simulate_eye_in_hand", "twist_transform"]
