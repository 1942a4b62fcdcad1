"""The ``cartesian-inertia`` kind: M_p(q) at the tip, its singularities, isotropy and ellipses.

:func:`solve` reads as the solution sheet does: derive :math:`M_p(q)` and its singular and
isotropic configurations, evaluate it at q* (when every parameter has a value), draw the
figures, record the results and compare the stated answers (``docs/cartesian-inertia.md``;
the spec keys are in :mod:`armkit.kinds.cartesian_inertia.inputs`).
"""

from __future__ import annotations

from armkit.kinds import SolveContext
from armkit.kinds.cartesian_inertia.analysis import (
    Derivation,
    NoNumbers,
    Numbers,
    derive,
    evaluate_numbers,
    isotropy_where,
    vector_text,
)
from armkit.kinds.cartesian_inertia.computed import computed_answers
from armkit.kinds.cartesian_inertia.figures import draw_figures
from armkit.kinds.cartesian_inertia.inputs import CartesianInertiaInputs
from armkit.kinds.cartesian_inertia.record import (
    numeric_findings,
    numeric_results,
    symbolic_findings,
    symbolic_results,
)
from armkit.kinds.cartesian_inertia.references import (
    compare_all,
    fmt,
    reference_findings,
)
from armkit.kinds.cartesian_inertia.steps import (
    force_step,
    isotropy_step,
    numeric_route_steps,
    numeric_step,
    symbolic_steps,
)
from armkit.results import Figure, ProblemResult, Reference, Step

NAME = "cartesian-inertia"


def solve(inputs: CartesianInertiaInputs, context: SolveContext) -> ProblemResult:
    """Solve one ``cartesian-inertia`` spec: compute, record, present."""
    spec = inputs.spec
    progress = context.task("Cartesian inertia", 4)
    derivation = derive(inputs, progress)
    numbers = evaluate_numbers(inputs, derivation.ci)
    figures: tuple[Figure, ...] = ()
    if isinstance(numbers, Numbers) and not derivation.ci.numeric_route:
        progress.advance(2)
        figures = draw_figures(inputs, numbers, context.figures_dir, context.problem_id,
                               41 if context.quick else 81)
    progress.close()
    results = {**symbolic_results(derivation), **numeric_results(derivation, numbers)}
    references = compare_all(inputs.references, computed_answers(inputs, derivation, numbers))
    q_text = vector_text(inputs.q) if inputs.q is not None else "(not given)"
    findings = (*inputs.robot.notes, *symbolic_findings(derivation),
                *numeric_findings(numbers, q_text),
                *reference_findings(references))
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         results=results, findings=list(findings), references=list(references),
                         steps=list(steps(derivation, numbers, q_text)), figures=list(figures),
                         statement=spec.statement, summary=summary(numbers, references))


def steps(derivation: Derivation, numbers: Numbers | NoNumbers, q_text: str
          ) -> tuple[Step, ...]:
    """Return the derivation steps, then the numbers at q* and the forces (if computed)."""
    if derivation.ci.numeric_route:
        symbolic: tuple[Step, ...] = tuple(numeric_route_steps(derivation.ci))
    else:
        symbolic = (*symbolic_steps(derivation.ci, derivation.energies),
                    isotropy_step(derivation.isotropy, isotropy_where(derivation.isotropy)))
    if isinstance(numbers, NoNumbers):
        return symbolic
    return (*symbolic, numeric_step(derivation.ci, numbers.value, q_text),
            force_step(numbers.responses))


def summary(numbers: Numbers | NoNumbers, references: tuple[Reference, ...]) -> str:
    """``"Mp(q*) = [...], isotropic: False; references: 9 agree, 6 disagree"``."""
    if isinstance(numbers, NoNumbers):
        text = "symbolic only (no numbers at a configuration)"
    elif numbers.value.Mp is None:
        text = "$q^*$ is singular: $M_p(q^*)$ does not exist"
    else:
        text = (f"$M_p(q^*)$ = {fmt(numbers.value.Mp)}, isotropic: "
                f"{'yes' if numbers.isotropic else 'no'}")
    if references:
        agree = sum(r.agrees for r in references)
        text += f"; references: {agree} agree, {len(references) - agree} disagree"
    return text
