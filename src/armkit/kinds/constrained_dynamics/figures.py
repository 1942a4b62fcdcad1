"""Figures of a constrained-dynamics solution (SVG).

The ``plot_*`` functions write one file each: the configurations sampled on h(q) = 0
coloured by the conditioning of [A; D], two simulations of the same motion compared, and
hybrid control. :func:`manifold_figure` and :func:`simulation_figures` write them into
the output's ``figures/`` folder and return their :class:`~armkit.results.Figure` records.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armkit.analysis.constrained.choice import normalized_det  # noqa: E402
from armkit.analysis.constrained.numeric import NumericConstraints  # noqa: E402
from armkit.analysis.constrained.study import Study  # noqa: E402
from armkit.kinds.base import SolveContext  # noqa: E402
from armkit.kinds.constrained_dynamics.simulation import Runs  # noqa: E402
from armkit.results import Figure  # noqa: E402
from armkit.sim.constrained import ConstrainedTrajectory, HybridResult  # noqa: E402

FLOOR = 1e-17
"""Values plotted on log axes are clipped below at this."""
MANIFOLD_CAPTION = ("Configurations sampled on h(q) = 0 (q1, q2 plane), coloured by the "
                    "conditioning of [A; D]; crosses mark configurations on h(q) = 0 where "
                    "det [A; D] = 0 at the spec's parameter values.")
SIMULATIONS_CAPTION = ("The same constrained motion integrated as the reduced model in (q, v) "
                       "and as the full model with Lagrange multipliers (Baumgarte): joint "
                       "angles, constraint forces, drift |h(q)| with the gap between the two, "
                       "and the energy balance T + U - W.")
HYBRID_CAPTION = ("Hybrid force/velocity control on the reduced model, run on the "
                  "Lagrange-multiplier model: pseudo-velocity v against v_d, constraint force "
                  "λ against λ_d, and the torques.")


def plot_comparison(reduced: ConstrainedTrajectory, full: ConstrainedTrajectory, path: Path
                    ) -> Path:
    """Plot joint angles, constraint forces, constraint drift and energy balance.

    The two integrations of the same motion are compared.
    """
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), constrained_layout=True)
    ax = axes[0, 0]
    for i in range(reduced.q.shape[1]):
        line, = ax.plot(reduced.t, reduced.q[:, i], label=f"$q_{i + 1}$ reduced")
        ax.plot(full.t, full.q[:, i], "--", color=line.get_color(), alpha=0.8,
                label=f"$q_{i + 1}$ multipliers")
    ax.set(xlabel="t [s]", ylabel="q [rad]", title="joint motion (solid: reduced, "
           "dashed: multipliers)")
    ax.legend(fontsize=7, ncol=2)
    ax = axes[0, 1]
    for i in range(reduced.lam.shape[1]):
        line, = ax.plot(reduced.t, reduced.lam[:, i], label=rf"$\lambda_{i + 1}$ reduced")
        ax.plot(full.t, full.lam[:, i], "--", color=line.get_color(), alpha=0.8,
                label=rf"$\lambda_{i + 1}$ multipliers")
    ax.set(xlabel="t [s]", ylabel=r"$\lambda$", title="constraint force")
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    ax.semilogy(reduced.t, np.maximum(reduced.drift, FLOOR), label="reduced model")
    ax.semilogy(full.t, np.maximum(full.drift, FLOOR), "--", label="multipliers (Baumgarte)")
    N = min(len(reduced.t), len(full.t))
    gap = np.abs(reduced.q[:N] - full.q[:N]).max(axis=1)
    ax.semilogy(reduced.t[:N], np.maximum(gap, FLOOR), ":", label="max |q_red - q_mult|")
    ax.set(xlabel="t [s]", ylabel="|h(q)|, gap", title="constraint drift and agreement")
    ax.legend(fontsize=7)
    ax = axes[1, 1]
    ax.semilogy(reduced.t, np.maximum(np.abs(reduced.energy_error), FLOOR), label="reduced")
    ax.semilogy(full.t, np.maximum(np.abs(full.energy_error), FLOOR), "--",
                label="multipliers")
    ax.set(xlabel="t [s]", ylabel="|T + U - W - E0| [J]", title="energy balance")
    ax.legend(fontsize=7)
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_hybrid(result: HybridResult, path: Path) -> Path:
    """Pseudo-velocity tracking and constraint-force regulation of the hybrid controller."""
    traj = result.trajectory
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    ax = axes[0]
    for i in range(traj.v.shape[1]):
        line, = ax.plot(traj.t, traj.v[:, i], label=f"$v_{i + 1}$")
        ax.plot(traj.t, result.v_desired[:, i], "--", color=line.get_color(),
                label=f"$v_{{d,{i + 1}}}$")
    ax.set(xlabel="t [s]", ylabel="v [m/s]", title="pseudo-velocity tracking")
    ax.legend(fontsize=7)
    ax = axes[1]
    for i in range(traj.lam.shape[1]):
        line, = ax.plot(traj.t, traj.lam[:, i], label=rf"$\lambda_{i + 1}$")
        ax.plot(traj.t, result.lam_desired[:, i], "--", color=line.get_color(),
                label=rf"$\lambda_{{d,{i + 1}}}$")
    ax.set(xlabel="t [s]", ylabel=r"$\lambda$ [N]", title="constraint force regulation")
    ax.legend(fontsize=7)
    ax = axes[2]
    for i in range(traj.u.shape[1]):
        ax.plot(traj.t, traj.u[:, i], label=f"$u_{i + 1}$")
    ax.set(xlabel="t [s]", ylabel="u [N m]", title="commanded torques")
    ax.legend(fontsize=7)
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_singular_map(samples: np.ndarray, measure: np.ndarray,
                      singular_q: Sequence[Sequence[float]], path: Path,
                      axes_index: tuple[int, int] = (0, 1)) -> Path:
    """Plot sampled configurations on h(q) = 0 in a joint-angle plane.

    They are coloured by the conditioning of [A; D]; configurations where it is singular
    are marked.
    """
    i, j = axes_index

    def wrap(angle: np.ndarray | float) -> np.ndarray:  # display only: angles shown in (-π, π]
        return np.mod(np.asarray(angle) + np.pi, 2 * np.pi) - np.pi

    fig, ax = plt.subplots(figsize=(5.5, 4.5), constrained_layout=True)
    sc = ax.scatter(wrap(samples[:, i]), wrap(samples[:, j]), c=measure, s=8, cmap="viridis")
    fig.colorbar(sc, ax=ax, label="|det [A; D]| / row norms")
    for k, q in enumerate(singular_q):
        ax.plot(wrap(q[i]), wrap(q[j]), "rx", ms=10, mew=2,
                label="det [A; D] = 0" if k == 0 else None)
    ax.set(xlabel=f"$q_{i + 1}$ [rad]", ylabel=f"$q_{j + 1}$ [rad]",
           title="configurations on h(q) = 0")
    if len(singular_q):
        ax.legend(fontsize=8)
    fig.savefig(path)
    plt.close(fig)
    return path


def manifold_figure(study: Study, context: SolveContext) -> Figure:
    """Plot the sampled configurations of a study (:func:`plot_singular_map`)."""
    numc = NumericConstraints.from_completion(study.completion, study.values)
    square = np.concatenate([numc.A(study.samples), numc.completion(study.samples)], axis=1)
    witnesses = [w for r in study.det_reach for w in r.witnesses]
    path = context.figures_dir / f"{context.problem_id}_manifold.svg"
    plot_singular_map(study.samples, normalized_det(square), witnesses, path)
    return Figure(f"figures/{path.name}", MANIFOLD_CAPTION)


def simulation_figures(runs: Runs, context: SolveContext) -> list[Figure]:
    """Plot the two integrations compared, and the hybrid controller when it ran."""
    path = context.figures_dir / f"{context.problem_id}_simulations.svg"
    plot_comparison(runs.reduced, runs.multipliers, path)
    out = [Figure(f"figures/{path.name}", SIMULATIONS_CAPTION)]
    if runs.hybrid is not None:
        path = context.figures_dir / f"{context.problem_id}_hybrid.svg"
        plot_hybrid(runs.hybrid, path)
        out.append(Figure(f"figures/{path.name}", HYBRID_CAPTION))
    return out
