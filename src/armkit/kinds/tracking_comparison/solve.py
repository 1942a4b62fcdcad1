r"""The ``tracking-comparison`` kind: feedback linearization vs the Lyapunov-based law.

Δu = u_FBL − u_GLB in general form, both laws at the instant ``[evaluate]``, which one
uses the larger torque per joint and when that changes, the stated answers, and every law
in simulation with exact and perturbed controller models. See
``docs/tracking-control.md``; the spec sections are read by :mod:`.inputs`.
"""

from __future__ import annotations

from typing import Any, Sequence

import sympy as sp

from armkit.kinds import SolveContext
from armkit.kinds.tracking_comparison.analysis import (
    GeneralDifference,
    Instant,
    break_even,
    cross_check,
    evaluate_instant,
    exact_gains,
    general_difference,
    larger_torques,
    law_model,
    parameter_values,
)
from armkit.kinds.tracking_comparison.figures import sensitivity_figure
from armkit.kinds.tracking_comparison.findings import (
    break_even_findings,
    cross_check_finding,
    identity_finding,
    instant_findings,
    larger_findings,
)
from armkit.kinds.tracking_comparison.inputs import NAME, TrackingInputs
from armkit.kinds.tracking_comparison.numeric import (
    compiled_plant,
    is_numeric,
    numeric_difference,
    numeric_family,
    numeric_law_model,
)
from armkit.kinds.tracking_comparison.references import Computed, compare_references
from armkit.kinds.tracking_comparison.simulation import SimulationReport, run_simulation
from armkit.kinds.tracking_comparison.steps import derivation_steps
from armkit.model import derive_dynamics
from armkit.numeric.evaluate import NumericDynamics, numeric_dynamics
from armkit.results import ProblemResult, Reference

__all__ = ["solve"]


def solve(inputs: TrackingInputs, context: SolveContext) -> ProblemResult:
    """Compare the laws symbolically, at ``[evaluate]``, and in simulation."""
    # compute
    eom = derive_dynamics(inputs.robot)
    Kp, Kd = exact_gains(inputs.gains)
    simulate = inputs.simulate is not None
    family = None
    plant: NumericDynamics | None = None
    if is_numeric(eom):  # a chain of numbers only: the compiled dynamics (see .numeric)
        compiled = compiled_plant(eom)
        plant = compiled
        model = numeric_law_model(eom, compiled, inputs.trajectory, inputs.at)
        family = numeric_family(compiled, inputs.simulate.laws if inputs.simulate else ())
        values: dict[sp.Symbol, float] = dict(inputs.robot.params)
        coefficient_values: dict[sp.Symbol, float] = {}
    else:
        model = law_model(eom)
        values, coefficient_values = parameter_values(eom)
    general = None if family is not None else general_difference(eom, model, Kp, Kd)
    instant = evaluate_instant(inputs.robot, model, inputs.trajectory, inputs.at, Kp, Kd, values)
    larger = larger_torques(instant)
    numeric = instant.numeric
    if family is None:
        plant = numeric_dynamics(eom) if numeric is not None or simulate else None
    check = (cross_check(plant, inputs.gains, instant, numeric)
             if plant is not None and numeric is not None else None)
    if general is None:
        general = numeric_difference(inputs.robot.n, Kp, Kd, check is not None and check[1])
    flips = (break_even(instant.conditions, values)
             if numeric is not None and model.symbols else None)
    references = compare_references(inputs.stated,
                                    Computed(inputs.robot, instant, larger, values))
    simulation = (run_simulation(inputs, context, eom, plant, family)
                  if plant is not None and simulate else SimulationReport({}, ()))
    # record
    results = {**_results(general, instant, larger, coefficient_values, flips),
               **simulation.results}
    findings = [*model.findings, identity_finding(general), *instant_findings(instant),
                *([cross_check_finding(*check, numeric=family is not None)]
                  if check is not None else []),
                *larger_findings(instant, larger, values),
                *(break_even_findings(flips, values) if flips is not None else []),
                *(("Agrees: " if ref.agrees else "Disagrees: ") + ref.detail
                  for ref in references),
                *simulation.findings]
    # present
    figures = [*(sensitivity_figure(instant, values, flips, context) if flips is not None
                 else []), *simulation.figures]
    steps = [*derivation_steps(inputs.trajectory, general.delta, instant, values, inputs.arm),
             *simulation.steps]
    return ProblemResult(id=context.problem_id, kind=NAME, title=inputs.spec.title,
                         spec=inputs.spec.source, statement=inputs.spec.statement,
                         results=results, findings=findings, references=references,
                         steps=steps, figures=figures, summary=_summary(larger, references),
                         animations=simulation.animations)


def _results(general: GeneralDifference, instant: Instant, larger: list[str],
             coefficient_values: dict[sp.Symbol, float],
             flips: dict[str, dict[str, list[float]]] | None) -> dict[str, Any]:
    """Return the named results of ``results.json`` (before the simulation's)."""
    results: dict[str, Any] = dict(
        delta_u=general.delta, delta_u_link_parameters=general.delta_link,
        delta_u_direct_check=general.identity, delta_u_at_t=instant.delta,
        u_fbl_at_t=instant.u_fbl, u_glb_at_t=instant.u_glb, qd=instant.qd, dqd=instant.dqd,
        ddqd=instant.ddqd, e=instant.e, de=instant.de, M_at_t=instant.M, c_at_t=instant.c,
        g_at_t=instant.g, larger=larger,
        conditions=[sp.StrictGreaterThan(c, 0) for c in instant.conditions])
    model = instant.model
    if model.friction is not None:   # the joint friction, compensated by FBL and GLB alike
        results["friction"] = model.friction
    if model.symbols:
        results["coefficients"] = {str(a): d for a, d in zip(model.symbols, model.definitions,
                                                             strict=True)}
        if coefficient_values:
            results["coefficient_values"] = {str(a): v for a, v in coefficient_values.items()}
    numeric = instant.numeric
    if numeric is not None:
        results.update(u_fbl=numeric.u_fbl, u_glb=numeric.u_glb, delta_u_value=numeric.delta)
    else:
        results.update(u_fbl=instant.u_fbl, u_glb=instant.u_glb, delta_u_value=instant.delta)
    if flips is not None:
        results["break_even"] = flips
    return results


def _summary(larger: Sequence[str], references: Sequence[Reference]) -> str:
    agree = sum(ref.agrees for ref in references)
    return ("larger torque at t*: " + ", ".join(f"joint {i + 1} {w}"
                                                for i, w in enumerate(larger))
            + (f"; references {agree}/{len(references)} agree" if references else ""))
