r"""Solve an ``interaction-matrix`` problem: J of an image feature, its null space, and IBVS.

The interaction matrix of point and composed image features, its rank and null space,
checks of candidate camera motions and of the stated answers, and an IBVS run
(``docs/vision.md``; the keys in ``docs/spec-format.md``).

:func:`solve` computes (:mod:`.analysis`, :mod:`.references`, :mod:`.servo`), records the
results and findings, and presents them (:mod:`.steps`, :mod:`.figures`). The spec is read
once, by :func:`armkit.kinds.interaction_matrix.inputs.read`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from armkit.kinds.animations import image_animation
from armkit.kinds.base import SolveContext
from armkit.kinds.interaction_matrix.analysis import Analysis, analyze
from armkit.kinds.interaction_matrix.figures import servo_figures
from armkit.kinds.interaction_matrix.inputs import InteractionProblem
from armkit.kinds.interaction_matrix.references import compare_references
from armkit.kinds.interaction_matrix.servo import (
    ServoOutcome,
    feature_track,
    run_servo,
    servo_finding,
    servo_result,
    servo_step,
    servo_summary,
)
from armkit.kinds.interaction_matrix.steps import derivation_steps
from armkit.results import Animation, Figure, Layer, ProblemResult, Reference, frame_indices
from armkit.vision.features import VELOCITY_NAMES

NAME = "interaction-matrix"


def _results(problem: InteractionProblem, analysis: Analysis, servo: dict[str, Any] | None
             ) -> dict[str, Any]:
    """Return the named results (``docs/vision.md``), ``servo`` last when run."""
    null = analysis.null
    results: dict[str, Any] = {
        "feature": sp.Matrix(problem.feature.expressions),
        "J": analysis.J, "J_value": analysis.J_value, "rank": null.rank,
        "nullity": null.nullity, "null_basis": null.basis,
        "null_basis_orthonormal": null.orthonormal, "rank_generic": analysis.rank_generic,
        "null_basis_symbolic": (list(analysis.null_basis_symbolic)
                                if analysis.null_basis_symbolic is not None else None),
        "null_basis_note": analysis.null_basis_note,
        "null_motions": list(analysis.motions), "singular_values": null.singular_values,
        "candidates": [c.as_result() for c in analysis.candidates],
        "velocity_order": list(VELOCITY_NAMES),
    }
    if analysis.barycenter is not None:
        results["barycenter_comparison"] = analysis.barycenter
    if servo is not None:
        results["servo"] = servo
    return results


def _analysis_findings(analysis: Analysis) -> list[str]:
    """Return the findings about J, the candidates and the barycenter comparison."""
    null = analysis.null
    findings = [f"J is {analysis.J.rows}x6 with rank {null.rank} and nullity {null.nullity} at "
                f"the evaluation point (generic rank {analysis.rank_generic})."]
    for c in analysis.candidates:
        findings.append(f"{c.name}: {'in' if c.in_null_space else 'not in'} the null space "
                        f"(|J x| = {c.residual:.4g}, relative {c.relative_residual:.3g})"
                        + (f"; {c.fix}" if c.fix else "") + ".")
    if analysis.barycenter is not None:
        ev = analysis.barycenter["at_evaluation_point"]
        findings.append("J of the image barycenter and J of the point feature of the 3-D "
                        f"barycenter {'agree' if ev['agree'] else 'differ'} at the evaluation "
                        f"point (|ΔJ| = {ev['difference_norm']:.4g}).")
    return findings


def _reference_findings(references: list[Reference]) -> list[str]:
    return [f"reference {r.name}: {'agrees' if r.agrees else 'disagrees'} — {r.detail}"
            for r in references]


def _figures(problem: InteractionProblem, outcome: ServoOutcome | None,
             context: SolveContext) -> list[Figure]:
    """Return the four IBVS figures, or none when there was no run."""
    if outcome is None or outcome.run is None:
        return []
    return servo_figures(outcome.run, outcome.settings.points_world,
                         feature_track(problem, outcome.run), context.figures_dir,
                         context.problem_id)


def _animations(outcome: ServoOutcome | None) -> tuple[Animation, ...]:
    """Return the image-plane motion of the IBVS run, and the camera's path seen from above."""
    if outcome is None or outcome.run is None:
        return ()
    run = outcome.run
    camera = run.poses[:, :3, 3]
    index = frame_indices(len(run.t))
    path = np.full((len(index), len(index), 2), np.nan)  # the path so far, NaN = not yet
    for k in range(len(index)):
        path[k, : k + 1] = camera[index[: k + 1], :2]
    points = np.asarray(outcome.settings.points_world, dtype=float)[:, :2]
    top = Animation(title="camera path (top view)", t=run.t[index],
                    layers=(Layer("scene points", points, "markers", "tab:green"),
                            Layer("camera", path, "line", "tab:blue")),
                    xlabel="x [m]", ylabel="y [m]")
    return (image_animation("IBVS image plane", run.t, run.image, run.desired_image), top)


def _summary(analysis: Analysis, outcome: ServoOutcome | None) -> str:
    in_null = sum(c.in_null_space for c in analysis.candidates)
    return (f"rank {analysis.null.rank}, nullity {analysis.null.nullity}; "
            f"{in_null}/{len(analysis.candidates)} candidates in the null space"
            + servo_summary(outcome))


def solve(problem: InteractionProblem, context: SolveContext) -> ProblemResult:
    """Derive J, its null space, check the candidates and references, and run IBVS.

    Parameters
    ----------
    problem : InteractionProblem
        What :func:`armkit.kinds.interaction_matrix.inputs.read` read from the spec.
    context : SolveContext
        Output folder, progress, and ``quick`` (at most 400 IBVS samples).
    """
    if context.quick:
        problem = problem.with_quick_servo()
    # compute
    analysis = analyze(problem)
    references = compare_references(problem, analysis)
    outcome = run_servo(problem, context)
    # record
    servo = servo_result(outcome) if outcome is not None else None
    results = _results(problem, analysis, servo)
    findings = _analysis_findings(analysis) + _reference_findings(references)
    if outcome is not None and servo is not None:
        findings.append(servo_finding(outcome, servo))
    # present
    steps = derivation_steps(problem, analysis)
    ibvs_step = servo_step(outcome) if outcome is not None else None
    if ibvs_step is not None:
        steps.append(ibvs_step)
    spec = problem.spec
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         results=results, findings=findings, references=references,
                         steps=steps, figures=_figures(problem, outcome, context),
                         statement=spec.statement, summary=_summary(analysis, outcome),
                         animations=_animations(outcome))


__all__ = ["NAME", "solve"]
