r"""Solve an ``interaction-matrix`` problem: J of an image feature, its null space, and IBVS.

The interaction matrix of point and composed image features, its rank and null space,
checks of candidate camera motions and of the stated answers, and an IBVS run
(``docs/vision.md``; the keys in ``docs/spec-format.md``).

:func:`solve` computes (:mod:`.analysis`, :mod:`.references`, :mod:`.servo`), records the
results and findings, and presents them (:mod:`.steps`, :mod:`.figures`). The spec is read
once, by :func:`armkit.kinds.interaction_matrix.inputs.read`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from armkit.errors import ModelError, SimulationDivergedError
from armkit.kinds.animations import image_animation
from armkit.kinds.base import SolveContext
from armkit.kinds.interaction_matrix.analysis import Analysis, analyze
from armkit.kinds.interaction_matrix.arm import arm_finding, arm_result
from armkit.kinds.interaction_matrix.comparison import (
    ComparisonOutcome,
    comparison_figures,
    comparison_findings,
    comparison_result,
    fov_result,
    run_comparison,
)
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
from armkit.kinds.interaction_matrix.shapes import ShapeProblem, solve_shape
from armkit.kinds.interaction_matrix.steps import derivation_steps
from armkit.kinds.interaction_matrix.symbolic_inputs import SymbolicProblem
from armkit.kinds.interaction_matrix.symbolic_solve import solve_symbolic
from armkit.results import Animation, Figure, Layer, ProblemResult, Reference, frame_indices
from armkit.vision.eye_in_hand import EyeInHandRun, simulate_eye_in_hand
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


def _arm_animations(extras: _Extras) -> tuple[Animation, ...]:
    """Return the image plane of the eye-in-hand run and the camera's path in the base frame."""
    run = extras.arm
    if run is None:
        return ()
    index = frame_indices(len(run.t))
    camera = run.camera_poses[:, :3, 3]
    path = np.full((len(index), len(index), 2), np.nan)
    for k in range(len(index)):
        path[k, : k + 1] = camera[index[: k + 1], :2]
    top = Animation(title="eye-in-hand: camera path (top view)", t=run.t[index],
                    layers=(Layer("camera", path, "line", "tab:blue"),),
                    xlabel="x [m]", ylabel="y [m]")
    return (image_animation("eye-in-hand image plane", run.t, run.image, run.desired_image),
            top)


def _summary(analysis: Analysis, outcome: ServoOutcome | None, extras: _Extras) -> str:
    in_null = sum(c.in_null_space for c in analysis.candidates)
    text = (f"rank {analysis.null.rank}, nullity {analysis.null.nullity}; "
            f"{in_null}/{len(analysis.candidates)} candidates in the null space"
            + servo_summary(outcome))
    if extras.comparison is not None:
        text += "; compared " + ", ".join(extras.comparison.runs)
    if extras.arm is not None:
        e = extras.arm.error_norm
        text += f"; eye-in-hand error {e[0]:.3g} → {e[-1]:.3g}"
    return text


@dataclass(frozen=True)
class _Extras:
    """The comparison of laws and the eye-in-hand run, when the spec asks for them."""

    comparison: ComparisonOutcome | None
    arm: EyeInHandRun | None
    arm_failure: str = ""


def _run_extras(problem: InteractionProblem, context: SolveContext) -> _Extras:
    comparison = None
    settings, servo = problem.comparison, problem.servo
    if settings is not None and settings.laws and servo is not None:
        task = context.task("servo-law comparison", 1)
        comparison = run_comparison(settings, np.asarray(servo.points_world),
                                    np.asarray(servo.initial_pose),
                                    np.asarray(servo.desired_pose), servo.focal,
                                    servo.primary.gain, servo.dt, servo.duration)
        task.close()
    if problem.arm is None:
        return _Extras(comparison, None)
    task = context.task("eye-in-hand simulation", 1)
    try:
        return _Extras(comparison, simulate_eye_in_hand(problem.arm))
    except (ModelError, SimulationDivergedError) as exc:   # an outcome, J still stands
        return _Extras(comparison, None, str(exc))
    finally:
        task.close()


