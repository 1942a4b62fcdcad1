"""The ``dynamics`` kind: M, c, S, g, energies and dynamic coefficients of any robot.

:func:`solve` derives the model, groups its dynamic coefficients, evaluates it where
``[evaluate]`` asks, records the results and compares the stated answers. The equations
are those of ``docs/conventions.md``; the spec keys are in ``docs/spec-format.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from armkit.errors import ModelError, SpecError
from armkit.kinds import SolveContext
from armkit.kinds.dynamics.inputs import DynamicsInputs
from armkit.kinds.dynamics.numeric import solve_numeric
from armkit.kinds.dynamics.references import compare_references, reference_findings
from armkit.kinds.dynamics.steps import dynamics_steps
from armkit.model import Robot
from armkit.model.coefficients import (
    CoefficientsUnavailable,
    DynamicCoefficients,
    dynamic_coefficients,
)
from armkit.model.equations import EquationsOfMotion, SkewCheck
from armkit.model.series import ClosedFormTooLarge
from armkit.numeric.cache import cached_dynamics
from armkit.numeric.evaluate import numeric_function
from armkit.numeric.recursive import RecursiveDynamics
from armkit.results import ProblemResult, Reference

NAME = "dynamics"


@dataclass(frozen=True)
class Grouping:
    """The dynamic coefficients of the model, or why there are none."""

    coefficients: DynamicCoefficients | None
    reason: str = ""


@dataclass(frozen=True)
class Evaluation:
    """The model in numbers at the ``[evaluate]`` state.

    Attributes
    ----------
    q : ndarray, shape (n,)
    M : ndarray, shape (n, n)
    c, g, u : ndarray, shape (n,)
        ``u = M ddq + c + g + friction`` (``dq`` and ``ddq`` are zero unless given).
    friction : ndarray, shape (n,), optional
        Joint friction of the drive train (``None`` without one).
    J : ndarray, shape (6, n), optional
        The tip's geometric Jacobian (linear over angular velocity, base frame) of a
        numeric spatial chain.
    """

    q: np.ndarray
    M: np.ndarray
    c: np.ndarray
    g: np.ndarray
    u: np.ndarray
    friction: np.ndarray | None = None
    J: np.ndarray | None = None


def solve(inputs: DynamicsInputs, context: SolveContext) -> ProblemResult:
    """Derive the model and evaluate it where ``[evaluate]`` asks."""
    spec, robot = inputs.spec, inputs.robot
    try:
        eom = cached_dynamics(robot)
    except ClosedFormTooLarge as exc:
        return solve_numeric(inputs, context, str(exc))
    check = eom.skew_check
    grouping = group_coefficients(eom)
    evaluation = evaluate(inputs, eom)
    results = record(robot, eom, check, grouping, evaluation)
    references = compare_references(inputs.references, results)
    findings = (*robot.notes, *drive_findings(eom), *model_findings(check, grouping),
                *evaluation_findings(evaluation),
                *reference_findings(references))
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         results=results, findings=list(findings),
                         references=list(references),
                         steps=list(dynamics_steps(robot, eom, grouping.coefficients)),
                         statement=spec.statement,
                         summary=summary(robot.n, check, grouping, references))


def group_coefficients(eom: EquationsOfMotion) -> Grouping:
    """Group the dynamic coefficients of ``eom`` (none for a purely numeric model)."""
    try:
        return Grouping(dynamic_coefficients(eom))
    except CoefficientsUnavailable as exc:
        return Grouping(None, str(exc))


def evaluate(inputs: DynamicsInputs, eom: EquationsOfMotion) -> Evaluation | None:
    """Evaluate ``M``, ``c``, ``g`` and ``u`` at the ``[evaluate]`` state (``None``: not asked).

    Raises
    ------
    SpecError
        Located at ``[evaluate]`` when a parameter the model needs has no value (``read``
        finds this already; kept for models that only simplify to fewer parameters).
    """
    state, robot = inputs.state, inputs.robot
    if not state:
        return None
    q = state["q"]
    dq = state.get("dq", np.zeros(robot.n))
    ddq = state.get("ddq", np.zeros(robot.n))
    if eom.series is not None:  # numeric chains: the Fourier sums, exactly, no compiling
        M, c, g, u = eom.series.evaluate(q, dq, ddq)  # the links alone
        friction = _friction(inputs, eom, dq)
        if eom.rotor_inertia is not None:  # the drive train: M + B_m, friction in u
            B = np.asarray(sp.Matrix(eom.rotor_inertia).subs(dict(robot.params)), dtype=float)
            M, u = M + B, u + B @ ddq
        if friction is not None:
            u = u + friction
        return Evaluation(q, M, c, g, u, friction, J=RecursiveDynamics.of(robot).jacobian(q))
    try:
        M = numeric_function(eom.M, [robot.q], params=robot.params, what="M(q)")(q)
        c = numeric_function(eom.c, [robot.q, robot.dq], params=robot.params,
                             what="c(q, dq)")(q, dq)[:, 0]
        g = numeric_function(eom.g, [robot.q], params=robot.params, what="g(q)")(q)[:, 0]
        friction = _friction(inputs, eom, dq)
    except (ModelError, SpecError) as exc:
        message = exc.message if isinstance(exc, SpecError) else str(exc)
        raise inputs.spec.error(("evaluate",), message) from None
    u = M @ ddq + c + g + (friction if friction is not None else 0.0)
    return Evaluation(q, M, c, g, u, friction)


def _friction(inputs: DynamicsInputs, eom: EquationsOfMotion, dq: np.ndarray
              ) -> np.ndarray | None:
    """Return the drive train's joint friction at ``dq`` (``None`` without one)."""
    if eom.friction is None:
        return None
    robot = inputs.robot
    try:
        return np.asarray(numeric_function(eom.friction, [robot.dq], params=robot.params,
                                           what="friction(dq)")(dq)[:, 0], dtype=float)
    except (ModelError, SpecError) as exc:
        message = exc.message if isinstance(exc, SpecError) else str(exc)
        raise inputs.spec.error(("evaluate",), message) from None


