"""The ``identification`` kind: estimate the dynamic coefficients from simulated torques.

:func:`solve` computes (:func:`armkit.kinds.identification.compute.identify`), records the
results, and presents the derivation and the figures. Keys: ``docs/spec-format.md``;
method and results: ``docs/identification.md``.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from armkit.errors import MissingValueError, ModelError
from armkit.kinds import SolveContext
from armkit.kinds.identification.compute import Identification, identify
from armkit.kinds.identification.figures import identification_figures
from armkit.kinds.identification.inputs import NAME, IdentificationInputs
from armkit.kinds.identification.references import compare_references
from armkit.kinds.identification.steps import identification_steps
from armkit.model.coefficients import CoefficientsUnavailable
from armkit.results import ProblemResult, Reference

QUICK_RUNS = 50
"""Noise draws of the coverage check under ``--quick``."""


def _quick(inputs: IdentificationInputs) -> IdentificationInputs:
    """Fewer optimizer starts and iterations, fewer coverage draws (``--quick``)."""
    excitation = inputs.excitation
    fourier = excitation.fourier
    if fourier is not None:
        fourier = replace(fourier, starts=1, iterations=min(fourier.iterations, 15))
    return replace(inputs, excitation=replace(excitation, fourier=fourier),
                   noise=replace(inputs.noise, runs=min(inputs.noise.runs, QUICK_RUNS)))


def solve(inputs: IdentificationInputs, context: SolveContext) -> ProblemResult:
    """Identify the base parameters of the robot of ``inputs``."""
    spec = inputs.spec
    if context.quick:
        inputs = _quick(inputs)
    try:
        result = identify(inputs)
    except CoefficientsUnavailable as exc:
        raise spec.error(("robot",), f"no dynamic coefficients to identify: {exc}") from None
    except (MissingValueError, ModelError) as exc:
        raise spec.error(("params",), str(exc)) from None
    results = record(inputs, result)
    references = compare_references(inputs, results["coefficients"],
                                    result.model.identified.rank)
    findings = (*model_findings(result), *estimate_findings(inputs, result),
                *(("Agrees: " if r.agrees else "Disagrees: ") + r.detail for r in references))
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         results=results, findings=list(findings), references=list(references),
                         steps=list(identification_steps(inputs, result)),
                         figures=identification_figures(result, context),
                         statement=spec.statement, summary=summary(result, references))


def _rms(error: np.ndarray) -> list[float]:
    """RMS per joint of an error history, shape (N, n) [N m or N]."""
    return np.sqrt(np.mean(error**2, axis=0)).tolist()


def _by_name(names, values) -> dict[str, Any]:
    return {str(k): v for k, v in zip(names, values, strict=True)}


def record(inputs: IdentificationInputs, result: Identification) -> dict[str, Any]:
    """Return the results table (``docs/identification.md`` lists every name)."""
    model, estimate = result.model, result.estimate
    base, columns, identified = model.base, model.columns, model.identified
    names = identified.symbols
    truth = model.beta_true
    error = np.abs(estimate.values - truth)
    relative = np.where(truth != 0, error / np.where(truth != 0, np.abs(truth), 1.0), error)
    v = result.validation
    results: dict[str, Any] = dict(
        coefficients=_by_name(columns.symbols, columns.definitions),
        coefficient_values=_by_name(columns.symbols, model.theta_true.tolist()),
        base_parameters=_by_name(base.symbols, base.combinations),
        base_definitions=_by_name(base.symbols, base.definitions),
        base_method=base.method, column_rank=base.rank,
        known_parameters=[str(s) for s in identified.known],
        kinematic_relations={str(b): e for b, e in identified.relations()},
        kinematic_method=identified.method, identified=[str(s) for s in names],
        rank=identified.rank, parameter_count=columns.count,
        regressor_rank=estimate.rank, full_regressor_rank=result.full_rank,
        regressor_condition=estimate.condition,
        coefficients_true=_by_name(names, truth.tolist()),
        coefficients_estimated=_by_name(names, estimate.values.tolist()),
        standard_deviation=_by_name(names, estimate.std.tolist()),
        confidence_interval=_by_name(names, estimate.interval.tolist()),
        within_interval=_by_name(names, [bool(lo <= b <= hi) for b, (lo, hi) in
                                         zip(truth, estimate.interval, strict=True)]),
        relative_error=_by_name(names, relative.tolist()),
        relative_error_norm=float(np.linalg.norm(estimate.values - truth)
                                  / max(np.linalg.norm(truth), 1e-300)),
        residual_rms=estimate.residual_rms.tolist(),
        samples=int(result.excitation.samples.t.size),
        validation_rms=_rms(result.predicted - v.tau),
        validation_rms_exact=_rms(result.predicted - v.tau_true),
        limits_respected=not result.violations)
    if np.isfinite(estimate.chi2_ratio):
        results["chi2_ratio"] = estimate.chi2_ratio
    if result.covered is not None:
        results["coverage"] = _by_name(names, result.covered.mean(axis=0).tolist())
        results["coverage_runs"] = int(result.covered.shape[0])
    if result.fourier is not None:
        results["fourier"] = {"base_frequency": result.fourier.base_frequency,
                              "offset": result.fourier.offset.tolist(),
                              "sine": result.fourier.sine.tolist(),
                              "cosine": result.fourier.cosine.tolist()}
    return results


def model_findings(result: Identification) -> tuple[str, ...]:
    """State the base parameters and their numeric confirmation."""
    base, identified = result.model.base, result.model.identified
    p, r = base.columns.count, base.rank
    how = "symbolically" if base.method == "symbolic" else "numerically"
    agree = result.full_rank == r
    findings = [f"{p} dynamic coefficients; their regressor columns span {r} independent "
                f"functions of the motion (found {how}); the stacked regressor of all {p} "
                f"columns along the excitation has numeric rank {result.full_rank} (QR with "
                f"column pivoting): {'agrees' if agree else 'DISAGREES'}."]
    if identified.dropped:
        relations = "; ".join(f"{b} = {e}" for b, e in identified.relations())
        findings.append(f"With the kinematic parameters known "
                        f"({', '.join(map(str, identified.known)) or 'none'}), "
                        f"{len(identified.dropped)} of them "
                        f"{'is a multiple' if len(identified.dropped) == 1 else 'are multiples'}"
                        f" of others ({relations}): {identified.rank} parameters are "
                        "identifiable.")
    else:
        findings.append(f"All {r} base parameters are identifiable with the kinematic "
                        f"parameters known ({', '.join(map(str, identified.known)) or 'none'}).")
    if result.estimate.rank < identified.rank:
        findings.append(f"The excitation does not excite every base parameter: W has rank "
                        f"{result.estimate.rank} < {identified.rank}; the estimate is not "
                        "unique.")
    findings.append(f"Condition number of the stacked base regressor W: "
                    f"{result.estimate.condition:.4g}.")
    if result.violations:
        findings.append("The excitation leaves the joint limits: "
                        + "; ".join(result.violations) + ".")
    return tuple(findings)


def estimate_findings(inputs: IdentificationInputs, result: Identification
                      ) -> tuple[str, ...]:
    """State how close the estimate is, whether its intervals hold, how it predicts."""
    estimate, truth = result.estimate, result.model.beta_true
    rel = float(np.linalg.norm(estimate.values - truth) / max(np.linalg.norm(truth), 1e-300))
    found = [f"Estimate vs truth: relative error ‖β̂ − β‖/‖β‖ = {rel:.3g} (SI units)."]
    if np.any(inputs.noise.torque_std > 0):
        inside = sum(lo <= b <= hi for b, (lo, hi) in zip(truth, estimate.interval,
                                                          strict=True))
        found.append(f"{inside} of {len(truth)} true values lie in their "
                     f"{estimate.level:.0%} confidence intervals; weighted residual χ²/dof = "
                     f"{estimate.chi2_ratio:.3f} (1 when the noise is as stated).")
    if result.covered is not None:
        found.append(f"Over {result.covered.shape[0]} seeded noise draws on the same "
                     f"excitation the intervals contain the truth in "
                     f"{result.covered.mean():.1%} of the cases (nominal "
                     f"{estimate.level:.0%}).")
    v = result.validation
    rms = np.sqrt(np.mean((result.predicted - v.tau) ** 2, axis=0))
    exact = np.sqrt(np.mean((result.predicted - v.tau_true) ** 2, axis=0))
    found.append(f"Validation motion: RMS torque prediction error {np.round(rms, 5).tolist()} "
                 f"N m against the measured torques, {np.round(exact, 5).tolist()} N m "
                 "against the exact ones.")
    return tuple(found)


def summary(result: Identification, references: tuple[Reference, ...]) -> str:
    """``"5 base parameters, cond 2.68, error 0.3 %, references 6/6 agree"``."""
    estimate, truth = result.estimate, result.model.beta_true
    rel = float(np.linalg.norm(estimate.values - truth) / max(np.linalg.norm(truth), 1e-300))
    text = (f"{result.model.identified.rank} base parameters, cond {estimate.condition:.3g}, "
            f"error {100 * rel:.2g} %")
    if references:
        text += f", references {sum(r.agrees for r in references)}/{len(references)} agree"
    return text
