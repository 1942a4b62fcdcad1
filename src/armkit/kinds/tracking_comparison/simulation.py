"""The ``[simulate]`` part of the ``tracking-comparison`` kind.

Every law tracks q_d(t) from an initial error with the true model and with perturbed
dynamic coefficients (:func:`armkit.sim.tracking.simulate_tracking`); the outcome is a
:class:`SimulationReport` of results, findings, a step with the summary table and figures.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.control.parametric import ControllerFamily, ParametricModel, controller_family
from armkit.control.tracking import make_law
from armkit.errors import MissingValueError, SimulationDivergedError
from armkit.kinds import SolveContext
from armkit.kinds.animations import arm_animation
from armkit.kinds.tracking_comparison.figures import tracking_figures
from armkit.kinds.tracking_comparison.inputs import SimulationSettings, TrackingInputs
from armkit.model.equations import EquationsOfMotion
from armkit.model.robot import Robot
from armkit.numeric.evaluate import NumericDynamics
from armkit.results import Animation, Figure, Step
from armkit.sim.tracking import TrackingCase, TrackingRun, perturbation_factors, simulate_tracking

QUICK_T = 1.0
"""Simulated time [s] with ``--quick`` (at most)."""
MAX_RECORDED = 1000
"""Recorded samples per run (at most)."""


@dataclass(frozen=True)
class SimulationReport:
    """What the simulation adds to the problem's result, in the order it is reported."""

    results: Mapping[str, Any]
    findings: tuple[str, ...]
    steps: tuple[Step, ...] = ()
    figures: tuple[Figure, ...] = ()
    animations: tuple[Animation, ...] = ()


@dataclass(frozen=True)
class _Setup:
    """The simulated time and step, the controllers' model and the cases."""

    T: float
    dt: float
    family: ControllerFamily
    factors: np.ndarray
    cases: tuple[TrackingCase, ...]
    findings: tuple[str, ...]