def record(robot: Robot, eom: EquationsOfMotion, check: SkewCheck, grouping: Grouping,
           evaluation: Evaluation | None) -> dict[str, Any]:
    """Return the results table: the model, its coefficients and its values."""
    results: dict[str, Any] = dict(
        M=eom.M, c=eom.c, g=eom.g, S=eom.S, skew_check=check.passed,
        kinetic_energy=eom.kinetic, potential_energy=eom.potential)
    if eom.friction is not None:
        results["friction"] = eom.friction
    if eom.rotor_inertia is not None:
        results["rotor_inertia"] = eom.rotor_inertia
    coefficients = grouping.coefficients
    if coefficients is not None:
        results["coefficients"] = {str(a): d for a, d in coefficients.as_dict().items()}
        results.update(M_in_coefficients=coefficients.M, c_in_coefficients=coefficients.c,
                       g_in_coefficients=coefficients.g, regressor=coefficients.regressor)
        values = coefficients.values(robot.params)
        if values:
            results["coefficient_values"] = {str(k): v for k, v in values.items()}
    if evaluation is not None:
        results.update(M_value=evaluation.M, c_value=evaluation.c, g_value=evaluation.g,
                       u_value=evaluation.u)
        if evaluation.friction is not None:
            results["friction_value"] = evaluation.friction
        if evaluation.J is not None:
            results["J_value"] = evaluation.J
    return results


def model_findings(check: SkewCheck, grouping: Grouping) -> tuple[str, ...]:
    """State the skew-symmetry check, and why the coefficients are not grouped (if so)."""
    skew = (f"Ṁ − 2S is {'skew-symmetric' if check.passed else 'NOT skew-symmetric'} "
            f"({check.method} check).")
    if grouping.coefficients is None:
        return skew, f"Dynamic coefficients not grouped: {grouping.reason}."
    return (skew,)


def drive_findings(eom: EquationsOfMotion) -> tuple[str, ...]:
    """State what the drive train adds to the links' model (nothing without one)."""
    found = []
    if eom.rotor_inertia is not None:
        found.append("M includes the reflected rotor inertias B_m = diag(k_r² I_m) (rotor "
                     "gyroscopic coupling neglected, as the Robotics Toolbox's Jm·G²).")
    if eom.friction is not None:
        found.append("u includes the joint friction F_v dq + F_s sgn(dq) (Coulomb zero at "
                     "dq = 0, no stiction); results 'friction' and 'friction_value'.")
    return tuple(found)


def evaluation_findings(evaluation: Evaluation | None) -> tuple[str, ...]:
    """State the eigenvalues of ``M`` at the evaluated configuration."""
    if evaluation is None:
        return ()
    eig = np.linalg.eigvalsh(evaluation.M)
    return (f"At q = {np.round(evaluation.q, 4).tolist()}: eigenvalues of M are "
            f"{np.round(eig, 5).tolist()} (positive definite: {bool(eig.min() > 0)}).",)


def summary(n: int, check: SkewCheck, grouping: Grouping,
            references: tuple[Reference, ...]) -> str:
    """``"n = 2, 5 dynamic coefficients, skew check ok, references 9/9 agree"``."""
    coefficients = grouping.coefficients
    count = len(coefficients.symbols) if coefficients is not None else 0
    text = (f"n = {n}, {count} dynamic coefficients, skew check "
            f"{'ok' if check.passed else 'FAILED'}")
    if references:
        agree = sum(ref.agrees for ref in references)
        text += f", references {agree}/{len(references)} agree"
    return text

