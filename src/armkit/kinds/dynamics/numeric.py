"""The ``dynamics`` kind in numbers only, for numeric chains whose closed form is too large.

A 7-DOF arm with offsets and full inertia tensors (the Panda) has tens of thousands of
trigonometric terms in M alone: no reader can use that closed form and deriving the
Christoffel symbols from it takes minutes. Such models are evaluated by the recursive
Newton–Euler algorithm (:mod:`armkit.numeric.recursive`, its NumPy routine: one state
does not pay for numba) at the ``[evaluate]`` state
(``q = dq = ddq = 0`` when none is given), in full double precision; the results keep the
names of the numeric results of the kind (``M_value``, ``c_value``, ``g_value``,
``u_value``, and ``J_value``, the tip's geometric Jacobian).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from armkit.kinds import SolveContext
from armkit.kinds.dynamics.inputs import DynamicsInputs
from armkit.kinds.dynamics.references import compare_references, reference_findings
from armkit.numeric.recursive import RecursiveDynamics
from armkit.results import ProblemResult, Step


def solve_numeric(inputs: DynamicsInputs, context: SolveContext, reason: str) -> ProblemResult:
    """Evaluate M, c, g and u by recursive Newton–Euler; ``reason`` says why (a finding)."""
    spec, robot = inputs.spec, inputs.robot
    n = robot.n
    state = inputs.state
    q = state.get("q", np.zeros(n))
    dq = state.get("dq", np.zeros(n))
    ddq = state.get("ddq", np.zeros(n))
    # one state: the NumPy routine takes milliseconds, where the compiled kernels would
    # cost importing numba and loading them (about 1 s; their first compile about 7 s)
    recursive = RecursiveDynamics.of(robot, backend="numpy")
    M = recursive.M(q)
    M = 0.5 * (M + M.T)
    c, g, u = recursive.c(q, dq), recursive.g(q), recursive.u(q, dq, ddq)
    drive, friction = robot.drive, None
    if drive is not None and drive.has_rotors:  # the drive train: M + B_m, friction in u
        B = np.asarray(sp.Matrix(drive.reflected_inertia).subs(dict(robot.params)), dtype=float)
        M, u = M + B, u + B @ ddq
    if drive is not None and drive.has_friction:
        F = sp.Matrix(drive.friction(robot.dq)).subs(dict(robot.params))
        friction = np.asarray(F.subs(dict(zip(robot.dq, dq, strict=True))),
                              dtype=float).reshape(-1)
        u = u + friction
    results: dict[str, Any] = dict(M_value=M, c_value=c, g_value=g, u_value=u,
                                   J_value=recursive.jacobian(q),
                                   evaluated_at={"q": q, "dq": dq, "ddq": ddq})
    if friction is not None:
        results["friction_value"] = friction
    numeric = [answer for answer in inputs.references if answer.kind == "numeric"]
    references = compare_references(numeric, results)
    eig = np.linalg.eigvalsh(M)
    where = "" if state else " (no [evaluate] given: the zero state)"
    findings = [*robot.notes, f"Closed form not derived: {reason}.",
                f"At q = {np.round(q, 4).tolist()}{where}: eigenvalues of M are "
                f"{np.round(eig, 5).tolist()} (positive definite: {bool(eig.min() > 0)}).",
                *reference_findings(references)]
    step = Step("Recursive Newton–Euler", "M, c, g and u in numbers: forward recursion of "
                "velocities and accelerations from the base (gravity as a base acceleration), "
                "backward recursion of forces and moments, each joint's force projected on "
                "its axis; column j of M is the joint force of a unit acceleration of joint j "
                "without velocity or gravity.", ())
    text = f"n = {n}, numbers only (closed form too large)"
    if references:
        text += f", references {sum(r.agrees for r in references)}/{len(references)} agree"
    return ProblemResult(id=context.problem_id, kind="dynamics", title=spec.title,
                         spec=spec.source, results=results, findings=findings,
                         references=list(references), steps=[step],
                         statement=spec.statement, summary=text)
