"""Figures of a ``regulation`` problem: level sets of W with the equilibria, and the runs.

Each function writes one SVG with Matplotlib's ``Agg`` backend and closes its figure.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armkit.control.regulation import Regulation  # noqa: E402
from armkit.kinds.regulation.analysis import Confirmation, Equilibrium  # noqa: E402
from armkit.numeric.evaluate import numeric_function  # noqa: E402
from armkit.results import Figure  # noqa: E402


def level_sets(reg: Regulation, equilibria: list[Equilibrium], runs: Confirmation,
               path: Path) -> None:
    """Contours of W(q) (V at rest) for 2 joints, the equilibria and the simulated paths."""
    W = numeric_function(reg.potential, [reg.q], what="W(q)")
    points = np.concatenate([np.array([e.q for e in equilibria]).reshape(-1, 2),
                             runs.runs.q.reshape(-1, 2)])
    points = points[np.isfinite(points).all(axis=1)]
    lo, hi = points.min(axis=0) - 0.6, points.max(axis=0) + 0.6
    a, b = np.meshgrid(np.linspace(lo[0], hi[0], 160), np.linspace(lo[1], hi[1], 160))
    values = np.asarray(W(np.stack([a, b], axis=-1)), dtype=float).reshape(a.shape)
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    levels = np.quantile(values, np.linspace(0.0, 0.9, 28) ** 2)
    contour = ax.contour(a, b, values, levels=np.unique(levels), cmap="viridis",
                         linewidths=0.8)
    fig.colorbar(contour, ax=ax, label="W(q) = V(q, 0) + const [J]")
    for k in range(runs.runs.q.shape[0]):
        ax.plot(runs.runs.q[k, :, 0], runs.runs.q[k, :, 1], color="tab:gray", lw=0.9)
        ax.plot(*runs.starts[k], marker="x", color="tab:gray")
    for k, eq in enumerate(equilibria, start=1):
        ax.plot(*eq.q, marker="o", ms=8, color="tab:red",
                markerfacecolor="tab:red" if eq.stable else "white")
        ax.annotate(f"{k} ({'stable' if eq.stable else 'unstable'})", (eq.q[0], eq.q[1]),
                    textcoords="offset points", xytext=(6, 6), fontsize=8)
    qd = np.array(reg.qd, dtype=float).reshape(-1)
    ax.plot(*qd, marker="*", ms=12, color="tab:blue", label="q_d")
    ax.set_xlabel("q1 [rad]")
    ax.set_ylabel("q2 [rad]")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("Level sets of W, equilibria (filled: stable) and simulated paths", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def potential_curve(reg: Regulation, equilibria: list[Equilibrium], path: Path) -> None:
    """W(q) of one joint over the equilibria's range, with the equilibria marked."""
    W = numeric_function(reg.potential, [reg.q], what="W(q)")
    qs = np.array([e.q[0] for e in equilibria])
    lo, hi = qs.min() - 1.0, qs.max() + 1.0
    grid = np.linspace(lo, hi, 400)
    values = np.asarray(W(grid[:, None]), dtype=float).reshape(-1)
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    ax.plot(grid, values, color="tab:blue")
    for k, eq in enumerate(equilibria, start=1):
        w = float(np.asarray(W(eq.q[None]), dtype=float).reshape(-1)[0])
        ax.plot(eq.q[0], w, marker="o", color="tab:red",
                markerfacecolor="tab:red" if eq.stable else "white")
        ax.annotate(f"{k}", (eq.q[0], w), textcoords="offset points", xytext=(5, 5))
    ax.set_xlabel("q1 [rad]")
    ax.set_ylabel("W(q) = V(q, 0) + const [J]")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def joint_errors(reg: Regulation, runs: Confirmation, path: Path) -> None:
    """Plot the error q_d - q of every run over time."""
    qd = np.array(reg.qd, dtype=float).reshape(-1)
    n = len(qd)
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.9 * n + 0.6), sharex=True, squeeze=False)
    count = runs.runs.q.shape[0]
    for j in range(n):
        ax = axes[j, 0]
        for b in range(count):
            label = f"near eq. {b + 1}" if b < count - 1 else "from q0"
            ax.plot(runs.runs.t, qd[j] - runs.runs.q[b, :, j], label=label)
        ax.set_ylabel(f"e{j + 1} [rad]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def draw(reg: Regulation, equilibria: list[Equilibrium], runs: Confirmation,
         directory: Path, problem_id: str) -> list[Figure]:
    """Draw the figures that apply; return their records."""
    figures = []
    if len(reg.q) == 2 and equilibria:
        name = f"{problem_id}_level_sets.svg"
        level_sets(reg, equilibria, runs, directory / name)
        figures.append(Figure(f"figures/{name}", "Level sets of W(q) (the Lyapunov function "
                              "at rest), the equilibria and the simulated paths"))
    if len(reg.q) == 1 and equilibria:
        name = f"{problem_id}_potential.svg"
        potential_curve(reg, equilibria, directory / name)
        figures.append(Figure(f"figures/{name}", "W(q), the Lyapunov function at rest, with "
                              "the equilibria (filled: stable)"))
    name = f"{problem_id}_errors.svg"
    joint_errors(reg, runs, directory / name)
    figures.append(Figure(f"figures/{name}", "Joint errors q_d − q of the simulations from "
                          "near each equilibrium and from q0"))
    return figures
