"""Eye-in-hand servoing on an arm for the ``interaction-matrix`` kind.

With a ``[robot]`` (planar or DH) the ``[servo]`` run is done by the arm: the camera sits at
the tip with the hand–camera transform ``[camera.mount]``, the ``[servo]`` points are in the
robot's base frame, and the joints start at ``[servo] q0`` and should reach the image seen
from ``[servo] q_goal``; ``[limits] q_min, q_max`` bound the joints and ``[servo]
limit_gain`` centres them in the task null space (:mod:`armkit.vision.eye_in_hand`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armkit.errors import ModelError, PhysicalValueError
from armkit.spec import robot_from_spec
from armkit.spec.document import Spec, Table
from armkit.vision.camera import points_in_camera, pose, rotation_from_rpy
from armkit.vision.eye_in_hand import EyeInHandRun, EyeInHandSettings, arm_kinematics

ARM_SERVO_KEYS = ("points", "q0", "q_goal", "gain", "T", "dt", "limit_gain", "damping")
MAX_ARM_STEPS = 20_000


def _mount(camera: Table) -> np.ndarray:
    mount = camera.table("mount")
    mount.check_keys(("position", "rpy"))
    return pose(mount.vector("position", np.zeros(3), length=3),
                rotation_from_rpy(mount.vector("rpy", np.zeros(3), length=3)))


def _limits(spec: Spec, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    limits = spec.table("limits")
    limits.check_keys(("q_min", "q_max"))
    q_min = limits.vector("q_min", None, length=n)
    q_max = limits.vector("q_max", None, length=n)
    if (q_min is None) != (q_max is None):
        raise limits.error("q_min" if q_min is None else "q_max",
                           "[limits] give both q_min and q_max")
    if q_min is not None and q_max is not None and np.any(q_min >= q_max):
        raise limits.error("q_max", "[limits] q_max must exceed q_min for every joint")
    return q_min, q_max


def read_arm(spec: Spec, camera: Table, focal: float) -> EyeInHandSettings:
    """Read the robot, the mount and the arm's ``[servo]`` keys (located errors)."""
    robot = robot_from_spec(spec)
    try:
        arm = arm_kinematics(robot)
    except ModelError as exc:
        raise spec.error(("robot",), f"[robot]: {exc}") from None
    servo = spec.table("servo", required=True)
    servo.check_keys(ARM_SERVO_KEYS)
    n = robot.n
    points = servo.matrix("points")
    if points.shape[1] != 3:
        raise servo.error("points", "[servo] points: rows [x, y, z] in the base frame")
    q0, q_goal = servo.vector("q0", length=n), servo.vector("q_goal", length=n)
    q_min, q_max = _limits(spec, n)
    duration, dt = servo.number("T", 5.0, positive=True), servo.number("dt", 0.01, positive=True)
    if dt > duration or duration / dt > MAX_ARM_STEPS:
        raise servo.error("dt", f"[servo] need dt <= T and T/dt <= {MAX_ARM_STEPS}")
    settings = EyeInHandSettings(
        arm, _mount(camera), points, q0, q_goal, focal,
        gain=servo.number("gain", 1.0, positive=True), dt=dt, duration=duration,
        q_min=q_min, q_max=q_max, limit_gain=servo.number("limit_gain", 0.0),
        damping=servo.number("damping", 0.0))
    for key, q in (("q0", q0), ("q_goal", q_goal)):
        Z = points_in_camera(settings.camera_pose(q), points)[:, 2]
        if np.any(Z <= 0):
            raise servo.error(key, f"[servo] {key}: point {int(np.argmin(Z)) + 1} is not in "
                              f"front of the camera (depth {Z.min():.3g} m)", PhysicalValueError)
    return settings


def arm_result(run: EyeInHandRun, settings: EyeInHandSettings) -> dict[str, Any]:
    """Return the ``eye_in_hand`` result of a run."""
    e = run.error_norm
    keep = e > 1e-9 * e[0]
    rate = float(-np.polyfit(run.t[keep], np.log(e[keep]), 1)[0]) if keep.sum() > 2 else None
    return {"samples": len(run.t), "initial_error": float(e[0]), "final_error": float(e[-1]),
            "commanded_rate": run.gain, "decay_rate": rate,
            "q_final": run.q[-1], "q_goal": settings.q_goal,
            "final_joint_error": float(np.linalg.norm(run.q[-1] - settings.q_goal)),
            "limit_active_samples": int(run.limit_active.sum()),
            "max_joint_speed": float(np.abs(run.dq).max())}


def arm_finding(result: dict[str, Any]) -> str:
    """Return the finding about an eye-in-hand run."""
    rate = result["decay_rate"]
    return (f"Eye-in-hand: image error {result['initial_error']:.3g} → "
            f"{result['final_error']:.3g}, fitted decay rate "
            f"{rate:.4g} 1/s (commanded {result['commanded_rate']:g}); joints "
            f"{result['final_joint_error']:.3g} from q_goal; a joint limit stopped the command "
            f"on {result['limit_active_samples']} samples." if rate is not None else
            "Eye-in-hand: the run was too short to fit a rate.")


__all__ = ["ARM_SERVO_KEYS", "arm_finding", "arm_result", "read_arm"]
