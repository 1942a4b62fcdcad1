r"""The ``collision-detection`` kind: the momentum residual during a tracked motion.

Compute (one run with the contact), record (detection, isolation, false alarms, the force
estimate, the samples), present (derivation, the residual figure). See
``docs/collision-detection.md``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armkit.errors import MissingValueError, ModelError
from armkit.kinds.animations import arm_animation
from armkit.kinds.base import SolveContext
from armkit.kinds.collision_detection.analysis import Outcome, contact_jacobian, run
from armkit.kinds.collision_detection.figures import draw
from armkit.kinds.collision_detection.inputs import NAME, CollisionInputs
from armkit.kinds.collision_detection.references import compare_all
from armkit.kinds.collision_detection.steps import derivation_steps, outcome_step
from armkit.results import Animation, ProblemResult

SAMPLE_PERIOD = 0.01
"""Spacing [s] of ``samples`` in results.json."""


def solve(inputs: CollisionInputs, context: SolveContext) -> ProblemResult:
    """Solve one ``collision-detection`` spec."""
    try:
        outcome = run(inputs, context.quick)
    except ModelError as exc:
        raise inputs.spec.error(("model", "scale"), str(exc)) from None
    results = _results(inputs, outcome)
    references = compare_all(inputs.stated, results, inputs.dt)
    findings = [*_findings(inputs, outcome),
                *(("Agrees: " if r.agrees else "Disagrees: ") + r.detail for r in references)]
    steps = [*derivation_steps(inputs), outcome_step(inputs, outcome)]
    figures = draw(inputs, outcome, context.figures_dir, context.problem_id,
                   contact_jacobian(inputs))
    d = outcome.detection
    summary = ((f"detected at {d.detected_at:.4g} s" if d.detected_at is not None
                else "NOT detected") + f", isolated link {d.isolated_link} (contact on link "
               f"{inputs.contact.link}), {d.false_alarms} false alarms")
    spec = inputs.spec
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         statement=spec.statement, results=results, findings=findings,
                         references=references, steps=steps, figures=figures,
                         summary=summary + (f"; references {sum(r.agrees for r in references)}"
                                            f"/{len(references)} agree" if references else ""),
                         animations=_animations(inputs, outcome))


def _animations(inputs: CollisionInputs, outcome: Outcome) -> tuple[Animation, ...]:
    """Return the arm's tracked motion with the contact force applied."""
    try:
        return (arm_animation(inputs.robot, "tracked motion with the contact", outcome.run.t,
                              {"arm": outcome.run.q}),)
    except MissingValueError:
        return ()


def _results(inputs: CollisionInputs, outcome: Outcome) -> dict[str, Any]:
    r = outcome.run
    every = max(1, int(round(SAMPLE_PERIOD / float(np.median(np.diff(r.t))))))
    pick = np.arange(0, len(r.t), every)
    d = outcome.detection
    results: dict[str, Any] = {
        "detected_at": d.detected_at,
        "detection_delay": (None if d.detected_at is None
                            else d.detected_at - inputs.contact.t_start),
        "isolated_link": d.isolated_link,
        "contact_link": inputs.contact.link,
        "false_alarms": d.false_alarms,
        "alarm_time_outside_contact": d.alarm_time_outside,
        "control_law": inputs.law,
        "model_exact": inputs.scale.exact,
        "residual_before_contact_max": outcome.residual_before_contact,
        "residual_outside_contact_max": outcome.residual_outside.tolist(),
        "residual_vs_lag_max": outcome.residual_vs_lag,
        "residual_vs_joint_space_max": outcome.residual_vs_joint_space,
        "lag_bound": outcome.lag_bound,
        "samples": {"t": r.t[pick].tolist(), "q": r.q[pick].tolist(),
                    "residual": r.residual[pick].tolist(),
                    "tau_ext": r.tau_ext[pick].tolist()},
    }
    if outcome.force_estimate is not None:
        results.update(force_estimate=outcome.force_estimate.tolist(),
                       force_true=np.array(inputs.contact.force).tolist(),
                       force_observable=np.asarray(outcome.force_observable).tolist(),
                       force_estimate_at=outcome.force_at,
                       force_observable_rank=outcome.force_rank)
    return results


def _findings(inputs: CollisionInputs, outcome: Outcome) -> list[str]:
    d = outcome.detection
    c = inputs.contact
    found = [(f"contact detected at {d.detected_at:.4g} s, {1e3 * (d.detected_at - c.t_start):.3g}"
              " ms after it began" if d.detected_at is not None else
              "the contact was NOT detected (the residual stayed inside the threshold)"),
             f"isolated link {d.isolated_link}: the contact is on link {c.link}"
             + ("" if d.isolated_link == c.link else " (isolation WRONG or incomplete)"),
             f"{d.false_alarms} false alarms outside the contact window and its "
             f"{outcome.settle:.3g} s decay; outside it |r| reaches "
             f"{np.round(outcome.residual_outside, 4).tolist()} N m (thresholds "
             f"{np.round(inputs.threshold, 4).tolist()} N m)"]
    if inputs.scale.exact and inputs.q_std == 0 and inputs.dq_std == 0:
        found.append(f"without contact the residual stays within "
                     f"{outcome.residual_before_contact:.2e} N m (exact model, no noise)")
    found.append(f"the residual follows the first-order lag of J_cᵀF within "
                 f"{outcome.residual_vs_lag:.2e} N m and the joint-space residual within "
                 f"{outcome.residual_vs_joint_space:.2e} N m")
    if outcome.force_estimate is not None and outcome.force_observable is not None:
        observable = outcome.force_observable
        rel = (np.linalg.norm(outcome.force_estimate - observable)
               / max(np.linalg.norm(observable), 1e-12))
        full = len(observable) == outcome.force_rank
        found.append(f"force estimate at {outcome.force_at:.4g} s: "
                     f"{np.round(outcome.force_estimate, 4).tolist()} N (true "
                     f"{np.array(c.force).tolist()} N"
                     + ("" if full else f", of which {np.round(observable, 4).tolist()} N is "
                        f"observable: J_c has rank {outcome.force_rank}")
                     + f"; relative error {rel:.2e})")
    return found
