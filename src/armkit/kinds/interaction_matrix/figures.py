"""SVG figures of an IBVS run.

Image-plane trajectories, feature error, camera velocity and the 3-D camera path.
Matplotlib's ``Agg`` backend; every figure is closed after saving.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armkit.results import Figure  # noqa: E402
from armkit.vision.ibvs import ServoRun  # noqa: E402

_SIZE = (5.6, 4.0)
_MAX_SAMPLES = 400  # samples drawn per curve (keeps the SVG files small)
_VELOCITY_LABELS = ("$V_x$", "$V_y$", "$V_z$", r"$\Omega_x$", r"$\Omega_y$", r"$\Omega_z$")


def _every(run: ServoRun) -> slice:
    """Return a stride that draws at most about ``_MAX_SAMPLES`` samples, always the last one."""
    return slice(None, None, max(1, len(run.t) // _MAX_SAMPLES))


def _save(fig, directory: Path, problem_id: str, name: str) -> str:
    path = directory / f"{problem_id}_{name}.svg"
    fig.tight_layout()
    fig.savefig(path, format="svg")
    plt.close(fig)
    return f"figures/{path.name}"


def image_plane(run: ServoRun, feature_track: np.ndarray | None, directory: Path,
                problem_id: str) -> Figure:
    """Trajectories of the image points (start o, goal x), and of a 2-D feature if given."""
    fig, ax = plt.subplots(figsize=_SIZE)
    k = _every(run)
    for i in range(run.image.shape[1]):
        track = np.vstack([run.image[k, i, :], run.image[-1:, i, :]])
        line, = ax.plot(track[:, 0], track[:, 1], lw=1.2, label=f"point {i + 1}")
        ax.plot(*track[0], "o", color=line.get_color(), mfc="none")
        ax.plot(*run.desired_image[i], "x", color=line.get_color(), ms=8)
    if feature_track is not None:
        feature_track = np.vstack([feature_track[k], feature_track[-1:]])
        ax.plot(feature_track[:, 0], feature_track[:, 1], "k--", lw=1.2, label="feature")
        ax.plot(*feature_track[0], "ko", mfc="none")
        ax.plot(*feature_track[-1], "k+", ms=9)
    ax.set_xlabel(r"u [unit of the focal length $\lambda$]")
    ax.set_ylabel(r"v, downwards [unit of $\lambda$]")
    ax.invert_yaxis()
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7, loc="best")
    ax.set_title("Image-plane trajectories (o start, x goal)", fontsize=10)
    return Figure(_save(fig, directory, problem_id, "image_plane"),
                  "Image-plane trajectories of the points from start (o) to goal (x); "
                  "the dashed line is the primary feature when it is an image point.")


def feature_error(run: ServoRun, directory: Path, problem_id: str) -> Figure:
    """Primary (and secondary) feature error norms on a log scale with the commanded e^{-kt}."""
    fig, ax = plt.subplots(figsize=_SIZE)
    k = _every(run)
    t = run.t[k]
    e = np.maximum(run.error_norm, 1e-300)
    ax.semilogy(t, e[k], lw=1.5, label="primary |e|")
    ax.semilogy(t, e[0] * np.exp(-run.gain * t), "k:", lw=1.0,
                label=f"commanded $e^{{-{run.gain:g} t}}$")
    for j in range(run.secondary_error_norm.shape[1]):
        ax.semilogy(t, np.maximum(run.secondary_error_norm[k, j], 1e-300), lw=1.0,
                    label=f"secondary {j + 1} |e|")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"feature error norm [unit of $\lambda$]")
    ax.legend(fontsize=7)
    ax.grid(True, lw=0.3)
    ax.set_title("Feature error", fontsize=10)
    return Figure(_save(fig, directory, problem_id, "feature_error"),
                  "Norm of the feature error (log scale) against the commanded exponential "
                  "decay e^{-kt}.")


def camera_velocity(run: ServoRun, directory: Path, problem_id: str) -> Figure:
    """Plot the commanded camera twist (camera frame), linear and angular parts."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(_SIZE[0], _SIZE[1] * 1.2), sharex=True)
    k = _every(run)
    for j in range(3):
        top.step(run.t[k], run.velocity[k, j], where="post", lw=1.1, label=_VELOCITY_LABELS[j])
        bottom.step(run.t[k], run.velocity[k, 3 + j], where="post", lw=1.1,
                    label=_VELOCITY_LABELS[3 + j])
    top.set_ylabel("V [m/s]")
    bottom.set_ylabel(r"$\Omega$ [rad/s]")
    bottom.set_xlabel("t [s]")
    for ax in (top, bottom):
        ax.legend(fontsize=7, ncol=3)
        ax.grid(True, lw=0.3)
    top.set_title("Camera velocity (camera frame)", fontsize=10)
    return Figure(_save(fig, directory, problem_id, "camera_velocity"),
                  "Commanded camera velocity (V, Ω) in the camera frame, held over each sample.")


def camera_path(run: ServoRun, points_world: np.ndarray, directory: Path, problem_id: str
                ) -> Figure:
    """Plot the camera centre's 3-D path with a few optical axes, the points and both poses."""
    fig = plt.figure(figsize=(_SIZE[0], _SIZE[1] * 1.1))
    ax = fig.add_subplot(projection="3d")
    p = run.poses[:, :3, 3]
    ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.5, label="camera centre")
    ax.scatter(*points_world.T, color="k", s=12, label="points")
    span = float(np.ptp(np.vstack([p, points_world]), axis=0).max()) or 1.0
    for k in np.linspace(0, len(p) - 1, 6).astype(int):
        axis = run.poses[k, :3, 2] * 0.15 * span
        ax.quiver(*p[k], *axis, color="tab:red", lw=0.8)
    desired = run.desired_pose[:3, 3]
    ax.scatter(*p[0], marker="o", color="tab:blue", s=25, label="start")
    ax.scatter(*desired, marker="x", color="tab:green", s=40, label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=7)
    ax.set_title("Camera path (red: optical axis)", fontsize=10)
    return Figure(_save(fig, directory, problem_id, "camera_path"),
                  "3-D path of the camera centre in the world frame, with the optical axis at "
                  "a few samples, the observed points, and the start and goal poses.")


def servo_figures(run: ServoRun, points_world: np.ndarray, feature_track: np.ndarray | None,
                  directory: Path, problem_id: str) -> list[Figure]:
    """All four figures of a run."""
    return [image_plane(run, feature_track, directory, problem_id),
            feature_error(run, directory, problem_id),
            camera_velocity(run, directory, problem_id),
            camera_path(run, points_world, directory, problem_id)]
