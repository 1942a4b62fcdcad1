"""The figures of the ``tracking-comparison`` kind (Matplotlib, ``Agg``, SVG).

The simulation's error and torque norms and per-joint histories, and the torques at t*
against the coefficient whose break-even value is closest to its given value.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.kinds import SolveContext
from armkit.kinds.tracking_comparison.analysis import Instant
from armkit.report.figures import pyplot
from armkit.results import Figure
from armkit.sim.tracking import TrackingRun

COLORS = {"fbl": "tab:blue", "glb": "tab:red", "slotine-li": "tab:green",
          "pd-gravity": "tab:purple"}
"""Line colour of each law."""


def _style(run: TrackingRun) -> str:
    return "-" if run.model == "true" else "--"


def tracking_figures(runs: Sequence[TrackingRun], context: SolveContext) -> list[Figure]:
    """Plot the error and torque norms, and the per-joint histories, of every run."""
    return [_norms_figure(runs, context), _joints_figure(runs, context)]


def _norms_figure(runs: Sequence[TrackingRun], context: SolveContext) -> Figure:
    plt = pyplot()
    name = f"{context.problem_id}_tracking_norms.svg"
    fig, (ax_e, ax_u) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for run in runs:
        en = np.linalg.norm(run.e, axis=-1)
        ax_e.semilogy(run.t, np.maximum(en, 1e-12), _style(run), color=COLORS.get(run.law),
                      label=f"{run.label} ({run.model})", lw=1.3)
        ax_u.plot(run.t, np.linalg.norm(run.u, axis=-1), _style(run), color=COLORS.get(run.law),
                  lw=1.3)
    ax_e.set_ylabel("‖e(t)‖ [rad]")
    ax_e.set_ylim(bottom=1e-8)
    ax_u.set_ylabel("‖u(t)‖ [N m]")
    ax_u.set_xlabel("t [s]")
    ax_e.legend(fontsize=7, ncol=2)
    ax_e.grid(True, which="both", alpha=0.3)
    ax_u.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(context.figures_dir / name)
    plt.close(fig)
    return Figure(f"figures/{name}", "Tracking error norm (log scale) and torque norm "
                  "for every law; solid: exact model, dashed: perturbed coefficients.")


def _joints_figure(runs: Sequence[TrackingRun], context: SolveContext) -> Figure:
    plt = pyplot()
    name = f"{context.problem_id}_tracking_joints.svg"
    n = runs[0].e.shape[1]
    fig, axes = plt.subplots(n, 2, figsize=(9, 2.2 * n + 1), sharex=True, squeeze=False)
    for run in runs:
        for i in range(n):
            axes[i, 0].plot(run.t, run.e[:, i], _style(run), color=COLORS.get(run.law), lw=1.1,
                            label=f"{run.label} ({run.model})" if i == 0 else None)
            axes[i, 1].plot(run.t, run.u[:, i], _style(run), color=COLORS.get(run.law), lw=1.1)
    for i in range(n):
        axes[i, 0].set_ylabel(f"e{i + 1} [rad]")
        axes[i, 1].set_ylabel(f"u{i + 1} [N m]")
        for ax in axes[i]:
            ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(context.figures_dir / name)
    plt.close(fig)
    return Figure(f"figures/{name}", "Per-joint tracking errors and torques of every "
                  "law (solid: exact model, dashed: perturbed coefficients).")


def _closest_flip(values: Mapping[sp.Symbol, float],
                  flips: Mapping[str, Mapping[str, list[float]]]
                  ) -> tuple[str, float, list[float]] | None:
    """``(name, given value, roots)`` of the break-even relatively closest to its value."""
    best: tuple[float, str, float, list[float]] | None = None
    for per in flips.values():
        for name, roots in per.items():
            value = values[sp.Symbol(name, real=True)]
            distance = min(abs(np.log(r / value)) for r in roots)
            if best is None or distance < best[0]:
                best = (distance, name, value, roots)
    return None if best is None else (best[1], best[2], best[3])


def sensitivity_figure(inst: Instant, values: Mapping[sp.Symbol, float],
                       flips: Mapping[str, Mapping[str, list[float]]], context: SolveContext
                       ) -> list[Figure]:
    """Plot |u_FBL,i| and |u_GLB,i| at t* against one coefficient.

    The coefficient is the one whose break-even value is relatively closest to its given
    value (no figure when no coefficient flips an answer).
    """
    closest = _closest_flip(values, flips)
    if closest is None:
        return []
    plt = pyplot()
    name, value, roots = closest
    a = sp.Symbol(name, real=True)
    others = {k: v for k, v in values.items() if k != a}
    grid = np.linspace(0.0, 1.5 * max(max(roots), value), 300)
    f_fbl = sp.lambdify(a, list(sp.Matrix(inst.u_fbl).subs(others)), "numpy")
    f_glb = sp.lambdify(a, list(sp.Matrix(inst.u_glb).subs(others)), "numpy")
    n = len(inst.conditions)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.4), squeeze=False)
    for i, ax in enumerate(axes[0]):
        ax.plot(grid, np.abs(np.broadcast_to(f_fbl(grid)[i], grid.shape)), color=COLORS["fbl"],
                label="|u_FBL|")
        ax.plot(grid, np.abs(np.broadcast_to(f_glb(grid)[i], grid.shape)), color=COLORS["glb"],
                label="|u_GLB|")
        ax.axvline(value, color="k", ls=":", lw=1, label=f"given {name} = {value:.3g}")
        for r in flips.get(f"joint {i + 1}", {}).get(name, []):
            ax.axvline(r, color="gray", ls="--", lw=1)
        ax.set_xlabel(name)
        ax.set_title(f"joint {i + 1}")
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("torque at t* [N m]")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    path = f"{context.problem_id}_torque_vs_{name}.svg"
    fig.savefig(context.figures_dir / path)
    plt.close(fig)
    return [Figure(f"figures/{path}", f"Torques of both laws at t* against {name} (the other "
                   "coefficients at their given values): dotted, the given value; dashed, where "
                   "the larger-torque law changes.")]
