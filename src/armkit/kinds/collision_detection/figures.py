"""Figures of a ``collision-detection`` run: the residuals against the true external torque.

Each function writes one SVG with Matplotlib's ``Agg`` backend and closes its figure.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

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


def force_estimates(inputs: CollisionInputs, outcome: Outcome, jacobian, path: Path) -> None:
    """Plot the force estimate (J_c^T)^# r over time against the observable part of the true F."""
    run = outcome.run
    c = inputs.contact
    inside = (run.t >= c.t_start) & (run.t < c.t_end)
    force = np.array(c.force)
    estimate = np.array([np.linalg.pinv(jacobian(q).T) @ r
                         for q, r in zip(run.q[inside], run.residual[inside], strict=True)])
    observable = np.array([np.linalg.pinv(jacobian(q).T) @ (jacobian(q).T @ force)
                           for q in run.q[inside]])
    fig, ax = plt.subplots(figsize=(7, 3.4))
    for i, name in enumerate("xyz"[:len(force)]):
        line, = ax.plot(run.t[inside], estimate[:, i], label=f"F̂_{name}")
        ax.plot(run.t[inside], observable[:, i], ls="--", color=line.get_color(),
                label=f"F_{name} (observable part)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("force [N]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def draw(inputs: CollisionInputs, outcome: Outcome, directory: Path, problem_id: str,
         jacobian=None) -> list[Figure]:
    """Draw the figures (the force estimate when ``jacobian`` is given); return their records."""
    name = f"{problem_id}_residuals.svg"
    residuals(inputs, outcome, directory / name)
    figures = [Figure(f"figures/{name}", "Momentum residual against the true external joint "
                      "torque J_cᵀF and its first-order lag, with the threshold band and the "
                      "detection time (dotted)")]
    if jacobian is not None:
        name = f"{problem_id}_force.svg"
        force_estimates(inputs, outcome, jacobian, directory / name)
        figures.append(Figure(f"figures/{name}", "Contact-force estimate (J_cᵀ)^# r during "
                              "the contact against the observable part of the true force"))
    return figures


__all__ = ["draw", "force_estimates", "residuals"]
