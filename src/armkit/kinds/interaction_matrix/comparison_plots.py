"""SVG figures of the servo-law comparison and of eye-in-hand runs.

Image-plane paths per law with the image bounds, 3-D camera paths, error norms against the
commanded decay; joint motion and the image of an arm. Matplotlib's ``Agg`` backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armkit.results import Figure  # noqa: E402
from armkit.vision.eye_in_hand import EyeInHandRun  # noqa: E402
from armkit.vision.laws import LawRun  # noqa: E402

_LABELS = {"ibvs": "IBVS", "pbvs": "PBVS", "2.5d": "2½-D"}


def _save(fig, directory: Path, problem_id: str, name: str) -> str:
    path = directory / f"{problem_id}_{name}.svg"
    fig.tight_layout()
    fig.savefig(path, format="svg")
    plt.close(fig)
    return f"figures/{path.name}"


def _bounds_box(ax, bounds) -> None:
    if bounds is not None:
        u0, u1, v0, v1 = bounds
        ax.plot([u0, u1, u1, u0, u0], [v0, v0, v1, v1, v0], "k-", lw=0.8, label="image bounds")


def image_paths(runs: Mapping[str, LawRun], bounds, directory: Path, problem_id: str
                ) -> Figure:
    """One panel per law: the image paths of the points, start (o) and goal (x)."""
    fig, axes = plt.subplots(1, len(runs), figsize=(3.6 * len(runs), 3.6), squeeze=False)
    for ax, (law, run) in zip(axes[0], runs.items(), strict=True):
        for i in range(run.image.shape[1]):
            line, = ax.plot(run.image[:, i, 0], run.image[:, i, 1], lw=1.1)
            ax.plot(*run.image[0, i], "o", color=line.get_color(), mfc="none")
            ax.plot(*run.image[-1, i], "x", color=line.get_color())
        _bounds_box(ax, bounds)
        ax.set_title(_LABELS[law], fontsize=10)
        ax.set_xlabel("u (image plane)")
        ax.set_ylabel("v (image plane, down)")
        ax.invert_yaxis()
        ax.set_aspect("equal", adjustable="datalim")
    return Figure(_save(fig, directory, problem_id, "laws_image"),
                  "Image-plane paths of the points under each law from the same start (o) to "
                  "the same goal (x); the frame is the image bounds when given.")


def camera_paths(runs: Mapping[str, LawRun], points_world: np.ndarray, directory: Path,
                 problem_id: str) -> Figure:
    """Plot the 3-D paths of the camera centre under each law."""
    fig = plt.figure(figsize=(5.6, 4.4))
    ax = fig.add_subplot(projection="3d")
    for law, run in runs.items():
        p = run.poses[:, :3, 3]
        ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.4, label=_LABELS[law])
    first = next(iter(runs.values()))
    ax.scatter(*first.poses[0, :3, 3], color="k", marker="o", label="start")
    ax.scatter(*first.poses[-1, :3, 3], color="k", marker="x", label="goal")
    ax.scatter(*points_world.T, color="gray", s=10, label="points")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=7)
    return Figure(_save(fig, directory, problem_id, "laws_camera_path"),
                  "3-D path of the camera centre under each law (world frame).")


def errors(runs: Mapping[str, LawRun], directory: Path, problem_id: str) -> Figure:
    """Each law's error norm (relative to its start) against the commanded e^{-kt}."""
    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    for law, run in runs.items():
        ax.semilogy(run.t, run.error_norm / run.error_norm[0], lw=1.3, label=_LABELS[law])
    run = next(iter(runs.values()))
    ax.semilogy(run.t, np.exp(-run.gain * run.t), "k:", label=f"$e^{{-{run.gain:g}t}}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("‖e(t)‖ / ‖e(0)‖ (each law's own error)")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    return Figure(_save(fig, directory, problem_id, "laws_error"),
                  "Relative error norm of each law (its own error) against the commanded "
                  "exponential decay.")


def figures(runs: Mapping[str, LawRun], bounds, points_world: np.ndarray, directory: Path,
            problem_id: str) -> list[Figure]:
    """All three comparison figures."""
    return [image_paths(runs, bounds, directory, problem_id),
            camera_paths(runs, points_world, directory, problem_id),
            errors(runs, directory, problem_id)]


def arm_figures(run: EyeInHandRun, bounds, directory: Path, problem_id: str) -> list[Figure]:
    """Joint motion (q and q̇) and the image of an eye-in-hand run."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(5.6, 5.0), sharex=True)
    for j in range(run.q.shape[1]):
        top.plot(run.t, run.q[:, j], lw=1.1, label=f"$q_{{{j + 1}}}$")
        bottom.step(run.t, run.dq[:, j], where="post", lw=1.0)
    top.set_ylabel("q [rad or m]")
    bottom.set_ylabel("q̇ [rad/s or m/s]")
    bottom.set_xlabel("t [s]")
    top.legend(fontsize=7, ncol=3)
    for ax in (top, bottom):
        ax.grid(True, lw=0.3)
    joints = Figure(_save(fig, directory, problem_id, "arm_joints"),
                    "Joint positions and commanded joint velocities of the arm.")
    fig, ax = plt.subplots(figsize=(5.0, 4.2))
    for i in range(run.image.shape[1]):
        line, = ax.plot(run.image[:, i, 0], run.image[:, i, 1], lw=1.1)
        ax.plot(*run.image[0, i], "o", color=line.get_color(), mfc="none")
        ax.plot(*run.desired_image[i], "x", color=line.get_color())
    _bounds_box(ax, bounds)
    ax.set_xlabel("u (image plane)")
    ax.set_ylabel("v (image plane, down)")
    ax.invert_yaxis()
    ax.set_aspect("equal", adjustable="datalim")
    image = Figure(_save(fig, directory, problem_id, "arm_image"),
                   "Image-plane paths of the points seen by the arm's camera, start (o), "
                   "goal (x).")
    return [joints, image]


__all__ = ["arm_figures", "camera_paths", "errors", "figures", "image_paths"]
