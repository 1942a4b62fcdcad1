"""What a solved ``cartesian-inertia`` problem records: its results table and its findings.

Each function turns the records of :mod:`armkit.kinds.cartesian_inertia.analysis` into
named results (the names of ``docs/cartesian-inertia.md``) or into sentences.
"""

from __future__ import annotations

from typing import Any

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
from armkit.kinds.cartesian_inertia.references import fmt
from armkit.symbolic.latex import equation

UNDEFINED = "does not exist: J is singular at q*"
NOT_SQUARE = "not defined (J is not square)"
NUMERIC_ONLY = "not derived symbolically (numeric route): see M_value"


def symbolic_results(derivation: Derivation) -> dict[str, Any]:
    """Return ``M``, ``p``, ``J``, ``detJ``, the singular set, ``Mp``, energies, isotropy."""
    ci, singular, isotropy = derivation.ci, derivation.singular, derivation.isotropy
    results: dict[str, Any] = {"M": ci.M if ci.M is not None else NUMERIC_ONLY, "p": ci.p,
                               "J": ci.J, "detJ": ci.detJ if ci.detJ != sp.nan else
                               "not derived symbolically (numeric route)"}
    results["detJ_meaning"] = (r"the determinant $\det J$" if ci.square else
                               r"$\det(J J^T)$ ($J$ is not square)")
    if ci.numeric_route:
        results["route"] = f"numeric: {ci.route}"
        results["singularity_names"] = [s.name for s in singular]
    results["singularities"] = [s.condition_tex for s in singular]
    results["singular_configurations"] = [t for s in singular
                                          for t in (s.solutions_tex or s.solutions)]
    results["Jinv"] = ci.Jinv if ci.Jinv is not None else NOT_SQUARE
    results["Mp"] = ci.Mp if ci.Mp is not None else "(J M^-1 J^T)^-1 (too large to print)"
    if degenerate(derivation):
        results["Mp"] = "undefined (det J is identically 0)"
    elif ci.Mp is not None:
        results.update(mp_elements(ci.Mp, ci.m))
    results["Mp_inverse"] = (ci.mobility if ci.mobility is not None else
                             "J M^-1 J^T (too large to print)")
    results.update({f"T{i}": T for i, T in enumerate(derivation.energies, start=1)})
    results["isotropy_conditions"] = [equation(e) for e in isotropy.equations]
    if degenerate(derivation):  # M_p exists nowhere: no configuration is isotropic
        results["isotropic_configurations"] = "undefined ($\\det J$ is identically 0)"
        results["isotropic_configurations_value"] = []
    else:
        results["isotropic_configurations"] = list(isotropy.solutions_tex or isotropy.solutions)
        results["isotropic_configurations_value"] = list(isotropy.solution_values_tex
                                                         or isotropy.solution_values)
    results["isotropy_at_q"] = [equation(e) for e in isotropy.at_point]
    results["isotropy_at_q_parameters"] = list(isotropy.at_point_parameters_tex
                                               or isotropy.at_point_parameters)
    return results


def numeric_results(derivation: Derivation, numbers: Numbers | NoNumbers) -> dict[str, Any]:
    """Return the values at q*: ``M_value`` ... ``Mp_inverse_value``, ellipses, forces."""
    if isinstance(numbers, NoNumbers):
        return {}
    value, ellipse = numbers.value, numbers.ellipse
    semi_axes, axes = numbers.manipulability
    results: dict[str, Any] = {
        "M_value": value.M, "J_value": value.J, "detJ_value": value.detJ,
        "singular_at_q": value.singular,
        "Jinv_value": value.Jinv if value.Jinv is not None else (
            UNDEFINED if derivation.ci.square else NOT_SQUARE),
        "Mp_value": value.Mp if value.Mp is not None else UNDEFINED,
        "Mp_inverse_value": value.mobility,
        "isotropic": UNDEFINED if value.singular else bool(numbers.isotropic),
        "isotropy_index": ellipse.isotropy_index,
        "Mp_eigenvalues": ellipse.eigenvalues, "Mp_axes": ellipse.axes,
        "acceleration_semi_axes": ellipse.acceleration_semi_axes,
        "velocity_semi_axes": ellipse.velocity_semi_axes,
        "dynamic_manipulability_semi_axes": semi_axes,
        "dynamic_manipulability_axes": axes}
    results["force_check"] = [{"force": r.force, "acceleration": r.acceleration,
                               "parallel": r.parallel, "angle_deg": r.angle_deg,
                               "gain": r.gain} for r in numbers.responses]
    if numbers.route_difference is not None:
        results["Mp_route_difference"] = numbers.route_difference
    return results


