r"""The derivation of a ``dynamics`` problem as a solution sheet shows it, one :class:`Step` each.

Kinetic energy from the COM positions, :math:`M(q)`, :math:`c` and :math:`S` from the
Christoffel symbols, :math:`g(q)` from the potential energy, and the dynamic coefficients
(``docs/conventions.md`` names the symbols). Entries larger than the budget
:data:`~armkit.symbolic.budgets.DYNAMICS_STEP_PRINT` are left out of the sheet (they stay in
the results).
"""

from __future__ import annotations

import sympy as sp

from armkit.model import Robot
from armkit.model.coefficients import DynamicCoefficients
from armkit.model.equations import EquationsOfMotion
from armkit.results import Step
from armkit.symbolic.budgets import DYNAMICS_STEP_PRINT, operation_count
from armkit.symbolic.latex import latex


def printable(matrix: sp.MatrixBase) -> bool:
    """Whether every entry of ``matrix`` is small enough to print (DYNAMICS_STEP_PRINT)."""
    return all(DYNAMICS_STEP_PRINT.allows(operation_count(e)) for e in matrix)


def kinetic_energy_step(robot: Robot) -> Step:
    """Return the COM positions from which the kinetic energy is formed."""
    positions = []
    for i, body in enumerate(robot.bodies, start=1):
        com = sp.Matrix(body.com[: (2 if robot.planar else 3), 0])
        if printable(com):
            positions.append(rf"p_{{c{i}}} = {latex(com)}")
    return Step("Kinetic energy", "Each body contributes "
                r"$T_i = \frac12 m_i v_{ci}^T v_{ci} + \frac12 \omega_i^T I_i \omega_i$ "
                "with $v_{ci} = J_{v,i}\\dot q$ from the COM positions:", tuple(positions))


def model_steps(eom: EquationsOfMotion) -> tuple[Step, ...]:
    """Return :math:`M`, then :math:`c` and :math:`S`, then :math:`g`, each when printable."""
    steps = []
    if printable(eom.M):
        steps.append(Step("Inertia matrix", r"From $T = \frac12 \dot q^T M(q) \dot q$:",
                          (f"M(q) = {latex(eom.M)}",)))
    if printable(eom.c):
        steps.append(Step("Coriolis and centrifugal terms",
                          r"Christoffel symbols $c_{kij} = \frac12(\partial_{q_i} M_{kj} + "
                          r"\partial_{q_j} M_{ki} - \partial_{q_k} M_{ij})$, "
                          r"$c_k = \dot q^T C_k \dot q$, $S_{kj} = \sum_i c_{kij}\dot q_i$:",
                          (f"c(q, \\dot q) = {latex(eom.c)}", f"S(q, \\dot q) = {latex(eom.S)}")))
    if printable(eom.g):
        steps.append(Step("Gravity", r"$g(q) = (\partial U/\partial q)^T$ with "
                          r"$U = -\sum_i m_i g_0^T p_{ci}$:",
                          (f"U = {latex(eom.potential)}", f"g(q) = {latex(eom.g)}")))
    return tuple(steps)


def drive_step(eom: EquationsOfMotion) -> tuple[Step, ...]:
    r"""Return the drive train in textbook form: :math:`M(q) + B_m` and the friction torque."""
    if eom.rotor_inertia is None and eom.friction is None:
        return ()
    equations = []
    if eom.rotor_inertia is not None:
        equations.append(rf"B_m = \mathrm{{diag}}(k_{{r,i}}^2 I_{{m,i}}) = "
                         rf"{latex(_decimal(eom.rotor_inertia, eom))}")
    if eom.friction is not None and printable(eom.friction):
        equations.append(rf"F_v \dot q + F_s \mathrm{{sgn}}(\dot q) = "
                         rf"{latex(_decimal(eom.friction, eom))}")
    return (Step("Drive train and friction",
                 r"The motors add their reflected rotor inertia to the links' inertia and the "
                 r"joints their friction: $(M(q) + B_m)\ddot q + c(q, \dot q) + g(q) + "
                 r"F_v \dot q + F_s \mathrm{sgn}(\dot q) = u$ (rotor gyroscopic "
                 r"coupling neglected; the inertia matrix shown above and below is "
                 r"$M(q) + B_m$):", tuple(equations)),)


def _decimal(matrix: sp.MatrixBase, eom: EquationsOfMotion) -> sp.Matrix:
    """Numbers-only drive terms in 6 significant digits (exact rationals read badly)."""
    if sp.Matrix(matrix).free_symbols <= set(eom.robot.dq):
        return sp.Matrix(matrix).evalf(6)
    return sp.Matrix(matrix)


def coefficients_step(coefficients: DynamicCoefficients) -> Step:
    """Return the dynamic coefficients and the model written in them."""
    definitions = tuple(f"{latex(a)} = {latex(d)}" for a, d in zip(
        coefficients.symbols, coefficients.definitions, strict=True))
    return Step("Dynamic coefficients", "Grouping the parameter combinations in which the "
                "model is linear:", definitions + (
                    f"M = {latex(coefficients.M)}", f"c = {latex(coefficients.c)}",
                    f"g = {latex(coefficients.g)}"))


def dynamics_steps(robot: Robot, eom: EquationsOfMotion,
                   coefficients: DynamicCoefficients | None) -> tuple[Step, ...]:
    """Return every step of the derivation, in the order of a hand solution."""
    grouped = (coefficients_step(coefficients),) if coefficients is not None else ()
    return (kinetic_energy_step(robot), *drive_step(eom), *model_steps(eom), *grouped)
