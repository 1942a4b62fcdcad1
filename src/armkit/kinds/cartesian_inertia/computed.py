"""What the comparisons with the stated answers see of a solved ``cartesian-inertia`` problem.

One frozen :class:`Computed` record, gathered from the records of
:mod:`armkit.kinds.cartesian_inertia.analysis` by :func:`computed_answers`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.kinds.cartesian_inertia.analysis import (
    Derivation,
    NoNumbers,
    Numbers,
    isotropy_where,
    mp_elements,
    vector_text,
)
from armkit.kinds.cartesian_inertia.inputs import NUMERIC, CartesianInertiaInputs
from armkit.symbolic.latex import equation, number_tex


@dataclass(frozen=True)
class Computed:
    """What the comparisons need from the solution.

    Attributes
    ----------
    symbolic : mapping of str to sympy value
        ``"M"``, ``"J"``, ``"Jinv"``, ``"Mp"``, ``"detJ"``, ``"Mp11"``.., ``"T1"``.., ``"T"``
        (``None`` where not derived).
    numeric : mapping of str to ndarray or float
        ``"M_value"``, ..., ``"mobility_value"`` at q* (``None`` where undefined).
    subs : mapping of sympy.Symbol to float
        The parameters and q*, for evaluating formulas.
    q : sequence of sympy.Symbol
    singular_factors : tuple of sympy.Expr
        The factors of det J that vanish at singularities (square J).
    no_numbers : str
        Why nothing was computed in numbers (empty when it was).
    isotropic : bool or None
        ``M_p(q*)`` is a multiple of I (``None``: singular, or no numbers).
    eigenvalues : ndarray or None
        Of ``M_p(q*)`` [kg].
    isotropy_where, isotropy_at_point, counterexample : str
        Texts that explain a wrong stated ``isotropic`` or ``parallel``.
    """

    symbolic: Mapping[str, Any]
    numeric: Mapping[str, Any]
    subs: Mapping[sp.Symbol, float]
    q: Sequence[sp.Symbol]
    singular_factors: tuple[sp.Expr, ...] = ()
    no_numbers: str = ""
    isotropic: bool | None = None
    eigenvalues: np.ndarray | None = None
    isotropy_where: str = ""
    isotropy_at_point: str = ""
    counterexample: str = ""


def computed_answers(inputs: CartesianInertiaInputs, derivation: Derivation,
                     numbers: Numbers | NoNumbers) -> Computed:
    """Collect what the comparisons need from the derivation and the numbers."""
    ci, robot = derivation.ci, inputs.robot
    symbolic: dict[str, Any] = {"M": ci.M, "J": ci.J, "Jinv": ci.Jinv, "Mp": ci.Mp,
                                "detJ": ci.detJ}
    if ci.Mp is not None:
        symbolic.update(mp_elements(ci.Mp, ci.m))
    symbolic.update({f"T{i}": T for i, T in enumerate(derivation.energies, start=1)})
    symbolic["T"] = sum(derivation.energies, sp.Integer(0)) if derivation.energies else None
    at_q = {} if inputs.q is None else dict(zip(robot.q, inputs.q, strict=True))
    subs = {**dict(robot.params), **at_q}
    if isinstance(numbers, NoNumbers):
        numeric = dict.fromkeys((*NUMERIC, "mobility_value"))
        return Computed(symbolic, numeric, subs, robot.q, derivation.singular_factors,
                        no_numbers=numbers.reason)
    value = numbers.value
    numeric = {"M_value": value.M, "J_value": value.J, "Jinv_value": value.Jinv,
               "Mp_value": value.Mp, "detJ_value": value.detJ,
               "Mp_eigenvalues": numbers.ellipse.eigenvalues, "mobility_value": value.mobility}
    isotropy = derivation.isotropy
    return Computed(symbolic, numeric, subs, robot.q, derivation.singular_factors,
                    isotropic=numbers.isotropic, eigenvalues=numbers.ellipse.eigenvalues,
                    isotropy_where=isotropy_where(isotropy) if isotropy.solutions else "",
                    isotropy_at_point=_isotropy_at_point(derivation, robot.params),
                    counterexample=_counterexample(numbers))


def _isotropy_at_point(derivation: Derivation, params: Mapping[sp.Symbol, float]) -> str:
    isotropy = derivation.isotropy
    text = " and ".join(f"{equation(e)} (here ${number_tex(float(sp.N(e.subs(dict(params)))))}$)"
                        for e in isotropy.at_point)
    shown = isotropy.at_point_parameters_tex or isotropy.at_point_parameters
    if shown:
        text += " — e.g. " + ", or ".join(shown)
    return text


def _counterexample(numbers: Numbers) -> str:
    skew = [r for r in numbers.responses if not r.parallel]
    if not skew:
        return ""
    r = skew[0]
    return (f"$F$ = {vector_text(r.force)} N gives $\\ddot p$ = {vector_text(r.acceleration)} "
            f"m/s², {r.angle_deg:.3g}° off")
