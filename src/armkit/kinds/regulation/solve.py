r"""The ``regulation`` kind: PD laws to a constant goal, their equilibria and stability.

Compute (every equilibrium with a certificate, the gain bound, Lyapunov, simulations),
record, present. See ``docs/regulation.md``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from armkit.control.regulation import LAW_LABELS
from armkit.errors import MissingValueError, ModelError
from armkit.kinds.animations import arm_animation
from armkit.kinds.base import SolveContext
from armkit.kinds.regulation import analysis as an
from armkit.kinds.regulation import steps as st
from armkit.kinds.regulation.figures import draw
from armkit.kinds.regulation.inputs import NAME, RegulationInputs, model_error
from armkit.kinds.regulation.references import compare_all
from armkit.results import Animation, ProblemResult
from armkit.sim.regulation import Runs


def solve(inputs: RegulationInputs, context: SolveContext) -> ProblemResult:
    """Solve one ``regulation`` spec."""
    try:
        reg = an.build_regulation(inputs)
    except ModelError as exc:
        raise model_error(exc, inputs.spec) from None
    # compute
    box = an.search_box(reg, inputs)
    certificate = an.find_equilibria(reg, box)
    numeric = reg.numeric()
    equilibria = an.classify(numeric, certificate.roots)
    bound = an.gain_bound(reg, box)
    condition = an.gain_condition(reg, bound)
    symbolic = an.symbolic_equilibria(reg)
    centre = next((k for k, e in enumerate(equilibria) if e.stable), None)
    V = reg.lyapunov(None if centre is None else equilibria[centre].q.tolist())
    V_dot, check = reg.lyapunov_derivative()
    runs = an.confirm(inputs, reg, numeric, equilibria, context.quick)
    # record
    results = _results(inputs, certificate, equilibria, condition, symbolic, V, V_dot, check,
                       runs, box, centre)
    references = compare_all(inputs.stated, results)
    findings = [*_findings(inputs, certificate, equilibria, condition, check, runs),
                *(("Agrees: " if r.agrees else "Disagrees: ") + r.detail for r in references)]
    # present
    steps = [*st.law_steps(reg, inputs.scale.exact), st.box_step(box),
             st.equilibria_step(certificate, equilibria),
             *st.lyapunov_steps(reg, V, V_dot, check, centre), st.gain_step(bound, condition),
             st.simulation_step(runs.reached, runs.confirmed, runs.runs.t[-1],
                                inputs.simulate.q0)]
    figures = draw(reg, equilibria, runs, context.figures_dir, context.problem_id)
    spec = inputs.spec
    summary = (f"{LAW_LABELS[inputs.law]}: {len(equilibria)} equilibri"
               f"{'um' if len(equilibria) == 1 else 'a'} "
               f"({sum(e.stable for e in equilibria)} stable), certificate "
               f"{'complete' if certificate.complete else 'INCOMPLETE'}, "
               f"{sum(runs.confirmed)}/{len(runs.confirmed)} confirmed in simulation")
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         statement=spec.statement, results=results, findings=findings,
                         references=references, steps=steps, figures=figures,
                         summary=summary + _agreement(references),
                         animations=_animations(inputs, runs.runs))


def _animations(inputs: RegulationInputs, runs: Runs) -> tuple[Animation, ...]:
    """Return the arm from q0 and from near each equilibrium (one animation, every run)."""
    labels = ["from q0" if k == len(runs.q) - 1 else f"near equilibrium {k + 1}"
              for k in range(len(runs.q))]
    try:
        return (arm_animation(inputs.robot, "regulation", runs.t,
                              dict(zip(labels, runs.q, strict=True))),)
    except MissingValueError:
        return ()


def _agreement(references) -> str:
    if not references:
        return ""
    return f"; references {sum(r.agrees for r in references)}/{len(references)} agree"


def _results(inputs, certificate, equilibria, condition, symbolic, V, V_dot, check, runs,
             box, centre) -> dict[str, Any]:
    q0_reached = runs.reached[-1]
    results: dict[str, Any] = {
        "law": inputs.law,
        "model_exact": inputs.scale.exact,
        "equilibria": [e.q.tolist() for e in equilibria],
        "equilibria_stable": [e.stable for e in equilibria],
        "equilibria_residual": [e.residual for e in equilibria],
        "stiffness_eigenvalues": [e.stiffness_eigenvalues.tolist() for e in equilibria],
        "steady_state_error": [e.error.tolist() for e in equilibria],
        "certificate": {"method": certificate.method, "complete": certificate.complete,
                        "boxes_examined": certificate.examined,
                        "undecided_boxes": len(certificate.undecided),
                        "box_lower": box.lower.tolist(), "box_upper": box.upper.tolist(),
                        "box_reason": box.reason},
        "gain_condition": condition,
        "lyapunov": {"V": V, "dV": V_dot, "dV_plus_damping": check,
                     "centred_at": None if centre is None else centre + 1},
        "converged": bool(all(runs.confirmed) and q0_reached is not None),
        "simulations": {"confirmed": runs.confirmed, "reached": runs.reached,
                        "at_rest_acceleration": runs.at_rest_acceleration,
                        "final_distance": runs.final_distance,
                        "starts": runs.starts.tolist(), "T": float(runs.runs.t[-1])},
    }
    if q0_reached is not None:
        results["steady_state_error_from_q0"] = equilibria[q0_reached].error.tolist()
    if symbolic.solutions is not None:
        results["equilibria_symbolic"] = [sp.Matrix([s.get(q, q) for q in inputs.robot.q])
                                          for s in symbolic.solutions]
    else:
        results["equilibria_symbolic"] = symbolic.note
    return results


def _findings(inputs, certificate, equilibria, condition, check, runs) -> list[str]:
    found = [f"{len(equilibria)} equilibri{'um' if len(equilibria) == 1 else 'a'} in the "
             "searched box, certified by the Krawczyk test"
             + ("" if certificate.complete else
                f" (INCOMPLETE: {len(certificate.undecided)} boxes undecided)"),
             f"largest equilibrium-equation residual "
             f"{max((e.residual for e in equilibria), default=0.0):.2e} N m"]
    found.append(f"gain condition λmin(Kp) = {condition['Kp_min']:.6g} vs α = "
                 f"{condition['alpha']:.6g}: {condition['verdict']}")
    if condition["verdict"] == "holds" and len(equilibria) != 1:
        found.append("INCONSISTENT: the gain condition holds but the equilibria are not one")
    found.append("V̇ = −q̇ᵀ K_D q̇ verified symbolically" if check == 0 else
                 f"V̇ + q̇ᵀ K_D q̇ did not expand to 0: {check}")
    for k, ok in enumerate(runs.confirmed, start=1):
        found.append(f"equilibrium {k} {'confirmed' if ok else 'NOT confirmed'} in simulation "
                     f"(at rest |q̈| = {runs.at_rest_acceleration[k - 1]:.1e} rad/s²)")
    last = runs.reached[-1]
    found.append(f"from q0 = {np.round(inputs.simulate.q0, 4).tolist()} the robot "
                 + (f"settles at equilibrium {last + 1}, steady-state error "
                    f"{np.round(equilibria[last].error, 6).tolist()} rad" if last is not None
                    else "does not settle within the simulated time"))
    return found