def _record_extras(problem: InteractionProblem, outcome: ServoOutcome | None, extras: _Extras,
                   results: dict[str, Any], findings: list[str]) -> None:
    """Add the FOV report, the comparison and the eye-in-hand run to results and findings."""
    bounds = problem.bounds
    if outcome is not None and outcome.run is not None and bounds is not None:
        fov = fov_result(outcome.run.t, outcome.run.image, bounds)
        results["servo"] = {**results["servo"], "fov": fov}
        findings.append("IBVS field of view: " + (
            f"points {fov['points_left_image']} left the image (first at "
            f"{fov['first_exit_time']:.3g} s)." if fov["left_image"]
            else "every point stayed in the image."))
    if extras.comparison is not None:
        results["servo_comparison"] = comparison_result(extras.comparison)
        findings += comparison_findings(extras.comparison)
    if extras.arm is not None and problem.arm is not None:
        results["eye_in_hand"] = arm_result(extras.arm, problem.arm)
        findings.append(arm_finding(results["eye_in_hand"]))
        if problem.bounds is not None:
            fov = fov_result(extras.arm.t, extras.arm.image, problem.bounds)
            results["eye_in_hand"]["fov"] = fov
            findings.append("Eye-in-hand field of view: " + (
                f"points {fov['points_left_image']} left the image (first at "
                f"{fov['first_exit_time']:.3g} s)." if fov["left_image"]
                else "every point stayed in the image."))
    elif extras.arm_failure:
        results["eye_in_hand"] = {"failed": extras.arm_failure}
        findings.append(f"Eye-in-hand: the run failed ({extras.arm_failure}); no figures.")


def _extra_figures(problem: InteractionProblem, extras: _Extras, context: SolveContext
                   ) -> list[Figure]:
    figures: list[Figure] = []
    if extras.comparison is not None and problem.servo is not None:
        figures += comparison_figures(extras.comparison, np.asarray(problem.servo.points_world),
                                      context.figures_dir, context.problem_id)
    if extras.arm is not None:
        from armkit.kinds.interaction_matrix.comparison_plots import arm_figures

        figures += arm_figures(extras.arm, problem.bounds, context.figures_dir,
                               context.problem_id)
    return figures


def solve(problem: InteractionProblem | ShapeProblem | SymbolicProblem, context: SolveContext
          ) -> ProblemResult:
    """Derive J, its null space, check the candidates and references, and run IBVS.

    Parameters
    ----------
    problem : InteractionProblem, ShapeProblem or SymbolicProblem
        What :func:`armkit.kinds.interaction_matrix.inputs.read` read from the spec.
    context : SolveContext
        Output folder, progress, and ``quick`` (at most 400 IBVS samples).
    """
    if isinstance(problem, ShapeProblem):
        return solve_shape(problem, context)
    if isinstance(problem, SymbolicProblem):
        return solve_symbolic(problem, context)
    if context.quick:
        problem = problem.with_quick_servo()
    # compute
    analysis = analyze(problem)
    references = compare_references(problem, analysis)
    outcome = run_servo(problem, context)
    extras = _run_extras(problem, context)
    # record
    servo = servo_result(outcome) if outcome is not None else None
    results = _results(problem, analysis, servo)
    findings = _analysis_findings(analysis) + _reference_findings(references)
    if outcome is not None and servo is not None:
        findings.append(servo_finding(outcome, servo))
    _record_extras(problem, outcome, extras, results, findings)
    # present
    steps = derivation_steps(problem, analysis)
    ibvs_step = servo_step(outcome) if outcome is not None else None
    if ibvs_step is not None:
        steps.append(ibvs_step)
    spec = problem.spec
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         results=results, findings=findings, references=references,
                         steps=steps, figures=_figures(problem, outcome, context)
                         + _extra_figures(problem, extras, context),
                         statement=spec.statement, summary=_summary(analysis, outcome, extras),
                         animations=_animations(outcome) + _arm_animations(extras))


__all__ = ["NAME", "solve"]