def run_simulation(inputs: TrackingInputs, context: SolveContext, eom: EquationsOfMotion,
                   plant: NumericDynamics, family: ControllerFamily | None = None
                   ) -> SimulationReport:
    """Simulate every law of ``[simulate]`` on ``plant`` (the compiled true model).

    ``family`` is the controllers' model (default: :func:`controller_family` of ``eom``).
    """
    if inputs.simulate is None:
        return SimulationReport({}, ())
    sim = inputs.simulate
    setup = _setup(inputs, sim, context, eom, family)
    steps = max(1, int(round(setup.T / setup.dt)))
    task = context.task(f"{context.problem_id}: tracking simulation", 100)
    try:
        runs = simulate_tracking(plant, setup.family.model, setup.cases, inputs.trajectory,
                                 sim.q0, sim.dq0, T=setup.T, dt=setup.dt,
                                 record_every=max(1, steps // MAX_RECORDED),
                                 sampled=sim.sampled, progress=task)
    except SimulationDivergedError as exc:  # refused before integrating: too stiff
        return SimulationReport({"simulation_skipped": str(exc)},
                                setup.findings + (f"Simulation not run: {exc}.",))
    finally:
        task.close()
    report = _report(runs, setup, sim.sampled, context)
    return dataclasses.replace(report, animations=_animations(eom.robot, runs))


def _animations(robot: Robot, runs: Sequence[TrackingRun]) -> tuple[Animation, ...]:
    """Return the arm under every law with the exact model, beside the desired motion."""
    exact = [run for run in runs if run.model == "true" and run.diverged_at is None]
    if not exact:
        return ()
    histories = {"desired": exact[0].q + exact[0].e, **{run.label: run.q for run in exact}}
    try:
        return (arm_animation(robot, "tracking with the exact model", exact[0].t, histories),)
    except MissingValueError:  # a length without a number: the arm cannot be drawn
        return ()


def _setup(inputs: TrackingInputs, sim: SimulationSettings, context: SolveContext,
           eom: EquationsOfMotion, family: ControllerFamily | None) -> _Setup:
    """Build the controllers' model, the perturbation and one case per law and model."""
    T, dt = sim.T, sim.dt
    if context.quick:
        T, dt = min(T, QUICK_T), max(dt, min(2 * dt, 0.005))
    if family is None:
        try:
            family = controller_family(eom)
        except MissingValueError as exc:
            raise inputs.spec.error(("simulate",), str(exc)) from None
    controller, findings = family.model, []
    if family.inputs == "link parameters":
        findings.append("Perturbations are applied to the link parameters (the dynamic "
                        "coefficients are not available for this model).")
    elif not controller.theta:
        findings.append("The model is numeric: the controllers' model has no parameter to "
                        "perturb, so every law runs with the exact model only ([simulate] "
                        "perturbation is not used).")
    try:
        factors = perturbation_factors(sim.perturbation, len(controller.theta))
    except ValueError as exc:  # its length is known only now, from the derivation
        raise inputs.spec.error(("simulate", "perturbation"), f"[simulate] perturbation: {exc} "
                                f"(one per {family.inputs}: "
                                f"{', '.join(map(str, controller.theta))})") from None
    models = [("true", controller.nominal)]
    if np.any(factors != 1.0):
        perturbed = controller.nominal * factors
        if _positive_definite(controller, perturbed, inputs.trajectory.sample(
                np.linspace(0, T, 50))[0]):
            models.append(("perturbed", perturbed))
        else:
            findings.append("The perturbed inertia matrix is not positive definite along "
                            "q_d(t); perturbed runs skipped.")
    gains, n = inputs.gains, inputs.robot.n
    options = {} if gains.Lambda is None else {"Lambda": sp.ImmutableMatrix(gains.Lambda)}
    laws = [make_law(key, gains.Kp, gains.Kd, n, **(options if key == "slotine-li" else {}))
            for key in sim.laws]
    cases = tuple(TrackingCase(law, name, values) for law in laws for name, values in models)
    return _Setup(T, dt, family, factors, cases, tuple(findings))


def _positive_definite(controller: ParametricModel, values: np.ndarray, q: np.ndarray) -> bool:
    M = controller.bind(values).M(q)
    return bool((np.linalg.eigvalsh(M).min(axis=-1) > 0).all())


def _report(runs: Sequence[TrackingRun], setup: _Setup, sampled: bool,
            context: SolveContext) -> SimulationReport:
    theta = setup.family.model.theta
    results: dict[str, Any] = {
        "simulation": {f"{run.law}.{run.model}": dict(run.summary) for run in runs},
        "simulation_settings": {
            "T": setup.T, "dt": setup.dt, "perturbed_parameters": setup.family.inputs,
            "control": "sampled" if sampled else "continuous",
            "perturbation_factors": {str(s): float(f)
                                     for s, f in zip(theta, setup.factors, strict=True)}}}
    findings = list(setup.findings) + _divergence_findings(runs, setup.dt, sampled)
    glb = [run for run in runs if run.law == "glb" and run.model == "true"]
    if glb:
        results["lyapunov_nonincreasing"], text = _lyapunov(glb[0])
        findings.append(text)
    findings += _perturbed_findings(runs)
    return SimulationReport(results, tuple(findings), (_step(runs, setup, sampled),),
                            tuple(tracking_figures(runs, context)))


def _divergence_findings(runs: Sequence[TrackingRun], dt: float, sampled: bool) -> list[str]:
    diverged = [run for run in runs if run.diverged_at is not None]
    if not diverged:
        return []
    how = (f" with the controller sampled every dt = {dt:g} s (zero-order hold)" if sampled
           else f" at dt = {dt:g} s")
    return [f"{len(diverged)} of {len(runs)} simulations diverged{how} (the state stopped "
            "being finite): " + ", ".join(f"{run.label} ({run.model}) by t = "
                                         f"{run.diverged_at:.3g} s" for run in diverged)
            + "; their errors and torques are counted up to that time only."]


def _perturbed_findings(runs: Sequence[TrackingRun]) -> list[str]:
    """State the smallest late tracking error with perturbed coefficients."""
    diverged = any(run.diverged_at is not None for run in runs)
    perturbed = [r for r in runs if r.model == "perturbed"]
    best = min((r for r in perturbed if r.diverged_at is None
                and np.isfinite(r.summary["error_max_second_half"])), default=None,
               key=lambda r: r.summary["error_max_second_half"])
    if best is not None:
        return [f"With perturbed coefficients the smallest late tracking error "
                f"is {best.label}'s ({best.summary['error_max_second_half']:.3g}"
                " rad over the second half"
                + ("" if not diverged else ", among the runs that did not diverge") + ")."]
    if perturbed:
        return ["With perturbed coefficients every simulation diverged: no law "
                "tracks q_d(t) with these gains and this step."]
    return []


def _step(runs: Sequence[TrackingRun], setup: _Setup, sampled: bool) -> Step:
    """Return the settings and the summary table of every run."""
    rows = ["| law | model | rms ‖e‖ [rad] | max ‖e‖ 2nd half | final ‖e‖ | max ‖u‖ [N m] "
            "| rms ‖u‖ [N m] |", "|---|---|---|---|---|---|---|"]
    for run in runs:
        s = run.summary
        flag = f" (diverged at t = {run.diverged_at:.3g} s)" if s["diverged"] else ""
        rows.append(f"| {run.label}{flag} | {run.model} | {_cell(s['error_rms'], '.4g')} | "
                    f"{_cell(s['error_max_second_half'], '.3g')} | "
                    f"{_cell(s['error_final'], '.3g')} | {_cell(s['torque_max'], '.4g')} | "
                    f"{_cell(s['torque_rms'], '.4g')} |")
    factors_text = ", ".join(f"{s} × {f:g}"
                             for s, f in zip(setup.family.model.theta, setup.factors, strict=True))
    sub = runs[0].summary.get("substeps", 1)
    split = (f" (split into {sub} RK4 substeps: the light arm with these gains makes the closed "
             "loop stiff)" if sub > 1 else "")
    control = ("controller sampled every dt, torque held (zero-order hold)" if sampled else
               "torque re-evaluated at every stage (continuous control)")
    return Step("Simulation", f"RK4, dt = {setup.dt:g} s{split} over {setup.T:g} s, {control}."
                " 'perturbed': the controllers' "
                f"{setup.family.inputs} are off ({factors_text}) while the plant keeps the "
                "true values.\n\n" + "\n".join(rows))


def _cell(value: float, fmt: str) -> str:
    """Format a table number, or "—" when it is not finite (a diverged run)."""
    return format(value, fmt) if np.isfinite(value) else "—"


def _lyapunov(run: TrackingRun) -> tuple[bool, str]:
    """Whether V of GLB with the exact model is non-increasing (up to a divergence)."""
    V = run.V[np.isfinite(run.V)] if run.diverged_at is not None else run.V
    rise = float(np.max(np.diff(V))) if V.size > 1 else 0.0
    ok = run.diverged_at is None and rise <= 1e-9 * max(1.0, float(V[0]))
    text = "V = ½ ėᵀMė + ½ eᵀK_P e"
    if run.diverged_at is not None:
        last = f"{V[-1]:.3g}" if V.size else "a non-finite value"
        return ok, (f"GLB with the exact model diverged by t = {run.diverged_at:.3g}"
                    f" s: {text} went from {run.V[0]:.4g} to {last} before the "
                    "state stopped being finite, so it is not non-increasing.")
    return ok, (f"GLB with the exact model: {text} goes from {V[0]:.4g} to "
                f"{V[-1]:.3g} and is "
                + ("non-increasing" if ok else f"NOT monotone (rise {rise:.2g})")
                + " along the simulation.")
