r"""The computations of a ``cartesian-inertia`` problem, each returning a frozen record.

:func:`derive`: :math:`M_p(q)` with its ingredients, the kinetic energy of each body, the
singular set and the isotropy conditions (:mod:`armkit.analysis.cartesian`).
:func:`evaluate_numbers`: everything at the evaluation point q*: :math:`M_p(q^*)` (or that
it does not exist), its ellipses, the dynamic manipulability and the tip acceleration of
each force. The formulas are those of ``docs/cartesian-inertia.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from armkit.analysis.cartesian.conditions import (
    IsotropyConditions,
    Singularity,
    isotropy_conditions,
    singular_set,
)
from armkit.analysis.cartesian.inertia import CartesianInertia, cartesian_inertia
from armkit.analysis.cartesian.numeric import (
    CartesianFunctions,
    CartesianInertiaValue,
    ForceResponse,
    InertiaEllipse,
    dynamic_manipulability,
    evaluate,
    force_response,
    inertia_ellipse,
)
from armkit.errors import ModelError, SpecError
from armkit.kinds.base import ProgressTask
from armkit.kinds.cartesian_inertia.inputs import CartesianInertiaInputs
from armkit.kinds.cartesian_inertia.steps import body_kinetic_energies
from armkit.symbolic.latex import number_tex


@dataclass(frozen=True)
class Derivation:
    """The symbolic side: :math:`M_p(q)`, body energies, singular set, isotropy."""

    ci: CartesianInertia
    energies: tuple[sp.Expr, ...]
    singular: tuple[Singularity, ...]
    isotropy: IsotropyConditions

    @property
    def singular_factors(self) -> tuple[sp.Expr, ...]:
        r"""The factors of :math:`\det J` that vanish at singularities (square ``J`` only)."""
        return tuple(s.expr for s in self.singular) if self.ci.square else ()


@dataclass(frozen=True)
class Numbers:
    """Everything at the evaluation point q*.

    Attributes
    ----------
    functions : CartesianFunctions
        ``M(q)``, ``J(q)``, ``p(q)`` in numbers (for the figures over configurations).
    value : CartesianInertiaValue
    ellipse : InertiaEllipse
    manipulability : tuple of ndarray
        Semi-axes, shape (m,), and axes, shape (m, m), of ``{J M^-1 tau : |tau| = 1}``.
    responses : tuple of ForceResponse
        One per ``[evaluate] forces`` row.
    route_difference : float or None
        Largest difference between the symbolic ``M_p(q)`` at q* and ``(J M^-1 J^T)^-1``
        (``None`` when q* is singular or ``M_p`` is not symbolic).
    """

    functions: CartesianFunctions
    value: CartesianInertiaValue
    ellipse: InertiaEllipse
    manipulability: tuple[np.ndarray, np.ndarray]
    responses: tuple[ForceResponse, ...]
    route_difference: float | None

    @property
    def isotropic(self) -> bool | None:
        """Whether ``M_p(q*)`` is a multiple of I (``None`` at a singular q*)."""
        return None if self.value.singular else self.ellipse.isotropic


@dataclass(frozen=True)
class NoNumbers:
    """Why nothing was computed in numbers (a parameter has no value)."""

    reason: str


def derive(inputs: CartesianInertiaInputs, progress: ProgressTask) -> Derivation:
    """Derive the symbolic side (two progress units).

    Raises
    ------
    SpecError
        Located at ``[evaluate] task`` when the task has more coordinates than joints
        (``read`` refuses this already).
    """
    robot = inputs.robot
    try:
        ci = cartesian_inertia(robot, inputs.task)
    except ValueError as exc:
        raise inputs.spec.error(("evaluate", "task"), str(exc)) from None
    # the numeric route derives no symbolic model: no kinetic energies either
    energies = () if ci.numeric_route else body_kinetic_energies(robot)
    progress.advance()
    singular = singular_set(ci)
    isotropy = (IsotropyConditions((), (), (), "not derived symbolically (numeric route)")
                if ci.numeric_route else isotropy_conditions(ci, inputs.q))
    progress.advance()
    return Derivation(ci, energies, singular, isotropy)


def evaluate_numbers(inputs: CartesianInertiaInputs, ci: CartesianInertia
                     ) -> Numbers | NoNumbers:
    """Evaluate at q* (``NoNumbers`` when a parameter has no numeric value or no q* is given)."""
    if inputs.q is None:
        return NoNumbers("no evaluation configuration: the spec has no [evaluate]")
    try:
        functions = CartesianFunctions.compile(ci)
    except (ModelError, SpecError) as exc:
        return NoNumbers(exc.message if isinstance(exc, SpecError) else str(exc))
    value = evaluate(functions, inputs.q)
    responses = tuple(force_response(value.mobility, f) for f in inputs.forces)
    return Numbers(functions, value, inertia_ellipse(value.mobility),
                   dynamic_manipulability(value.M, value.J), responses,
                   _route_difference(inputs, ci, value))


def _route_difference(inputs: CartesianInertiaInputs, ci: CartesianInertia,
                      value: CartesianInertiaValue) -> float | None:
    if value.singular or ci.Mp is None or value.Mp is None:
        return None
    robot = inputs.robot
    subs = {**dict(robot.params), **dict(zip(robot.q, np.asarray(inputs.q), strict=True))}
    symbolic_at = np.array(sp.Matrix(ci.Mp).subs(subs).evalf(), dtype=float)
    return float(np.abs(symbolic_at - value.Mp).max())


def mp_elements(Mp: sp.MatrixBase, m: int) -> dict[str, sp.Expr]:
    """Return ``{"Mp11": ..., "Mp12": ..., "Mp22": ...}``, the upper triangle of ``M_p``."""
    return {f"Mp{i + 1}{j + 1}": Mp[i, j] for i in range(m) for j in range(i, m)}


def isotropy_where(isotropy: IsotropyConditions) -> str:
    """Where ``M_p`` is isotropic, in words (with the numeric parameters substituted)."""
    if isotropy.note:
        return f"not determined ({isotropy.note})"
    if isotropy.solutions:
        shown = isotropy.solutions_tex or isotropy.solutions
        values = isotropy.solution_values_tex or isotropy.solution_values
        pairs = zip(shown, values, strict=True)
        return "; ".join(f"{a}, with the given parameters {b}" for a, b in pairs)
    return "nowhere (the isotropy equations have no solution)"


def vector_text(vector: np.ndarray) -> str:
    """Return a vector with 4 significant digits as inline math (a row, ``(1, 0.5)``)."""
    return ("$\\left(" + ", ".join(number_tex(x) for x in np.asarray(vector, float))
            + "\\right)$")
