"""Figures of a ``collision-detection`` run: the residuals against the true external torque.

Each function writes one SVG with Matplotlib's ``Agg`` backend and closes its figure.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from armkit.kinds.collision_detection.analysis import Outcome  # noqa: E402
from armkit.kinds.collision_detection.inputs import CollisionInputs  # noqa: E402
from armkit.results import Figure  # noqa: E402


def residuals(inputs: CollisionInputs, outcome: Outcome, path: Path) -> None:
    """One panel per joint: r_i, the true tau_ext,i, its first-order lag, the threshold band."""
    run = outcome.run
    n = run.residual.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(7, 2.0 * n + 0.7), sharex=True, squeeze=False)
    c = inputs.contact
    for j in range(n):
        ax = axes[j, 0]
        band = inputs.threshold[j]
        ax.axhspan(-band, band, color="tab:gray", alpha=0.15, label="threshold band")
        ax.axvspan(c.t_start, c.t_end, color="tab:orange", alpha=0.08, label="contact")
        ax.plot(run.t, run.tau_ext[:, j], color="black", lw=1.0, label="τ_ext = J_cᵀF (true)")
        ax.plot(run.t, run.lag[:, j], color="tab:green", lw=1.0, ls="--",
                label="first-order lag of τ_ext")
        ax.plot(run.t, run.residual[:, j], color="tab:blue", lw=1.2, label="residual r")
        ax.set_ylabel(f"joint {j + 1} [N m]")
        ax.grid(alpha=0.3)
    if outcome.detection.detected_at is not None:
        for ax in axes[:, 0]:
            ax.axvline(outcome.detection.detected_at, color="tab:red", lw=0.8, ls=":")
    axes[0, 0].legend(fontsize=7, ncol=3, loc="lower left", bbox_to_anchor=(0, 1.02, 1, 0.2),
                      mode="expand", borderaxespad=0)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def draw(inputs: CollisionInputs, outcome: Outcome, directory: Path,
         problem_id: str) -> list[Figure]:
    """Draw the figures; return their records."""
    name = f"{problem_id}_residuals.svg"
    residuals(inputs, outcome, directory / name)
    return [Figure(f"figures/{name}", "Momentum residual against the true external joint "
                   "torque J_cᵀF and its first-order lag, with the threshold band and the "
                   "detection time (dotted)")]


__all__ = ["draw", "residuals"]
