"""The ``redundancy`` kind: joint velocities for prioritized tasks, at one instant and over time.

:func:`solve` reads as the solution sheet does: derive the task kinematics, apply every
method at (q*, t*), measure the conflicts between the tasks, simulate (``[simulate]``),
draw the figures, record the results and compare the stated answers
(``docs/redundancy.md``; the spec keys are in :mod:`armkit.kinds.redundancy.inputs`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from armkit.errors import MissingValueError
from armkit.kinds.animations import arm_animation
from armkit.kinds.base import SolveContext
from armkit.kinds.redundancy.analysis import Instant, evaluate, symbolic_minimum_norm
from armkit.kinds.redundancy.inputs import RedundancyInputs
from armkit.kinds.redundancy.kinematics import skeleton_function, task_models
from armkit.kinds.redundancy.record import (
    fmt,
    instant_findings,
    instant_results,
    simulation_findings,
    simulation_results,
)
from armkit.kinds.redundancy.references import compare_all
from armkit.kinds.redundancy.simulation import Run, simulate
from armkit.kinds.redundancy.steps import all_steps
from armkit.results import Animation, Figure, ProblemResult, Reference

NAME = "redundancy"


def solve(inputs: RedundancyInputs, context: SolveContext) -> ProblemResult:
    """Solve one ``redundancy`` spec: compute, record, present."""
    spec = inputs.spec
    models = task_models(inputs)
    instant = evaluate(inputs, models)
    solution = symbolic_minimum_norm(inputs, models)
    runs = simulate(inputs, models, context)
    figures: tuple[Figure, ...] = ()
    if runs:
        from armkit.kinds.redundancy.figures import draw_figures

        figures = draw_figures(inputs, models, runs, skeleton_function(inputs.robot),
                               context.figures_dir, context.problem_id)
    results = {**instant_results(models, instant),
               **({"dq_symbolic.pseudoinverse": solution} if solution is not None else {}),
               **simulation_results(inputs, models, runs)}
    references = compare_all(inputs.references, results)
    findings = (*instant_findings(inputs, models, instant),
                *simulation_findings(inputs, models, runs),
                *(r.detail for r in references))
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         results=results, findings=list(findings), references=list(references),
                         steps=list(all_steps(inputs, models, instant, solution)),
                         figures=list(figures), statement=spec.statement,
                         summary=summary(instant, references),
                         animations=_animations(inputs, runs))


def _animations(inputs: RedundancyInputs, runs: Sequence[Run]) -> tuple[Animation, ...]:
    """Return the arm under each method of ``[simulate]`` (one animation, every method)."""
    if not runs:
        return ()
    t = runs[0].t
    histories: dict[str, np.ndarray] = {str(r.method): r.q for r in runs
                                        if r.q.shape[0] == t.size}
    try:
        return (arm_animation(inputs.robot, "redundancy resolution", t, histories),)
    except MissingValueError:
        return ()


def summary(instant: Instant, references: tuple[Reference, ...]) -> str:
    """``"sns: dq = [...], s = [...]; references: 2 agree, 0 disagree"``."""
    chosen = [o for o in instant.outcomes if o.method == "sns"]
    last = chosen[0] if chosen else instant.outcomes[-1]
    text = f"{last.method}: dq = {fmt(last.dq)}"
    if last.method == "sns":
        text += f", s = {fmt(last.scaling)}"
    if references:
        agree = sum(r.agrees for r in references)
        text += f"; references: {agree} agree, {len(references) - agree} disagree"
    return text
