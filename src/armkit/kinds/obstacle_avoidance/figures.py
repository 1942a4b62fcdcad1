"""Figures of the ``obstacle-avoidance`` kind (Matplotlib, Agg backend).

:func:`draw_figures` writes every figure of a solve and returns their records; the
other functions draw one figure each.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from armkit.report.figures import mpl_text  # noqa: E402
from armkit.results import Figure  # noqa: E402
from armkit.sim.avoidance.episodes import Trajectory  # noqa: E402
from armkit.sim.avoidance.metrics import STATUS_NAMES  # noqa: E402
from armkit.sim.avoidance.scenario import Scenario  # noqa: E402

STATUS_COLORS = ("tab:green", "tab:red", "tab:orange", "tab:purple", "lightgray")


def draw_figures(folder: Path, problem_id: str, scenario: Scenario,
                 trajectories: Mapping[str, Trajectory], centers: np.ndarray,
                 statuses: Mapping[str, np.ndarray], *, frames: int = 40) -> list[Figure]:
    """Write the figures of a solve into ``folder``; return their records.

    Parameters
    ----------
    folder : Path
        The output's ``figures/`` folder.
    problem_id : str
        Prefix of the file names (``"ex1"``).
    trajectories : mapping of str to Trajectory
        The representative case of each controller (no case figures when empty).
    centers : ndarray, shape (E, 2)
        Monte Carlo obstacle centres [m].
    statuses : mapping of str to ndarray of int, shape (E,)
        Each controller's episode outcomes.
    frames : int
        Frames of the animation.
    """
    figures = []
    if trajectories:
        figures += _case_figures(folder, problem_id, scenario, trajectories, frames)
    outcome_map(folder / f"{problem_id}_map.png", scenario, centers, statuses)
    figures.append(Figure(f"figures/{problem_id}_map.png", f"Outcome for each of the "
                          f"{len(centers)} Monte Carlo obstacle centres (green success, red "
                          "collision, orange stuck, purple timeout, grey excluded)."))
    return figures


def _case_figures(folder: Path, pid: str, scenario: Scenario,
                  trajectories: Mapping[str, Trajectory], frames: int) -> list[Figure]:
    """Snapshots, time histories, joint velocities and an animation of the representative case."""
    snapshots(folder / f"{pid}_snapshots.png", scenario, trajectories)
    time_histories(folder / f"{pid}_clearance.svg", scenario, trajectories,
                   scenario.controllers[0].epsilon)
    joint_velocities(folder / f"{pid}_dq.svg", trajectories, scenario.dq_max)
    movie_name = next(iter(trajectories))
    animation(folder / f"{pid}_case.gif", scenario, trajectories[movie_name], movie_name,
              frames=frames)
    return [
        Figure(f"figures/{pid}_snapshots.png", "Robot snapshots along the representative case "
               "for each controller (faint = early), the true obstacle (grey) and the points "
               "the sensor returned (red)."),
        Figure(f"figures/{pid}_clearance.svg", "True clearance (epsilon dotted) and path error "
               "against time in the representative case."),
        Figure(f"figures/{pid}_dq.svg", "Commanded joint velocities; shaded: the law's "
               "avoidance mode. The switching law jumps at switches."),
        Figure(f"figures/{pid}_case.gif", f"Animation of the representative case with "
               f"{movie_name}."),
    ]


def _obstacle_patches(ax: Axes, trajectory: Trajectory, t: float, alpha: float = 0.5
                      ) -> list[Circle]:
    """Add the episode's true obstacles at time ``t`` as grey discs; return them."""
    patches = []
    for center, radius in zip(*trajectory.obstacles_at(t), strict=True):
        patch = Circle((float(center[0]), float(center[1])), float(radius), color="gray",
                       alpha=alpha)
        ax.add_patch(patch)
        patches.append(patch)
    return patches


