r"""The derivation of :math:`M_p` as a solution sheet shows it, one :class:`Step` each.

Kinetic energy per body, :math:`M(q)`, :math:`p(q)`, :math:`J(q)`, :math:`\det J`,
:math:`J^{-1}`, :math:`M_p`, isotropy, and the numbers at the evaluation point.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import sympy as sp

from armkit.analysis.cartesian.conditions import IsotropyConditions
from armkit.analysis.cartesian.inertia import CartesianInertia
from armkit.analysis.cartesian.numeric import CartesianInertiaValue, ForceResponse
from armkit.model.kinematics import point_jacobian
from armkit.model.robot import Robot
from armkit.results import Step
from armkit.symbolic.budgets import CARTESIAN_TIDY
from armkit.symbolic.latex import latex
from armkit.symbolic.tidy import tidy


def body_kinetic_energies(robot: Robot) -> tuple[sp.Expr, ...]:
    r"""Return the kinetic energy of each body (König's theorem).

    :math:`T_i = \tfrac12 m_i v_{c_i}^T v_{c_i} + \tfrac12 \omega_i^T R_i I_i R_i^T \omega_i`.

    Examples
    --------
    >>> from armkit.model import planar_chain, PlanarLink
    >>> body_kinetic_energies(planar_chain([PlanarLink("R", 1, 1, 2, 3)]))
    (5*dq1**2/2,)
    """
    dq = sp.Matrix(robot.dq)
    energies = []
    for body in robot.bodies:
        v = sp.Matrix(point_jacobian(robot, body.com)) * dq
        w = sp.Matrix(body.angular_jacobian) * dq
        R = sp.Matrix(body.rotation)
        rotational = (w.T * R * sp.Matrix(body.inertia) * R.T * w)[0, 0]
        T = sp.expand(sp.Rational(1, 2) * (body.mass * (v.T * v)[0, 0] + rotational))
        terms = sp.Poly(T, *robot.dq).terms() if T != 0 else []
        energies.append(sum((tidy(c, CARTESIAN_TIDY)
                             * sp.Mul(*[r**k for r, k in zip(robot.dq, powers, strict=True)])
                             for powers, c in terms), sp.Integer(0)))
    return tuple(energies)


def number_latex(value, digits: int = 4) -> str:
    """LaTeX of a number or an array with ``digits`` significant digits."""
    array = np.asarray(value, dtype=float)

    def one(x: float) -> str:
        text = f"{x:.{digits}g}"
        if "e" in text:
            mantissa, exponent = text.split("e")
            text = rf"{mantissa} \cdot 10^{{{int(exponent)}}}"
        return "0" if text in ("-0", "0") else text

    if array.ndim == 0:
        return one(float(array))
    if array.ndim == 1:
        array = array[:, None]
    rows = r" \\ ".join(" & ".join(one(x) for x in row) for row in array)
    return r"\begin{pmatrix}" + rows + r"\end{pmatrix}"


def _block(name: str, matrix: sp.MatrixBase) -> str:
    return f"{name} = {latex(sp.Matrix(matrix))}"


def symbolic_steps(ci: CartesianInertia, energies: Sequence[sp.Expr]) -> list[Step]:
    """Return the steps from the kinetic energies to the symbolic :math:`M_p(q)`."""
    robot = ci.robot
    steps = []
    lines = []
    dq = sp.Matrix(robot.dq)
    for i, (body, T) in enumerate(zip(robot.bodies, energies, strict=True), start=1):
        com = sp.Matrix(body.com[:2, 0] if robot.planar else body.com)
        lines.append(rf"p_{{c{i}}} = {latex(com)}")
        velocity = sp.Matrix(point_jacobian(robot, com)) * dq
        if sum(sp.count_ops(v) for v in velocity) <= 200:
            by_rate = velocity.applyfunc(lambda v: sum(
                (tidy(sp.expand(v).coeff(r), CARTESIAN_TIDY) * r for r in robot.dq),
                sp.Integer(0)))
            lines.append(rf"v_{{c{i}}} = \dot p_{{c{i}}} = {latex(by_rate)}")
        lines.append(rf"T_{{{i}}} = {latex(T)}")
    steps.append(Step("Kinetic energy of each body",
                      "From the COM position of each body, its velocity "
                      r"$v_{ci} = \partial p_{ci}/\partial q\,\dot q$ and its angular velocity "
                      r"(König's theorem): $T_i = \frac12 m_i v_{ci}^T v_{ci} + \frac12 "
                      r"\omega_i^T I_i \omega_i$.", tuple(lines)))
    steps.append(Step("Inertia matrix",
                      r"From $T = \sum_i T_i = \frac12 \dot q^T M(q) \dot q$:",
                      (_block("M(q)", ci.M),)))
    steps.append(Step("Task kinematics and Jacobian",
                      f"Task: tip {ci.task} ({ci.m} coordinates, {robot.n} joints).",
                      (_block("p(q)", ci.p), _block(r"J(q) = \frac{\partial p}{\partial q}",
                                                       ci.J))))
    if ci.square:
        steps.append(Step("Singularities and inverse Jacobian",
                          r"$J$ is square; away from the singularities ($\det J \ne 0$) it has "
                          "the inverse:",
                          (rf"\det J(q) = {latex(ci.detJ)}",
                           rf"J^{{-1}}(q) = {latex(sp.Matrix(ci.Jinv))}")))
        N = sp.Matrix(ci.numerator)
        elements = [rf"M_{{p,{i + 1}{j + 1}}} = \frac{{1}}{{{latex(ci.denominator)}}}"
                    rf"\left({latex(N[i, j])}\right)"
                    for i in range(N.rows) for j in range(i, N.cols)]
        steps.append(Step("Cartesian inertia matrix",
                          r"$M_p = J^{-T} M J^{-1} = \frac{1}{(\det J)^2} "
                          r"(\operatorname{adj} J)^T M \operatorname{adj} J$, with elements",
                          tuple(elements)))
    else:
        steps.append(Step("Singularities and mobility",
                          r"$J$ has more columns than rows (redundant): it is singular where "
                          r"$\det(J J^T) = 0$, and $M_p = (J M^{-1} J^T)^{-1}$.",
                          (rf"\det(J J^T) = {latex(ci.detJ)}",)))
        if ci.mobility is not None:
            steps.append(Step("Mobility", r"$M_p^{-1} = J M^{-1} J^T$:",
                              (_block(r"M_p^{-1}(q)", ci.mobility),)))
        if ci.Mp is not None:
            steps.append(Step("Cartesian inertia matrix",
                              r"$M_p = \det M \operatorname{adj} G / \det G$ with "
                              r"$G = J \operatorname{adj}(M) J^T$:",
                              (_block("M_p(q)", ci.Mp),)))
    return steps


def numeric_route_steps(ci: CartesianInertia) -> list[Step]:
    r"""Return the steps of the numeric route: the task, the decoupled :math:`\det J`, the plan."""
    robot = ci.robot
    task = ("the geometric Jacobian, linear then angular velocity of the tip in the base "
            "frame" if ci.task == "pose" else "the tip position")
    steps = [Step("Task Jacobian", f"Task: {task} ({ci.m} coordinates, {robot.n} joints).",
                  (_block(r"J(q)", ci.J),) if sum(sp.count_ops(e) for e in ci.J) <= 600
                  else ())]
    found = ci.decoupling
    if found is not None:
        eqs = [rf"\det J_{{11}} = \det \frac{{\partial p_W}}{{\partial(q_1, q_2, q_3)}} = "
               rf"{latex(found.det_arm)}",
               rf"\det J_{{22}} = \det (z_3\; z_4\; z_5) = {latex(found.det_wrist)}"]
        eqs += [rf"{latex(f.expr)} = 0 \quad \text{{({f.role})}}" for f in found.factors]
        steps.append(Step("Singularities by decoupling at the wrist centre",
                          "The last three joint axes meet in the wrist centre p_W, so at p_W "
                          "the Jacobian is block triangular and "
                          r"$\det J = \det J_{11} \det J_{22}$ (moving the reference point "
                          "does not change the determinant); each factor is a singularity:",
                          tuple(eqs)))
    steps.append(Step("Cartesian inertia in numbers",
                      f"M_p is not inverted symbolically: {ci.route}.",
                      (r"M(q^*) = \sum_i m_i J_{v,i}^T J_{v,i} + J_{\omega,i}^T R_i I_i R_i^T "
                       r"J_{\omega,i} + B_m, \qquad M_p(q^*) = \left(J M^{-1} J^T\right)^{-1}",)))
    return steps


def numeric_step(ci: CartesianInertia, value: CartesianInertiaValue, q_text: str) -> Step:
    """Return the numbers at the evaluation point, in the order of a hand computation."""
    eqs = [rf"M(q^*) = {number_latex(value.M)}", rf"J(q^*) = {number_latex(value.J)}",
           rf"\det J(q^*) = {number_latex(value.detJ)}" if ci.square else
           rf"\det(J J^T)(q^*) = {number_latex(value.detJ)}"]
    if value.singular:
        eqs.append(rf"J M^{{-1}} J^T(q^*) = {number_latex(value.mobility)} \ (\text{{singular}})")
        text = (f"At $q^*$ = {q_text} the Jacobian is singular: $M_p$ does not exist there "
                "(it is unbounded along the lost direction); the mobility still is.")
    else:
        if value.Jinv is not None:
            eqs.append(rf"J^{{-1}}(q^*) = {number_latex(value.Jinv)}")
            eqs.append(rf"M_p(q^*) = J^{{-T}} M J^{{-1}} = {number_latex(value.Jinv.T)}"
                       rf"{number_latex(value.M)}{number_latex(value.Jinv)} = "
                       rf"{number_latex(value.Mp)}")
        else:
            eqs.append(rf"M_p(q^*) = (J M^{{-1}} J^T)^{{-1}} = {number_latex(value.Mp)}")
        text = f"With the numerical parameters at $q^*$ = {q_text}:"
    return Step("Numbers at the evaluation point", text, tuple(eqs))


def isotropy_step(isotropy: IsotropyConditions, where: str) -> Step:
    """Return the isotropy equations and where they hold (``where``, in words)."""
    return Step("Isotropy conditions",
                "$M_p$ is a multiple of $I$ when these vanish (off-diagonal entries and "
                "differences of diagonal entries of its division-free form): "
                f"solutions {where}.",
                tuple(f"{latex(e)} = 0" for e in isotropy.equations))


def force_step(responses: Sequence[ForceResponse]) -> Step:
    """Return the tip acceleration of each force at rest and without gravity."""
    return Step("Tip acceleration under forces",
                r"At rest and without gravity, $M_p \ddot p = F$, i.e. "
                r"$\ddot p = J M^{-1} J^T F$:",
                tuple(rf"F = {number_latex(r.force)} \Rightarrow \ddot p = "
                      rf"{number_latex(r.acceleration)}" for r in responses))
