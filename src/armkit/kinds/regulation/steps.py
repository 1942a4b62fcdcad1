r"""The derivation of a ``regulation`` problem as a solution sheet writes it.

The law, the closed loop, the equilibrium equation, the a-priori box, the Lyapunov function
and its derivative, the gain condition, the equilibria found and their certificate.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import sympy as sp

from armkit.control.regulation import LAW_LABELS, Regulation
from armkit.kinds.regulation.analysis import Equilibrium, SearchBox
from armkit.numeric.roots import NormBound, RootCertificate
from armkit.results import Step
from armkit.symbolic.latex import latex

LAW_LATEX = {
    "pd": r"u = K_P (q_d - q) - K_D \dot q",
    "pd-gravity": r"u = K_P (q_d - q) - K_D \dot q + \hat g(q)",
    "pd-constant-gravity": r"u = K_P (q_d - q) - K_D \dot q + \hat g(q_d)",
}
EQUILIBRIUM_LATEX = {
    "pd": r"K_P (q_d - \bar q) = g(\bar q)",
    "pd-gravity": r"K_P (q_d - \bar q) = g(\bar q) - \hat g(\bar q)",
    "pd-constant-gravity": r"K_P (q_d - \bar q) = g(\bar q) - \hat g(q_d)",
}
POTENTIAL_LATEX = {
    "pd": r"W(q) = \tfrac12 e^T K_P e + U(q)",
    "pd-gravity": r"W(q) = \tfrac12 e^T K_P e + U(q) - \hat U(q)",
    "pd-constant-gravity": r"W(q) = \tfrac12 e^T K_P e + U(q) - \hat g(q_d)^T q",
}


def _vector(values: Sequence[float] | np.ndarray, digits: int = 6) -> str:
    return r"\begin{pmatrix}" + r"\\".join(f"{v:.{digits}g}" for v in values) + r"\end{pmatrix}"


def law_steps(reg: Regulation, exact: bool) -> list[Step]:
    """Return the law, the closed loop and the equilibrium equation of the robot."""
    n = len(reg.q)
    equations = [sp.Eq(lhs, rhs) for lhs, rhs in zip(sp.Matrix(reg.Kp) * reg.error,
                                     reg.gravity - reg.compensation, strict=True)]
    model = ("the controller's model is exact" if exact else
             "the controller's model of the link parameters is wrong ([model] scale)")
    return [
        Step(f"The law: {LAW_LABELS[reg.law]}",
             f"Regulation to the constant goal q_d with e = q_d − q; {model}.",
             (LAW_LATEX[reg.law], r"M(q)\ddot q + c(q,\dot q) + g(q) = u",
              r"K_P = " + latex(sp.Matrix(reg.Kp)) + r",\quad K_D = " + latex(sp.Matrix(reg.Kd))
              + r",\quad q_d = " + latex(sp.Matrix(reg.qd)))),
        Step("Equilibria of the closed loop",
             "At rest (q̇ = q̈ = 0, so c = 0 and the damping does nothing) the torque balances "
             f"gravity; for this robot ({n} equation{'s' if n > 1 else ''}):",
             (EQUILIBRIUM_LATEX[reg.law], *(latex(e) for e in equations))),
    ]


def box_step(box: SearchBox) -> Step:
    """Why the searched box holds every equilibrium."""
    equations: tuple[str, ...] = ()
    if box.gravity_bound is not None:
        equations = (r"\|q_d - \bar q\|_\infty \le \|K_P^{-1}\|_\infty \sup_q "
                     r"\|g(q) - \hat\gamma(q)\|_\infty, \quad \sup_q \|g - \hat\gamma\|_\infty "
                     rf"\le {box.gravity_bound:.6g}\ \mathrm{{N\,m}}",
                     r"q \in " + r"\times".join(f"[{lo:.4g}, {hi:.4g}]" for lo, hi in
                                                zip(box.lower, box.upper, strict=True)))
    return Step("Where the equilibria can be", f"Searched box: {box.reason}. The supremum is "
                "an interval-arithmetic bound over one period of the joint angles.", equations)


def lyapunov_steps(reg: Regulation, V: sp.Expr, V_dot: sp.Expr, check: sp.Expr,
                   centre: int | None) -> list[Step]:
    """Return the Lyapunov candidate, its derivative along the closed loop, and the check."""
    return [
        Step("Lyapunov function",
             "Kinetic energy plus the potential W whose gradient is the static part of the "
             "closed loop, shifted to vanish at the equilibrium"
             + (f" q̄⁽{centre + 1}⁾ (the first stable one)" if centre is not None else
                " (no stable one: the constant is left out)")
             + "; W has a strict minimum where ∇²W = K_P + ∂(g − γ̂)/∂q is positive definite.",
             (r"V(q,\dot q) = \tfrac12 \dot q^T M(q) \dot q + W(q) - W(\bar q)",
              POTENTIAL_LATEX[reg.law], r"V = " + latex(V))),
        Step("Its derivative along the closed loop",
             "With M q̈ = u − S q̇ − g and the skew symmetry of Ṁ − 2S the torque terms cancel; "
             "the symbolic difference below is what remains after expanding (0: the identity "
             "holds for this robot). LaSalle: the motion tends to the equilibria.",
             (r"\dot V = \dot q^T (u - S\dot q - g) + \tfrac12 \dot q^T \dot M \dot q + "
              r"\nabla W^T \dot q = -\dot q^T K_D \dot q",
              r"\dot V = " + latex(V_dot),
              r"\dot V + \dot q^T K_D \dot q = " + latex(check))),
    ]


def gain_step(bound: NormBound, condition: dict) -> Step:
    """Return the condition for a unique equilibrium and its value here."""
    kp_min = condition["Kp_min"]
    verdict = {"holds": r"> \alpha: \text{unique equilibrium}",
               "fails": r"\le \alpha: \text{uniqueness not guaranteed}",
               "undecided": r"\approx \alpha: \text{undecided}"}[condition["verdict"]]
    return Step("Gain condition for a unique equilibrium",
                "If λmin(K_P) exceeds α, ∇²W ≻ 0 everywhere: W is strictly convex, with a "
                "single stationary point, and the equilibrium is globally asymptotically "
                f"stable. α is bracketed by branch and bound ({bound.examined} boxes): the "
                "lower end is attained, the upper end proved.",
                (r"\alpha \ge \sup_q \left\| \frac{\partial (g - \hat\gamma)}{\partial q} "
                 r"\right\|_2, \quad " + rf"{bound.lower:.6g} \le \alpha \le {bound.upper:.6g}",
                 rf"\lambda_{{\min}}(K_P) = {kp_min:.6g} " + verdict))


def equilibria_step(certificate: RootCertificate, equilibria: list[Equilibrium]) -> Step:
    """Return the equilibria found, how they were certified and their stability."""
    text = (f"{certificate.method}; {certificate.examined} boxes examined, "
            + ("none left undecided: these are all the equilibria in the box." if
               certificate.complete else f"{len(certificate.undecided)} boxes left undecided."))
    rows = []
    for k, eq in enumerate(equilibria, start=1):
        kind = "stable" if eq.stable else "unstable"
        rows.append(rf"\bar q^{{({k})}} = {_vector(eq.q, 8)},\quad e = {_vector(eq.error)}"
                    rf",\quad \lambda(\nabla^2 W) = {_vector(eq.stiffness_eigenvalues, 4)}"
                    rf"\ \text{{({kind})}}")
    return Step("The equilibria", text, tuple(rows))


def simulation_step(reached: list[int | None], confirmed: list[bool], T: float,
                    q0: np.ndarray) -> Step:
    """Return what the simulations showed."""
    lines = []
    for k, ok in enumerate(confirmed, start=1):
        where = reached[k - 1]
        lines.append(f"from near equilibrium {k}: "
                     + (f"settles at equilibrium {where + 1}" if where is not None
                        else "does not settle") + (" (confirmed)" if ok else " (NOT confirmed)"))
    last = reached[-1]
    lines.append(f"from q0 = {np.round(q0, 4).tolist()}: "
                 + (f"settles at equilibrium {last + 1}" if last is not None
                    else "does not settle"))
    return Step(f"Simulation ({T:g} s, the true robot)", "; ".join(lines) + ".")


__all__ = ["box_step", "equilibria_step", "gain_step", "law_steps", "lyapunov_steps",
           "simulation_step"]