def _moves(trajectory: Trajectory) -> bool:
    """Whether some obstacle of the episode moves."""
    return trajectory.velocity is not None and bool(np.any(trajectory.velocity != 0))


def _workspace(ax: Axes, scenario: Scenario, annulus: bool = True) -> None:
    A, B = scenario.task.A, scenario.task.B
    ax.plot([A[0], B[0]], [A[1], B[1]], "k--", lw=0.8)
    ax.annotate("A", A, textcoords="offset points", xytext=(3, 3), fontsize=8)
    ax.annotate("B", B, textcoords="offset points", xytext=(3, 3), fontsize=8)
    if annulus and scenario.obstacles.rho is not None:
        for r in scenario.obstacles.rho:
            ax.add_patch(Circle((0, 0), r, fill=False, ls=":", lw=0.6, color="gray"))
    ax.plot(0, 0, "ks", ms=4)
    reach = sum(scenario.lengths)
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-0.6 * reach, reach)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)


def _arm(ax: Axes, points: np.ndarray, alpha: float = 1.0, color: str = "tab:blue") -> None:
    ax.plot(points[:, 0], points[:, 1], "-o", color=color, lw=2, ms=3, alpha=alpha)


def snapshots(path: Path, scenario: Scenario, trajectories: Mapping[str, Trajectory]) -> None:
    """Robot snapshots along each controller's trajectory, sensed points, true obstacle."""
    names = list(trajectories)
    cols = min(2, len(names))
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names, strict=False):  # the grid may have a spare cell
        tr = trajectories[name]
        _workspace(ax, scenario, annulus=False)
        if _moves(tr):   # moving obstacles: faint where they started, solid where they ended
            _obstacle_patches(ax, tr, 0.0, alpha=0.15)
        _obstacle_patches(ax, tr, float(tr.t[-1]))
        sensed = [s for s in tr.sensed if len(s)]
        if sensed:
            pts = np.concatenate(sensed)
            pts = pts[:: max(1, len(pts) // 400)]
            ax.plot(pts[:, 0], pts[:, 1], ".", color="tab:red", ms=1.5, label="sensed points")
        for k, alpha in zip(np.linspace(0, len(tr.t) - 1, 7).astype(int),
                            np.linspace(0.25, 1.0, 7), strict=True):
            _arm(ax, tr.points[k], alpha)
        ee = tr.points[:, -1, :]
        ax.plot(ee[:, 0], ee[:, 1], "-", color="tab:green", lw=1, label="end effector")
        ax.set_title(mpl_text(name), fontsize=9)
        if sensed:
            ax.legend(fontsize=6, loc="lower right")
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def time_histories(path: Path, scenario: Scenario, trajectories: Mapping[str, Trajectory],
                   epsilon: float) -> None:
    """Plot true clearance and path error against time, one line per controller."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 4.6), sharex=True)
    for name, tr in trajectories.items():
        top.plot(tr.t, tr.true_clearance, lw=1, label=mpl_text(name))
        bottom.plot(tr.t, tr.path_error, lw=1, label=mpl_text(name))
    top.axhline(epsilon, color="k", ls=":", lw=0.8)
    top.axhline(0.0, color="r", lw=0.8)
    top.set_ylabel("true clearance H [m]")
    top.set_ylim(-0.05, max(1.0, epsilon * 4))
    bottom.set_ylabel("path error [m]")
    bottom.set_xlabel("t [s]")
    top.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def joint_velocities(path: Path, trajectories: Mapping[str, Trajectory],
                     dq_max: Sequence[float]) -> None:
    """Commanded joint velocities, one panel per controller (jumps show as steps)."""
    names = list(trajectories)
    fig, axes = plt.subplots(len(names), 1, figsize=(6.4, 1.7 * len(names)), sharex=True,
                             squeeze=False)
    for ax, name in zip(axes[:, 0], names, strict=True):
        tr = trajectories[name]
        for i in range(tr.dq.shape[1]):
            ax.step(tr.t, tr.dq[:, i], where="post", lw=0.9, label=f"$\\dot q_{i + 1}$")
        on = tr.mode.astype(float)
        ax.fill_between(tr.t, -max(dq_max), max(dq_max), where=on > 0, color="orange",
                        alpha=0.15, step="post", label="avoidance mode")
        ax.set_ylabel(f"{mpl_text(name)}\n[rad/s]", fontsize=7)
        ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=6, ncol=4, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def outcome_map(path: Path, scenario: Scenario, centers: np.ndarray,
                statuses: Mapping[str, np.ndarray]) -> None:
    """Outcome of every Monte Carlo obstacle position, one panel per controller."""
    names = list(statuses)
    cols = min(2, len(names))
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names, strict=False):  # the grid may have a spare cell
        _workspace(ax, scenario)
        status = statuses[name]
        for code, label in enumerate(STATUS_NAMES):
            pick = status == code
            if pick.any():
                ax.scatter(centers[pick, 0], centers[pick, 1], s=4, c=STATUS_COLORS[code],
                           label=f"{label} ({pick.sum()})", linewidths=0)
        ax.set_title(mpl_text(name), fontsize=9)
        ax.legend(fontsize=6, loc="lower left", markerscale=2)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def animation(path: Path, scenario: Scenario, trajectory: Trajectory, title: str,
              frames: int = 40) -> None:
    """Write an animated GIF of one episode (``frames`` frames, 512 × 416 px)."""
    fig, ax = plt.subplots(figsize=(6.4, 5.2), dpi=80)
    _workspace(ax, scenario, annulus=False)
    discs = _obstacle_patches(ax, trajectory, 0.0)
    (arm,) = ax.plot([], [], "-o", color="tab:blue", lw=2, ms=3)
    (trace,) = ax.plot([], [], "-", color="tab:green", lw=1)
    (seen,) = ax.plot([], [], ".", color="tab:red", ms=2)
    title = mpl_text(title)
    label = ax.set_title(title, fontsize=11)
    ax.tick_params(labelsize=9)
    ax.set_xlabel("x [m]", fontsize=10)
    ax.set_ylabel("y [m]", fontsize=10)
    fig.tight_layout()
    index = np.linspace(0, len(trajectory.t) - 1, frames).astype(int)
    cumulative = np.cumsum([len(s) for s in trajectory.sensed])
    points = (np.concatenate([s for s in trajectory.sensed if len(s)])
              if cumulative[-1] else np.zeros((0, 2)))

    def draw(k: int):
        i = index[k]
        arm.set_data(trajectory.points[i, :, 0], trajectory.points[i, :, 1])
        trace.set_data(trajectory.points[: i + 1, -1, 0], trajectory.points[: i + 1, -1, 1])
        shown = points[: cumulative[i]]
        seen.set_data(shown[:, 0], shown[:, 1])
        label.set_text(f"{title}  t = {trajectory.t[i]:.1f} s")
        for disc, center in zip(discs, trajectory.obstacles_at(float(trajectory.t[i]))[0],
                                strict=True):
            disc.set_center((float(center[0]), float(center[1])))
        return arm, trace, seen, label

    movie = FuncAnimation(fig, draw, frames=len(index), blit=False)
    movie.save(str(path), writer=PillowWriter(fps=8))
    plt.close(fig)


def failure_figure(folder: Path, problem_id: str, scenario: Scenario,
                   trajectories: Mapping[str, Trajectory]) -> list[Figure]:
    """Snapshots of each law's typical failure (titles name the law, mode and episode)."""
    if not trajectories:
        return []
    snapshots(folder / f"{problem_id}_failures.png", scenario, trajectories)
    return [Figure(f"figures/{problem_id}_failures.png", "Typical failure of each law in the "
                   "Monte Carlo (the episode of its most common failure mode with the median "
                   "end time): robot snapshots, sensed points, the true obstacles (moving "
                   "ones faint where they started).")]
