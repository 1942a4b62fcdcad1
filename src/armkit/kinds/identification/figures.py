"""Figures of an ``identification`` problem (Matplotlib, ``Agg``, SVG).

The estimate against the truth with its confidence intervals, the excitation motion, and
the validation torques predicted with the estimate against the measured ones.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armkit.kinds import SolveContext
from armkit.kinds.identification.compute import Identification
from armkit.report.figures import pyplot
from armkit.results import Figure


def _save(plt: Any, fig: Any, context: SolveContext, name: str) -> str:
    fig.tight_layout()
    fig.savefig(context.figures_dir / name)
    plt.close(fig)
    return f"figures/{name}"


def estimate_figure(result: Identification, context: SolveContext) -> Figure:
    """Plot the true and estimated base parameters (CI as error bars), and the error in σ."""
    plt = pyplot()
    estimate, truth = result.estimate, result.model.beta_true
    names = [str(s) for s in result.model.identified.symbols]
    x = np.arange(len(names))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(max(6.0, 0.7 * len(names) + 2), 6.2),
                                      sharex=True)
    top.bar(x - 0.2, truth, 0.4, label="true", color="tab:gray")
    half = 0.5 * (estimate.interval[:, 1] - estimate.interval[:, 0])
    top.bar(x + 0.2, estimate.values, 0.4, yerr=half, capsize=3, label="estimate "
            f"({estimate.level:.0%} CI)", color="tab:blue")
    smallest = float(np.min(np.abs(truth[truth != 0]), initial=1.0))
    top.set_yscale("symlog", linthresh=max(1e-3, smallest))
    top.set_ylabel("parameter value [SI units]")
    top.legend(fontsize=8)
    top.grid(True, axis="y", alpha=0.3)
    noisy = bool(np.any(estimate.std > 0))
    error = (estimate.values - truth) / np.where(estimate.std > 0, estimate.std, 1.0)
    bottom.bar(x, error, 0.5, color="tab:orange")
    if noisy:
        z = half[0] / estimate.std[0] if estimate.std[0] > 0 else 1.96
        for level in (z, -z):
            bottom.axhline(level, color="k", ls="--", lw=0.8)
        bottom.set_ylabel("(β̂ − β)/σ_β [1]")
    else:
        bottom.set_ylabel("β̂ − β [SI units]")
    bottom.set_xticks(x, names)
    bottom.set_xlabel("identified base parameter")
    bottom.grid(True, axis="y", alpha=0.3)
    path = _save(plt, fig, context, f"{context.problem_id}_estimate.svg")
    return Figure(path, "True and estimated base parameters (symmetric-log scale) with their "
                  "confidence intervals; below, each error in units of its standard deviation "
                  "(dashed: the interval's half-width).")


def excitation_figure(result: Identification, context: SolveContext) -> Figure:
    """Plot the excitation motion: joint positions and velocities over time."""
    plt = pyplot()
    s = result.excitation.samples
    fig, (ax_q, ax_dq) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    limits = result.limits
    for i in range(s.q.shape[1]):
        line, = ax_q.plot(s.t, s.q[:, i], lw=1.1, label=f"q{i + 1}")
        ax_dq.plot(s.t, s.dq[:, i], lw=1.1, color=line.get_color())
        for bound in (limits.q_min[i], limits.q_max[i]):
            ax_q.axhline(bound, color=line.get_color(), ls=":", lw=0.8)
        for bound in (-limits.dq_max[i], limits.dq_max[i]):
            ax_dq.axhline(bound, color=line.get_color(), ls=":", lw=0.8)
    ax_q.set_ylabel("q [rad or m]")
    ax_dq.set_ylabel("q̇ [rad/s or m/s]")
    ax_dq.set_xlabel("t [s]")
    ax_q.legend(fontsize=8, ncol=4)
    for ax in (ax_q, ax_dq):
        ax.grid(True, alpha=0.3)
    path = _save(plt, fig, context, f"{context.problem_id}_excitation.svg")
    return Figure(path, f"Excitation motion (condition number of the stacked regressor "
                  f"{result.estimate.condition:.3g}); dotted: the joint limits.")


def validation_figure(result: Identification, context: SolveContext) -> Figure:
    """Plot the predicted against the measured validation torques, and the prediction error."""
    plt = pyplot()
    v = result.validation
    n = v.tau.shape[1]
    fig, axes = plt.subplots(n, 2, figsize=(11, 2.0 * n + 1), sharex=True, squeeze=False,
                             gridspec_kw={"width_ratios": [2, 1]})
    t = v.samples.t
    for i in range(n):
        ax, err = axes[i, 0], axes[i, 1]
        ax.plot(t, v.tau[:, i], color="tab:gray", lw=0.6, label="measured")
        ax.plot(t, result.predicted[:, i], color="tab:blue", lw=1.2, label="predicted with β̂")
        ax.plot(t, v.tau_true[:, i], "k--", lw=0.8, label="exact")
        ax.set_ylabel(f"u{i + 1} [N m or N]")
        err.plot(t, result.predicted[:, i] - v.tau_true[:, i], color="tab:red", lw=1.0)
        err.set_ylabel(f"û{i + 1} − u{i + 1} [N m or N]")
        for a in (ax, err):
            a.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=3)
    axes[0, 1].set_title("prediction error (against the exact torque)", fontsize=9)
    for a in axes[-1]:
        a.set_xlabel("t [s]")
    path = _save(plt, fig, context, f"{context.problem_id}_validation.svg")
    return Figure(path, "Validation motion: the torques predicted with the estimate against "
                  "the measured (noisy) and exact ones; right, the prediction error.")


def identification_figures(result: Identification, context: SolveContext) -> list[Figure]:
    """Draw every figure of the problem."""
    return [estimate_figure(result, context), excitation_figure(result, context),
            validation_figure(result, context)]
