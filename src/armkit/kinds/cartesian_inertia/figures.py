"""Figures of Cartesian inertia: ellipses drawn on the robot, over a grid, isotropy map.

Pure drawing functions of arrays (the numbers come from
:mod:`armkit.analysis.cartesian.numeric`); each writes one SVG with Matplotlib's ``Agg``
backend and closes its figure. Ellipses are drawn in the x-y plane of the task (the
x-y block of the mobility :math:`J M^{-1} J^T` when the task has more coordinates).
:func:`draw_figures` draws the three figures of one problem from its inputs and numbers.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Callable, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402

from armkit.analysis.cartesian.numeric import CartesianFunctions, evaluate_grid  # noqa: E402
from armkit.errors import ModelError, SpecError  # noqa: E402
from armkit.kinds.cartesian_inertia.analysis import Numbers  # noqa: E402
from armkit.kinds.cartesian_inertia.inputs import CartesianInertiaInputs  # noqa: E402
from armkit.model.robot import Robot  # noqa: E402
from armkit.numeric.evaluate import numeric_function  # noqa: E402
from armkit.results import Figure  # noqa: E402


def ellipse_points(matrix: np.ndarray, center: Sequence[float], scale: float = 1.0,
                   samples: int = 120) -> np.ndarray:
    """Return points of the image of the unit circle under a 2x2 PSD matrix.

    ``center + scale * A u`` for unit vectors ``u``, shape (samples, 2).
    """
    angle = np.linspace(0.0, 2.0 * np.pi, samples)
    circle = np.stack([np.cos(angle), np.sin(angle)])
    return (np.asarray(center, float)[:, None] + scale * np.asarray(matrix, float) @ circle).T


def _square_root(matrix: np.ndarray) -> np.ndarray:
    w, v = np.linalg.eigh(np.asarray(matrix, float))
    return v @ np.diag(np.sqrt(np.clip(w, 0.0, None))) @ v.T


def _robot(ax, skeleton: np.ndarray, color: str = "0.2", alpha: float = 1.0,
           width: float = 3.0) -> None:
    ax.plot(skeleton[:, 0], skeleton[:, 1], "-", color=color, lw=width, alpha=alpha,
            solid_capstyle="round")
    ax.plot(skeleton[:-1, 0], skeleton[:-1, 1], "o", color="white", mec=color, ms=5,
            alpha=alpha)
    ax.plot(skeleton[-1, 0], skeleton[-1, 1], "o", color=color, ms=4, alpha=alpha)


def plot_at_point(path: Path, skeleton: np.ndarray, mobility: np.ndarray,
                  manipulability: np.ndarray | None,
                  forces: Sequence[tuple[np.ndarray, np.ndarray]], title: str,
                  note: str = "") -> float:
    """Draw the robot at the evaluation point with its ellipses and force arrows.

    The force-acceleration ellipse (unit forces), the dynamic manipulability ellipse (unit
    torques; ``manipulability`` is ``J M^-1``) and the force/acceleration arrows.

    Returns
    -------
    float
        The drawing scale [m per (m/s^2)] of the acceleration ellipses and arrows.
    """
    skeleton = np.asarray(skeleton, float)
    tip = skeleton[-1]
    reach = max(float(np.ptp(skeleton, axis=0).max()), 1e-3)
    G = np.asarray(mobility, float)[:2, :2]
    largest = max(float(np.linalg.eigvalsh(G).max()), 1e-12)
    if manipulability is not None:
        largest = max(largest, float(np.linalg.svd(manipulability[:2], compute_uv=False).max()))
    scale = 0.35 * reach / largest
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    _robot(ax, skeleton)
    accel = ellipse_points(G, tip, scale)
    ax.plot(accel[:, 0], accel[:, 1], color="tab:blue",
            label=r"$\{M_p^{-1}F : \|F\| = 1\}$ (tip accelerations)")
    if manipulability is not None:
        A = np.asarray(manipulability, float)[:2]
        dyn = ellipse_points(_square_root(A @ A.T), tip, scale)
        ax.plot(dyn[:, 0], dyn[:, 1], "--", color="tab:green",
                label=r"$\{J M^{-1}\tau : \|\tau\| = 1\}$ (dyn. manipulability)")
    for k, (force, acc) in enumerate(forces):
        f = np.asarray(force, float)[:2]
        a = np.asarray(acc, float)[:2]
        norm = max(float(np.linalg.norm(f)), 1e-12)
        fn = f / norm * 0.25 * reach
        ax.annotate("", tip + fn, tip, arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.5))
        ax.annotate("", tip + scale * a / norm, tip,
                    arrowprops=dict(arrowstyle="->", color="tab:purple", lw=1.5, ls=":"))
        label = "F (direction)" if k == 0 else None
        ax.plot([], [], color="tab:red", label=label)
        if k == 0:
            ax.plot([], [], ":", color="tab:purple", label=r"$\ddot p$ per unit force")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(_wrap(title), fontsize=10)
    if note:
        ax.text(0.02, 0.02, note, transform=ax.transAxes, fontsize=8, va="bottom",
                bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    fig.tight_layout()
    fig.savefig(path, format="svg")
    plt.close(fig)
    return scale


def _wrap(title: str, width: int = 52) -> str:
    """Break a long title into lines that fit above the axes (and beside a colorbar)."""
    return "\n".join(textwrap.wrap(title, width, break_on_hyphens=False)) or title


def plot_grid(path: Path, skeletons: Sequence[np.ndarray], tips: np.ndarray,
              mobilities: np.ndarray, index: np.ndarray, title: str) -> float:
    """Draw force-acceleration ellipses at the tips of a grid of configurations.

    Colored by the isotropy index (smallest over largest eigenvalue of ``M_p``); a few
    robots in grey.

    Returns the drawing scale [m per (m/s^2)].
    """
    tips = np.asarray(tips, float)[:, :2]
    G = np.asarray(mobilities, float)[:, :2, :2]
    spread = max(float(np.ptp(tips, axis=0).max()), 1e-3)
    largest = max(float(np.linalg.eigvalsh(G).max()), 1e-12)
    scale = 0.06 * spread / largest * np.sqrt(max(len(tips), 1)) / 3.0
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    cmap = plt.get_cmap("viridis")
    step = max(1, len(skeletons) // 6)
    for skeleton in list(skeletons)[::step]:
        _robot(ax, np.asarray(skeleton, float), color="0.6", alpha=0.35, width=1.5)
    for tip, g, value in zip(tips, G, index, strict=True):
        pts = ellipse_points(g, tip, scale)
        ax.plot(pts[:, 0], pts[:, 1], color=cmap(float(np.clip(value, 0, 1))), lw=1.0)
    mappable = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, 1))
    fig.colorbar(mappable, ax=ax, label=r"isotropy index $\lambda_{min}/\lambda_{max}$ of $M_p$")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(_wrap(title), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format="svg")
    plt.close(fig)
    return scale


def plot_isotropy_map(path: Path, axis1: np.ndarray, axis2: np.ndarray, index: np.ndarray,
                      point: Sequence[float] | np.ndarray, labels: tuple[str, str],
                      title: str) -> None:
    """Draw the isotropy index over two joint variables, with the evaluation point marked."""
    fig, ax = plt.subplots(figsize=(6.0, 4.6))
    image = ax.pcolormesh(axis1, axis2, np.asarray(index).T, shading="auto", cmap="viridis",
                          vmin=0, vmax=1, rasterized=True)
    levels = [0.9, 0.99, 0.999]
    contour = ax.contour(axis1, axis2, np.asarray(index).T, levels=levels, colors="white",
                         linewidths=0.8)
    ax.clabel(contour, fontsize=7)
    ax.plot([point[0]], [point[1]], "r*", ms=12, label="evaluation point")
    fig.colorbar(image, ax=ax, label=r"$\lambda_{min}/\lambda_{max}$ of $M_p$")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(_wrap(title), fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, format="svg")
    plt.close(fig)


# ------------------------------------------------------------------------------------------
# the figures of one problem
# ------------------------------------------------------------------------------------------
def grid_axes(q: np.ndarray, joint_types: Sequence[str], ranges: np.ndarray | None,
              samples: int) -> list[np.ndarray]:
    """Return sample values of the first (up to) two joints.

    The given ranges, else q* +- pi for a revolute joint and q* +- max(1, 0.75 |q*|) for a
    prismatic one.
    """
    axes = []
    for i in range(min(len(q), 2)):
        if ranges is not None:
            lo, hi = ranges[i]
        elif joint_types[i] == "P":
            half = max(1.0, 0.75 * abs(q[i]))
            lo, hi = q[i] - half, q[i] + half
        else:
            lo, hi = q[i] - np.pi, q[i] + np.pi
        full_turn = joint_types[i] != "P" and abs(hi - lo - 2 * np.pi) < 1e-9
        axes.append(np.linspace(lo, hi, samples, endpoint=not full_turn))
    return axes


def configurations(q: np.ndarray, axes: list[np.ndarray]) -> np.ndarray:
    """All combinations of ``axes`` for the first joints, the others at ``q`` (k, n)."""
    mesh = np.meshgrid(*axes, indexing="ij")
    qs = np.tile(np.asarray(q, float), (mesh[0].size, 1))
    for i, values in enumerate(mesh):
        qs[:, i] = values.ravel()
    return qs


def skeleton_points(robot: Robot, given: sp.MatrixBase | None) -> sp.Matrix:
    """Return the points drawn as the robot (x-y), as expressions of ``q``, shape (k, 2).

    ``given`` (``[evaluate] skeleton``), else the joints, flange and tip of a chain, or the
    base, the COMs and the tip of a bodies model.
    """
    if given is not None:
        return sp.Matrix(given)
    if robot.form in ("planar", "dh"):
        names = [f"joint{i}" for i in range(1, robot.n + 1)] + ["flange", "tip"]
        rows = [list(robot.points[k][:2, 0]) for k in names if k in robot.points]
    else:
        rows = [[0, 0]] + [list(b.com[:2, 0]) for b in robot.bodies] + [list(robot.tip[:2, 0])]
    return sp.Matrix(rows)


def draw_figures(inputs: CartesianInertiaInputs, numbers: Numbers, directory: Path,
                 prefix: str, map_points: int = 81) -> tuple[Figure, ...]:
    """Draw the three figures of a ``cartesian-inertia`` problem into ``directory``.

    Parameters
    ----------
    inputs : CartesianInertiaInputs
    numbers : Numbers
        At the evaluation point.
    directory : Path
        Where the SVG files go (their paths are returned relative to its parent).
    prefix : str
        File name prefix (the problem id).
    map_points : int
        Samples per joint of the isotropy map.

    Raises
    ------
    SpecError
        Located at the skeleton (or the robot) when a point lacks a numeric value.
    """
    robot, title = inputs.robot, inputs.spec.title
    if inputs.q is None:  # a symbolic-only problem: nothing to draw
        return ()
    q = inputs.q
    keys = ("evaluate", "skeleton") if inputs.skeleton is not None else ("robot",)
    try:
        skeleton = numeric_function(skeleton_points(robot, inputs.skeleton), [robot.q],
                                    params=dict(robot.params), what="skeleton")
    except (ModelError, SpecError) as exc:
        message = exc.message if isinstance(exc, SpecError) else str(exc)
        raise inputs.spec.error(keys, message) from None
    drawn = [_ellipses_figure(directory, prefix, title, skeleton, numbers, q)]
    axes = grid_axes(q, robot.joint_types, inputs.grid, inputs.grid_points)
    drawn.append(_grid_figure(directory, prefix, title, skeleton, numbers.functions,
                              configurations(q, axes)))
    if len(q) >= 2:
        fine = grid_axes(q, robot.joint_types, inputs.grid, map_points)
        drawn.append(_isotropy_figure(directory, prefix, title, numbers.functions, fine, q,
                                      robot.joint_types))
    return tuple(Figure(f"figures/{name}", caption) for name, caption in drawn)


def _ellipses_figure(directory: Path, prefix: str, title: str, skeleton: Callable,
                     numbers: Numbers, q: np.ndarray) -> tuple[str, str]:
    value = numbers.value
    JMinv = np.linalg.solve(value.M.T, value.J.T).T
    ellipse = numbers.ellipse
    note = ("eigenvalues of $M_p$: " + ", ".join(f"{v:.4g}" for v in ellipse.eigenvalues)
            + f" kg\nisotropy index {ellipse.isotropy_index:.4g}"
            + (" (singular)" if value.singular else ""))
    name = f"{prefix}_ellipses.svg"
    scale = plot_at_point(directory / name, skeleton(q), value.mobility, JMinv,
                          [(r.force, r.acceleration) for r in numbers.responses],
                          f"{title}: q* = ({', '.join(f'{v:.4g}' for v in q)})", note)
    return name, ("The robot at $q^*$ with the ellipse of tip accelerations produced by unit "
                  "forces ($M_p^{-1} F$, axes along the eigenvectors of $M_p$), the dynamic "
                  r"manipulability ellipse ($J M^{-1} \tau$, unit torques) and each force's "
                  "direction with its acceleration per unit force (scale "
                  f"{scale:.3g} m per m/s²).")


def _grid_figure(directory: Path, prefix: str, title: str, skeleton: Callable,
                 functions: CartesianFunctions, qs: np.ndarray) -> tuple[str, str]:
    grid = evaluate_grid(functions, qs)
    name = f"{prefix}_ellipse_grid.svg"
    plot_grid(directory / name, list(skeleton(qs)), grid["p"], grid["mobility"],
              grid["isotropy_index"], f"{title}: tip-acceleration ellipses, {len(qs)} "
              "configurations")
    return name, ("Ellipses of tip accelerations under unit forces at the tips of a grid of "
                  "configurations (the first joints over the ranges of the isotropy map, the "
                  "others at $q^*$), colored by the isotropy index of $M_p$ (1 = isotropic).")


def _isotropy_figure(directory: Path, prefix: str, title: str, functions: CartesianFunctions,
                     axes: list[np.ndarray], q: np.ndarray,
                     joint_types: Sequence[str] = ("R", "R")
                     ) -> tuple[str, str]:
    index = evaluate_grid(functions, configurations(q, axes))["isotropy_index"]
    name = f"{prefix}_isotropy.svg"
    shape = (len(axes[0]), len(axes[1]))
    plot_isotropy_map(directory / name, axes[0], axes[1], index.reshape(shape), q[:2],
                      _joint_labels(joint_types),
                      f"{title}: isotropy of $M_p$ (other joints at $q^*$)")
    return name, ("Isotropy index (smallest over largest eigenvalue of $M_p$) over joints 1 "
                  "and 2, the star at $q^*$: $M_p$ is isotropic where the index is 1; it "
                  "drops to 0 at singular configurations.")


def _joint_labels(joint_types: Sequence[str]) -> tuple[str, str]:
    """Return the axis labels of joints 1 and 2 with units ([rad] or [m] if prismatic)."""
    units = ["[m]" if str(t).upper().startswith("P") else "[rad]" for t in joint_types[:2]]
    return f"$q_1$ {units[0]}", f"$q_2$ {units[1]}"
