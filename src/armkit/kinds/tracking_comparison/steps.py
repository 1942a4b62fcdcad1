r"""The derivation steps of the ``tracking-comparison`` kind, as a solution sheet shows them.

The two laws, Δu in general form, the reference and the state at t*, the model, its terms
and the torques at t*, and the per-joint conditions (``docs/tracking-control.md``).
"""

from __future__ import annotations

from typing import Any, Mapping

import sympy as sp

from armkit.control.tracking import FeedbackLinearization, PadenPanja, display_form
from armkit.control.trajectory import JointTrajectory
from armkit.kinds.tracking_comparison.analysis import Instant
from armkit.model.anthropometry import SOURCE, HumanArm
from armkit.results import Step
from armkit.symbolic.latex import latex


def _fmt(values: Any) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in values) + ")"


def derivation_steps(trajectory: JointTrajectory, delta_general: sp.MatrixBase, inst: Instant,
                     values: Mapping[sp.Symbol, float], arm: HumanArm | None) -> list[Step]:
    """Return the derivation steps of the comparison."""
    return [*_law_steps(delta_general), *_reference_steps(trajectory, inst),
            _model_step(inst, values, arm), *_torque_steps(inst)]


def _law_steps(delta_general: sp.MatrixBase) -> list[Step]:
    return [Step("The two control laws", "Feedback linearization (computed torque) and the "
                 "Lyapunov-based law with global asymptotic convergence (Paden–Panja), with "
                 r"$e = q_d - q$, $\dot e = \dot q_d - \dot q$ and the same PD gains; $S$ is "
                 r"the Christoffel factorization ($\dot M - 2S$ skew-symmetric):",
                 (FeedbackLinearization.formula, PadenPanja.formula)),
            Step("Torque difference in general form",
                 r"Since $c(q, \dot q) = S(q, \dot q)\dot q$ with the same $S$, "
                 r"$S\dot q - S\dot q_d = -S\dot e$ and the difference is:",
                 (r"\Delta u = u_{FBL} - u_{GLB} = (M(q) - I)(K_D \dot e + K_P e) + "
                  r"S(q, \dot q)(\dot q - \dot q_d)",
                  rf"\Delta u = {latex(display_form(delta_general))}"))]


def _reference_steps(trajectory: JointTrajectory, inst: Instant) -> list[Step]:
    return [Step("Desired trajectory and its derivatives", "",
                 (rf"q_d(t) = {latex(trajectory.qd)}", rf"\dot q_d(t) = {latex(trajectory.dqd)}",
                  rf"\ddot q_d(t) = {latex(trajectory.ddqd)}")),
            Step(f"State and errors at t = {latex(inst.t)}", "",
                 (rf"q_d = {latex(inst.qd)},\ \dot q_d = {latex(inst.dqd)},\ "
                  rf"\ddot q_d = {latex(inst.ddqd)}",
                  rf"q = {latex(inst.q)},\ \dot q = {latex(inst.dq)}",
                  rf"e = {latex(inst.e)},\ \dot e = {latex(inst.de)}"))]


def _model_step(inst: Instant, values: Mapping[sp.Symbol, float],
                arm: HumanArm | None) -> Step:
    model = inst.model
    if not model.symbols and not sp.Matrix(model.M).free_symbols:  # the numeric route
        return Step("Dynamic model", "The model is numeric (every link given by numbers): "
                    "M, c, g and S are evaluated at t* from the compiled dynamics (rotors "
                    "and joint friction included), in the next step.")
    equations = [rf"M(q) = {latex(model.M)}", rf"c(q, \dot q) = {latex(model.c)}",
                 rf"g(q) = {latex(model.g)}"]
    if model.symbols:
        equations = [rf"{latex(a)} = {latex(d)}" + (rf" = {values[a]:.5g}" if a in values else "")
                     for a, d in zip(model.symbols, model.definitions, strict=True)] + equations
    text = "The model in its dynamic coefficients:" if model.symbols else "The model:"
    if arm is not None:
        text += (f" link values from the anthropometric table ({SOURCE}) for a body of "
                 f"{arm.body_mass:g} kg and {arm.height:g} m: upper arm m1 = "
                 f"{arm.upper_arm.mass:.3g} kg, l1 = {arm.upper_arm.length:.4g} m, d1 = "
                 f"{arm.upper_arm.com:.4g} m, I1 = {arm.upper_arm.inertia:.4g} kg m²; forearm "
                 f"and hand m2 = {arm.forearm_hand.mass:.3g} kg, d2 = "
                 f"{arm.forearm_hand.com:.4g} m, I2 = {arm.forearm_hand.inertia:.4g} kg m².")
    return Step("Dynamic model", text, tuple(equations))


def _torque_steps(inst: Instant) -> list[Step]:
    t_star = latex(inst.t)
    torques = [rf"\Delta u = {latex(inst.delta)}", rf"u_{{GLB}} = {latex(inst.u_glb)}",
               rf"u_{{FBL}} = u_{{GLB}} + \Delta u = {latex(inst.u_fbl)}"]
    if inst.numeric is not None:
        num = inst.numeric
        torques.append(rf"u_{{FBL}} = {_fmt(num.u_fbl)},\ u_{{GLB}} = {_fmt(num.u_glb)},\ "
                       rf"\Delta u = {_fmt(num.delta)}\ \mathrm{{N\,m}}")
    conditions = tuple(rf"|u_{{FBL,{i}}}| > |u_{{GLB,{i}}}| \iff \Delta u_{i}\,(u_{{FBL,{i}}} + "
                       rf"u_{{GLB,{i}}}) = {latex(c)} > 0"
                       for i, c in enumerate(inst.conditions, start=1))
    return [Step(f"Model terms at t = {t_star}", "",
                 (rf"M(q) = {latex(inst.M)}", rf"S(q, \dot q)\dot q_d = "
                  rf"{latex(sp.Matrix(inst.S) * inst.dqd)}",
                  rf"c(q, \dot q) = {latex(inst.c)}", rf"g(q) = {latex(inst.g)}")),
            Step(f"Torques at t = {t_star}", "", tuple(torques)),
            Step("Which law uses the larger torque", "Since $|a| > |b| \\iff (a - b)(a + b)"
                 " > 0$, the comparison needs no case analysis on signs:", conditions)]
