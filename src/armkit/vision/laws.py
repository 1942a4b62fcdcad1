r"""IBVS, PBVS and 2½-D visual servoing of point targets, and a field-of-view constraint.

Three laws drive the camera from a start to a goal pose seeing the same N points (Chaumette
& Hutchinson 2006), each with an error that decays as :math:`e^{-k t}` in continuous time:

``"ibvs"``
    :math:`e = s - s^*` (stacked image points), :math:`\xi = -k J_s^{+} e` with the current
    points and true depths.
``"pbvs"``
    :math:`e = ({}^{c^*}t_c, \theta u)` from :math:`{}^{c^*}T_c = T^{*-1} T`;
    :math:`V = -k R^T\, {}^{c^*}t_c`, :math:`\Omega = -k\,\theta u`: the camera centre goes
    straight to the goal.
``"2.5d"``
    (Malis, Chaumette & Boudet 1999) :math:`e = (x - x^*, y - y^*, \log(Z/Z^*), \theta u)` for
    the centroid of the points (normalized coordinates), :math:`\Omega = -k\,\theta u`,
    :math:`V = Z L_v^{-1}(-k e_t - L_{v\omega}\Omega)`.

Field of view (``bounds = (u_min, u_max, v_min, v_max)``): every sample records which points
are outside. ``fov = "qp"`` replaces the command by the closest twist (least squares) that
keeps each point inside with the barrier condition :math:`\dot h \ge -\gamma h` for each
:math:`h = u_{max} - u_i, u_i - u_{min}, \dots` (a QP, solved by ``quadprog``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from armkit.errors import ModelError
from armkit.numeric.arrays import frozen
from armkit.vision.camera import move_camera, points_in_camera, project
from armkit.vision.features import point_interaction_matrices, stacked_interaction_matrix

Law = Literal["ibvs", "pbvs", "2.5d"]
LAWS = ("ibvs", "pbvs", "2.5d")


def theta_u(R: ArrayLike) -> np.ndarray:
    """Return the rotation vector θu of a rotation matrix (θ in [0, π))."""
    R = np.asarray(R, dtype=float)
    cos = np.clip((np.trace(R) - 1) / 2, -1.0, 1.0)
    theta = float(np.arccos(cos))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
    if theta < 1e-9:
        return w
    if np.pi - theta < 1e-6:
        raise ModelError("the rotation between the start and the goal is close to 180 deg: "
                         "θu is not defined")
    return theta / np.sin(theta) * w


@dataclass(frozen=True)
class LawRun:
    """One run of a law, one row per sample (arrays read-only)."""

    law: str
    t: np.ndarray            # (K,) [s]
    poses: np.ndarray        # (K, 4, 4)
    image: np.ndarray        # (K, N, 2)
    error: np.ndarray        # (K, m) the law's own error
    velocity: np.ndarray     # (K, 6)
    outside: np.ndarray      # (K, N) point outside the image bounds
    gain: float
    qp_active: np.ndarray    # (K,) the FOV constraint changed the command

    @property
    def error_norm(self) -> np.ndarray:
        """‖e‖ per sample."""
        return np.linalg.norm(self.error, axis=1)

    def decay_rate(self, floor: float = 1e-6) -> float:
        """Fit ``-d log‖e‖/dt`` over the samples with ``‖e‖ > floor ‖e_0‖``."""
        e = self.error_norm
        keep = e > floor * e[0]
        return float(-np.polyfit(self.t[keep], np.log(e[keep]), 1)[0])

    def summary(self) -> dict:
        """Return the comparison numbers: path lengths, straightness, FOV."""
        p = self.poses[:, :3, 3]
        length = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        direct = float(np.linalg.norm(p[-1] - p[0]))
        exits = np.flatnonzero(self.outside.any(axis=1))
        feature_path = np.linalg.norm(np.diff(self.image, axis=0), axis=2).sum(axis=0)
        return {"decay_rate": self.decay_rate(), "commanded_rate": self.gain,
                "final_error": float(self.error_norm[-1]),
                "camera_path_length": length, "camera_path_straightness": direct / length
                if length > 0 else 1.0,
                "feature_path_length": feature_path.tolist(),
                "left_image": bool(exits.size),
                "first_exit_time": float(self.t[exits[0]]) if exits.size else None,
                "points_left_image": sorted(int(i) + 1 for i in
                                            np.flatnonzero(self.outside.any(axis=0))),
                "qp_active_samples": int(self.qp_active.sum())}


def _error_and_command(law: str, T: np.ndarray, T_goal: np.ndarray, P_world: np.ndarray,
                       s_goal: np.ndarray, focal: float, k: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    P = points_in_camera(T, P_world)
    if law == "ibvs":
        s = project(P, focal)
        e = (s - s_goal).ravel()
        J = stacked_interaction_matrix(s[:, 0], s[:, 1], P[:, 2], focal)
        return e, -k * np.linalg.pinv(J) @ e
    rel = np.linalg.inv(T_goal) @ T                 # current camera in the goal frame
    R, t = rel[:3, :3], rel[:3, 3]
    tu = theta_u(R)
    omega = -k * tu
    if law == "pbvs":
        return np.concatenate([t, tu]), np.concatenate([-k * R.T @ t, omega])
    c, c_goal = P.mean(axis=0), points_in_camera(T_goal, P_world).mean(axis=0)
    x, y, Z = c[0] / c[2], c[1] / c[2], c[2]
    e_t = np.array([x - c_goal[0] / c_goal[2], y - c_goal[1] / c_goal[2],
                    np.log(Z / c_goal[2])])
    L_v = np.array([[-1.0, 0.0, x], [0.0, -1.0, y], [0.0, 0.0, -1.0]])
    L_vw = np.array([[x * y, -(1 + x**2), y], [1 + y**2, -x * y, -x], [-y, x, 0.0]])
    V = Z * np.linalg.solve(L_v, -k * e_t - L_vw @ omega)
    return np.concatenate([e_t, tu]), np.concatenate([V, omega])


def _keep_in_view(xi: np.ndarray, s: np.ndarray, Z: np.ndarray, focal: float,
                  bounds: tuple[float, float, float, float], gamma: float) -> np.ndarray:
    """Return the twist nearest ``xi`` that satisfies the barrier constraints (a QP)."""
    import quadprog

    J = point_interaction_matrices(s[:, 0], s[:, 1], Z, focal)   # (N, 2, 6)
    umin, umax, vmin, vmax = bounds
    rows, rhs = [], []
    for i in range(len(s)):
        for sign, axis, bound in ((-1, 0, umax), (1, 0, umin), (-1, 1, vmax), (1, 1, vmin)):
            h = sign * (s[i, axis] - bound)                         # >= 0 inside
            rows.append(sign * J[i, axis])
            rhs.append(-gamma * h)
    C, b = np.array(rows).T, np.array(rhs)
    if np.all(C.T @ xi >= b):
        return xi
    return np.asarray(quadprog.solve_qp(np.eye(6), xi, C, b)[0])


def _field_of_view(xi: np.ndarray, s: np.ndarray, Z: np.ndarray, focal: float,
                   bounds: tuple[float, float, float, float], keep: bool, gamma: float
                   ) -> tuple[np.ndarray, np.ndarray, bool]:
    """Return the points outside, the (filtered) command and whether the filter acted."""
    umin, umax, vmin, vmax = bounds
    out = (s[:, 0] < umin) | (s[:, 0] > umax) | (s[:, 1] < vmin) | (s[:, 1] > vmax)
    if not keep or out.any():      # a point already outside: no feasible barrier, no filter
        return out, xi, False
    filtered = _keep_in_view(xi, s, Z, focal, bounds, gamma)
    changed = float(np.linalg.norm(filtered - xi)) > 1e-12 * max(1.0, float(np.linalg.norm(xi)))
    return out, filtered, changed


def simulate_law(law: Law, points_world: ArrayLike, initial_pose: ArrayLike,
                 desired_pose: ArrayLike, focal: float, gain: float = 1.0, dt: float = 0.01,
                 duration: float = 5.0, bounds: tuple[float, float, float, float] | None = None,
                 fov: Literal["report", "qp"] = "report", barrier_gain: float = 5.0
                 ) -> LawRun:
    """Run one law from the start to the goal; sampled, exact SE(3) integration.

    Parameters
    ----------
    law : {"ibvs", "pbvs", "2.5d"}
    points_world : array-like, shape (N, 3)
    initial_pose, desired_pose : array-like, shape (4, 4)
    focal, gain, dt, duration : float
        λ, k [1/s], the sampling period and the simulated time [s].
    bounds : (u_min, u_max, v_min, v_max), optional
        The image [image-plane unit].
    fov : {"report", "qp"}
        Only record the points leaving the image, or keep them inside (needs ``bounds``).
    barrier_gain : float
        γ [1/s] of the barrier constraints.

    Raises
    ------
    armkit.errors.ModelError
        For an unknown law, or a point behind the camera.
    """
    if law not in LAWS:
        raise ModelError(f"law must be one of {LAWS}, got {law!r}")
    P_world = np.atleast_2d(np.asarray(points_world, dtype=float))
    T_goal = np.asarray(desired_pose, dtype=float)
    s_goal = project(points_in_camera(T_goal, P_world), focal)
    T = np.asarray(initial_pose, dtype=float).copy()
    rows: dict[str, list] = {k: [] for k in ("t", "T", "s", "e", "xi", "out", "qp")}
    for step in range(int(round(duration / dt)) + 1):
        P = points_in_camera(T, P_world)
        s = project(P, focal)
        e, xi = _error_and_command(law, T, T_goal, P_world, s_goal, focal, gain)
        out, changed = np.zeros(len(s), bool), False
        if bounds is not None:
            out, xi, changed = _field_of_view(xi, s, P[:, 2], focal, bounds,
                                              fov == "qp", barrier_gain)
        for key, value in (("t", step * dt), ("T", T), ("s", s), ("e", e), ("xi", xi),
                           ("out", out), ("qp", changed)):
            rows[key].append(np.array(value))
        T = move_camera(T, xi, dt)
    return LawRun(law, frozen(rows["t"]), frozen(rows["T"]), frozen(rows["s"]),
                  frozen(rows["e"]), frozen(rows["xi"]), frozen(rows["out"]), float(gain),
                  frozen(rows["qp"]))


__all__ = ["LAWS", "LawRun", "simulate_law", "theta_u"]
