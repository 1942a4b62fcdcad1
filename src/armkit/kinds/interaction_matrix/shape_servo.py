"""Servoing on line, moment and ellipse features: ``[servo]`` of a shape spec.

The object is given in the world frame in ``[servo]`` (``line``, ``polygon``, ``circle`` or
``sphere``, as in ``[evaluate]``), the camera moves from ``[servo.initial]`` to see it as
from ``[servo.desired]``; ``follow`` (a camera twist) is pursued in the null space of the
feature task (line following). The law: :mod:`armkit.vision.feature_servo`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import sympy as sp

from armkit.errors import ModelError, PhysicalValueError
from armkit.kinds.interaction_matrix.poses import read_pose
from armkit.results import Figure
from armkit.spec.document import Spec, Table
from armkit.vision.camera import points_in_camera, project
from armkit.vision.ellipses import circle_ellipse, sphere_ellipse
from armkit.vision.feature_servo import FeatureServoRun, simulate_feature_servo
from armkit.vision.lines import line_from_points, line_interaction_matrix
from armkit.vision.moments import MomentFeatures, plane_of_points, polygon_moments

SHAPE_SERVO_KEYS = ("line", "polygon", "circle", "sphere", "gain", "T", "dt", "tolerance",
                    "follow")
MAX_SHAPE_STEPS = 20_000
PERIODS = {"theta": 2 * np.pi, "alpha": np.pi}


@dataclass(frozen=True)
class ShapeServo:
    """The settings of a shape servo run (arrays read-only by convention)."""

    obj: Mapping[str, Any]          # the object in the world frame
    initial: np.ndarray
    desired: np.ndarray
    gain: float
    dt: float
    duration: float
    tolerance: float
    follow: np.ndarray | None


def _world_object(shape: str, servo: Table) -> dict[str, Any]:
    if shape == "line":
        return {"points": servo.matrix("line", shape=(2, 3))}
    if shape == "moments":
        polygon = servo.matrix("polygon")
        if polygon.shape[1] != 3 or len(polygon) < 3:
            raise servo.error("polygon", "[servo] polygon: at least 3 vertices [x, y, z]")
        return {"polygon": polygon}
    key = "circle" if "circle" in servo else "sphere"
    table = servo.table(key, required=True)
    table.check_keys(("center", "normal", "radius") if key == "circle" else ("center", "radius"))
    obj = {"kind": key, "centre": table.vector("center", length=3),
           "radius": table.number("radius", positive=True)}
    if key == "circle":
        obj["normal"] = table.vector("normal", length=3)
    return obj


def in_camera(obj: Mapping[str, Any], T: np.ndarray) -> dict[str, Any]:
    """Return the object expressed in the camera frame of the pose ``T``."""
    out = dict(obj)
    for key in ("points", "polygon"):
        if key in obj:
            out[key] = points_in_camera(T, obj[key])
    if "centre" in obj:
        out["centre"] = points_in_camera(T, obj["centre"])[0]
    if "normal" in obj:
        out["normal"] = np.asarray(obj["normal"], float) @ T[:3, :3]
    return out


def read_shape_servo(spec: Spec, shape: str) -> ShapeServo | None:
    """Read ``[servo]`` of a shape spec (``None`` without one)."""
    if "servo" not in spec.data:
        return None
    servo = spec.table("servo")
    servo.check_keys(SHAPE_SERVO_KEYS + ("initial", "desired"))
    obj = _world_object(shape, servo)
    initial = read_pose(servo.table("initial", required=True), "[servo.initial]")
    desired = read_pose(servo.table("desired", required=True), "[servo.desired]")
    duration = servo.number("T", 5.0, positive=True)
    dt = servo.number("dt", 0.01, positive=True)
    if dt > duration or duration / dt > MAX_SHAPE_STEPS:
        raise servo.error("dt", f"[servo] need dt <= T and T/dt <= {MAX_SHAPE_STEPS}")
    follow = servo.vector("follow", None, length=6)
    settings = ShapeServo(obj, initial, desired, servo.number("gain", 1.0, positive=True), dt,
                          duration, servo.number("tolerance", 1e-6, positive=True), follow)
    for key, T in (("initial", initial), ("desired", desired)):
        seen = in_camera(obj, T)
        depths = [p[:, 2] for k, p in seen.items() if k in ("points", "polygon")]
        depths += [np.atleast_1d(seen["centre"][2])] if "centre" in seen else []
        if np.concatenate(depths).min() <= 0:
            raise servo.error(key, f"[servo.{key}]: the object is not in front of the camera",
                              PhysicalValueError)
    return settings


def feature_of_pose(shape: str, settings: ShapeServo, focal: float,
                    features: MomentFeatures | None, desired_depth: float | None
                    ) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Return ``T -> (s, J)`` for the shape (moments: Z*, a* taken at the desired pose)."""
    if shape == "line":
        def line(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            image = line_from_points(in_camera(settings.obj, T)["points"], focal)
            return image.value, line_interaction_matrix(image)
        return line
    if features is None:
        raise ModelError("moment and ellipse servos need their compiled features")
    constants: dict[sp.Symbol, float] = {}
    if isinstance(features.symbols.focal, sp.Symbol):
        constants[features.symbols.focal] = focal
    if shape == "moments":
        goal = in_camera(settings.obj, settings.desired)["polygon"]
        constants[features.symbols.a_d] = polygon_moments(project(goal, focal), 0)[0, 0]
        constants[features.symbols.Z_d] = desired_depth or float(goal[:, 2].mean())

    compiled = features

    def moments(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        seen = in_camera(settings.obj, T)
        if shape == "moments":
            if np.any(seen["polygon"][:, 2] <= 0):
                raise ModelError("a vertex went behind the camera")
            m = polygon_moments(project(seen["polygon"], focal), compiled.order + 1)
            plane = plane_of_points(seen["polygon"])
        else:
            e = (circle_ellipse(seen["centre"], seen["normal"], seen["radius"], focal)
                 if seen["kind"] == "circle" else
                 sphere_ellipse(seen["centre"], seen["radius"], focal))
            m, plane = e.moments(compiled.order + 1), np.array(e.plane)
        return compiled.value(m, constants), compiled.interaction_matrix(m, plane, constants)
    return moments


def run_shape_servo(shape: str, names: tuple[str, ...], settings: ShapeServo, focal: float,
                    features: MomentFeatures | None, desired_depth: float | None
                    ) -> FeatureServoRun:
    """Run the servo of a shape spec."""
    return simulate_feature_servo(
        feature_of_pose(shape, settings, focal, features, desired_depth), settings.initial,
        settings.desired, settings.gain, settings.dt, settings.duration, settings.follow,
        [PERIODS.get(n, 0.0) for n in names], settings.tolerance)


def shape_servo_result(run: FeatureServoRun) -> dict[str, Any]:
    """Return the ``servo`` result of a shape run."""
    p = run.poses[:, :3, 3]
    return {"converged": run.converged_time is not None, "converged_time": run.converged_time,
            "reason": run.reason, "samples": len(run.t), "commanded_rate": run.gain,
            "decay_rate": run.decay_rate(), "initial_error": float(run.error_norm[0]),
            "final_error": float(run.error_norm[-1]), "final_feature": run.features[-1],
            "desired_feature": run.desired,
            "camera_path_length": float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()),
            "camera_displacement": (p[-1] - p[0]).tolist()}


def _image_outline(shape: str, obj: Mapping[str, Any], T: np.ndarray, focal: float
                   ) -> np.ndarray | None:
    """Return image points to draw the object seen from ``T`` (None when not drawable)."""
    seen = in_camera(obj, T)
    if shape == "moments":
        P = seen["polygon"]
        return project(np.vstack([P, P[:1]]), focal) if np.all(P[:, 2] > 0) else None
    if shape == "line":
        line = line_from_points(seen["points"], focal)
        c, s = np.cos(line.theta), np.sin(line.theta)
        t = np.linspace(-1.0, 1.0, 2) * focal
        return np.column_stack([line.rho * c - t * s, line.rho * s + t * c])
    e = (circle_ellipse(seen["centre"], seen["normal"], seen["radius"], focal)
         if seen["kind"] == "circle" else sphere_ellipse(seen["centre"], seen["radius"], focal))
    w, V = np.linalg.eigh(4 * e.second)
    a = np.linspace(0, 2 * np.pi, 60)
    return e.centre + (np.column_stack([np.cos(a), np.sin(a)]) * np.sqrt(w)) @ V.T


def image_exits(shape: str, run: FeatureServoRun, settings: ShapeServo, focal: float,
                bounds: tuple[float, float, float, float]) -> dict[str, Any]:
    """Return whether the outline (polygon or ellipse) left the image, and first when."""
    umin, umax, vmin, vmax = bounds
    for k, T in enumerate(run.poses):
        outline = _image_outline(shape, settings.obj, T, focal)
        if outline is None or (np.any(outline[:, 0] < umin) or np.any(outline[:, 0] > umax)
                               or np.any(outline[:, 1] < vmin) or np.any(outline[:, 1] > vmax)):
            return {"left_image": True, "first_exit_time": float(run.t[k])}
    return {"left_image": False, "first_exit_time": None}


def _image_figure(plt, shape: str, run: FeatureServoRun, settings: ShapeServo, focal: float,
                  directory: Path, problem_id: str) -> Figure:
    fig, ax = plt.subplots(figsize=(5.0, 4.2))
    picks = np.linspace(0, len(run.t) - 1, 6).astype(int)
    for rank, k in enumerate(picks):
        outline = _image_outline(shape, settings.obj, run.poses[k], focal)
        if outline is not None:
            shade = 0.8 - 0.6 * rank / max(len(picks) - 1, 1)
            ax.plot(outline[:, 0], outline[:, 1], color=str(shade), lw=1.0,
                    label=f"t = {run.t[k]:.2g} s")
    goal = _image_outline(shape, settings.obj, settings.desired, focal)
    if goal is not None:
        ax.plot(goal[:, 0], goal[:, 1], "r--", lw=1.2, label="goal")
    ax.set_xlabel("u (image plane)")
    ax.set_ylabel("v (image plane, down)")
    ax.set_xlim(-focal, focal)
    ax.set_ylim(focal, -focal)
    ax.set_aspect("equal")
    ax.legend(fontsize=6)
    path = directory / f"{problem_id}_shape_image.svg"
    fig.tight_layout()
    fig.savefig(path, format="svg")
    plt.close(fig)
    return Figure(f"figures/{path.name}", "The object in the image at a few samples (light "
                  "to dark) and at the goal (red, dashed).")


def shape_servo_figures(shape: str, run: FeatureServoRun, names: tuple[str, ...],
                        settings: ShapeServo, focal: float, directory: Path, problem_id: str
                        ) -> list[Figure]:
    """Draw the image, the features' errors and the camera path (Matplotlib imported here)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    for j, name in enumerate(names):
        ax.plot(run.t, run.error[:, j], lw=1.1, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("feature error e = s − s* (feature units)")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7, ncol=3)
    paths = []
    path = directory / f"{problem_id}_shape_error.svg"
    fig.tight_layout()
    fig.savefig(path, format="svg")
    plt.close(fig)
    paths.append(Figure(f"figures/{path.name}", "Error of each feature during the servo."))
    fig = plt.figure(figsize=(5.6, 4.4))
    ax3 = fig.add_subplot(projection="3d")
    p = run.poses[:, :3, 3]
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.4, label="camera centre")
    ax3.scatter(*p[0], color="k", marker="o", label="start")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.legend(fontsize=7)
    path = directory / f"{problem_id}_shape_camera_path.svg"
    fig.tight_layout()
    fig.savefig(path, format="svg")
    plt.close(fig)
    paths.append(Figure(f"figures/{path.name}", "3-D path of the camera centre (world frame)."))
    return [_image_figure(plt, shape, run, settings, focal, directory, problem_id)] + paths


__all__ = ["SHAPE_SERVO_KEYS", "ShapeServo", "feature_of_pose", "image_exits", "in_camera",
           "read_shape_servo",
           "run_shape_servo", "shape_servo_figures", "shape_servo_result"]