def degenerate(derivation: Derivation) -> bool:
    """Whether ``det J`` (or ``det J J^T``) is identically 0: ``M_p`` exists nowhere."""
    det = derivation.ci.detJ
    return bool(det == 0 or det.is_zero is True)


def symbolic_findings(derivation: Derivation) -> tuple[str, ...]:
    """Name the singular configurations and where ``M_p`` is isotropic."""
    if degenerate(derivation):
        return ("J is singular at every configuration (det J is identically 0: the tip "
                "cannot move in every task direction, e.g. zero-length links): M_p is "
                "undefined everywhere, so no isotropy is claimed.",)
    found = []
    if derivation.ci.numeric_route:
        found.append(f"M_p in numbers only: {derivation.ci.route}.")
    for s in derivation.singular:
        named = ("; ".join(s.solutions_tex or s.solutions) if s.solutions
                 else (s.note or "not solved"))
        what = f"{s.name}: " if s.name else ""
        found.append(f"{what}$J$ is singular where {s.condition_tex} ({named}).")
    isotropy = derivation.isotropy
    where = isotropy_where(isotropy)
    if isotropy.note:
        found.append(f"Where $M_p$ is isotropic: {where}.")
    else:
        found.append(f"$M_p$ is isotropic {'where ' if isotropy.solutions else ''}{where}.")
    return tuple(found)


def numeric_findings(numbers: Numbers | NoNumbers, q_text: str) -> tuple[str, ...]:
    """State ``M_p(q*)`` (or why it does not exist) and the acceleration of each force."""
    if isinstance(numbers, NoNumbers):
        return (f"No numbers: {numbers.reason}.",)
    value, ellipse = numbers.value, numbers.ellipse
    found = []
    if value.singular:
        found.append(f"$q^*$ = {q_text} is a singular configuration (smallest singular value "
                     f"of $J$ {value.singular_values[-1]:.3g}): $M_p(q^*)$ does not exist (no "
                     "finite inertia along the lost direction); the mobility $J M^{-1} J^T$ = "
                     f"{fmt(value.mobility)} still maps forces to accelerations.")
    else:
        if numbers.route_difference is not None:
            found.append(f"$M_p(q^*)$ = {fmt(value.Mp)} by $(J M^{{-1}} J^T)^{{-1}}$; the "
                         "symbolic $M_p(q)$ "
                         f"at q* differs from it by {numbers.route_difference:.2g}.")
        found.append(f"$M_p(q^*)$ is {'' if numbers.isotropic else 'not '}isotropic: "
                     f"eigenvalues {fmt(ellipse.eigenvalues)} kg along the axes (columns) "
                     f"{fmt(ellipse.axes)}.")
    for r in numbers.responses:
        found.append(f"$F$ = {vector_text(r.force)} N gives $\\ddot p = M_p^{{-1}} F$ = "
                     f"{vector_text(r.acceleration)} m/s²: "
                     + ("parallel to $F$." if r.parallel else
                        f"not parallel ({r.angle_deg:.3g}° apart)." if
                        np.isfinite(r.angle_deg) else
                        "no direction (the force moves the tip nowhere), so parallel or not "
                        "is undefined."))
    return tuple(found)
