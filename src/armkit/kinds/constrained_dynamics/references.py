"""Compare a constrained-dynamics ``[reference]`` with a study.

The stated answers were read by :func:`armkit.kinds.constrained_dynamics.inputs.read`; the
study is a :class:`~armkit.analysis.constrained.study.Study`. Never used to adjust a
computation.

Answers that depend on D (det, inverse, E, F, M F, reduced inertia) are checked against
armkit's own inversion *of the stated D* when one is stated, so a different but valid
choice of D is not reported as an error of the blocks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
import sympy as sp

from armkit.analysis.constrained.constraints import Completion, complete
from armkit.analysis.constrained.reduced import ReducedDynamics, reduced_dynamics
from armkit.analysis.constrained.singular import Family, Reachability
from armkit.analysis.constrained.study import Study
from armkit.kinds.compare import compare_claim, compare_expression
from armkit.kinds.constrained_dynamics.stated import (
    Claim,
    StatedCount,
    StatedMeaning,
    StatedRankDrop,
    StatedReachable,
    StatedReferences,
    StatedValue,
)
from armkit.model.robot import Robot
from armkit.model.symbols import generic_inertia
from armkit.results import Reference
from armkit.symbolic.latex import equation, latex, number_tex, numbers_tex
from armkit.symbolic.types import IM

DEPENDS_ON_D = ("det_AD", "inverse", "E", "F", "MF", "reduced_inertia",
                "reduced_inertia_model")
"""Answers recomputed from the stated D when it differs from armkit's."""
RECOMPUTED = " (blocks recomputed by armkit from the stated D)"


@dataclass(frozen=True, eq=False)
class Blocks:
    """The completion the D-dependent answers are checked against, and its dynamics.

    ``note`` is appended to their verdicts when the completion is the stated D's.
    """

    completion: Completion
    generic: ReducedDynamics
    model: ReducedDynamics | None
    note: str = ""


def blocks_for(stated_D: IM | None, study: Study) -> Blocks:
    """Return armkit's completion, or the stated D's when that differs.

    Raises
    ------
    SingularConfigurationError
        When the stated D does not complete A (det [A; D] identically zero).
    """
    comp, note = study.completion, ""
    if stated_D is not None and any(sp.expand(a - b) != 0
                                    for a, b in zip(stated_D, comp.D, strict=False)):
        comp, note = complete(study.constraints, stated_D), RECOMPUTED
    n = study.constraints.n
    if comp is study.completion and study.generic is not None:
        generic = study.generic
    else:
        generic = reduced_dynamics(comp, generic_inertia(n), inertia="generic")
    model = study.model
    if model is not None and comp is not study.completion:
        model = reduced_dynamics(comp, model.M, model.c, model.g)
    return Blocks(comp, generic, model, note)


def _family_key(values: Mapping[Any, Any]) -> tuple:
    return tuple(sorted((str(s), round(float(np.mod(float(v) + np.pi, 2 * np.pi) - np.pi), 9))
                        for s, v in values.items()))


def _reach_detail(reaches: tuple[Reachability, ...], regioned: bool) -> tuple[bool, str]:
    hits = [r for r in reaches if (r.in_region if regioned else r.at_params)]
    if not hits:
        where = "in the parameter region" if regioned else "at the given parameter values"
        return False, f"none of them lies on $h(q) = 0$ {where}"
    texts = []
    for r in hits:
        cond = (" where $h(q) = 0$ requires " + ", ".join(equation(c) for c in r.conditions)
                if r.conditions else "")
        ex = (", e.g. " + ", ".join(f"${latex(sp.Symbol(str(k)))} = {number_tex(v, 3)}$"
                                    for k, v in r.region_witness.items())
              if regioned and r.region_witness else "")
        if regioned and r.region_condition:
            shown = r.region_condition_tex or r.region_condition
            ex = f", possible in the region when {' and '.join(shown)}" + ex
        elif regioned and r.region_share is not None and not r.conditions:
            ex = f" for {100 * r.region_share:.0f}% of sampled parameters in the region" + ex
        row = np.asarray(r.witness_q if r.witness_q else (), float).reshape(1, -1)
        at = f" (at the spec's values: $q = {numbers_tex(row)}$)" if r.witness_q else ""
        texts.append(f"{r.family.tex()}{cond}{ex}{at}")
    if all(r.conditions for r in hits):
        tail = (". The claim holds for the other parameter values, but not in all of the "
                "stated region")
    else:
        tail = (". So the model holds on the arcs of $h(q) = 0$ between these configurations "
                "(for instance while the robot keeps one posture), not on all of $h(q) = 0$")
    return True, "on $h(q) = 0$: " + "; ".join(texts) + tail


def _computed(key: str, study: Study, blocks: Blocks) -> Any:
    """Return armkit's value of a symbolic ``[reference]`` key (``None``: no inertial data)."""
    cons, comp = study.constraints, blocks.completion
    generic, model = blocks.generic, blocks.model
    primary = generic if study.generic is not None else model
    values: dict[str, Callable[[], Any]] = {
        "h": lambda: cons.h, "A": lambda: cons.A, "D": lambda: study.completion.D,
        "det_AD": lambda: comp.det, "inverse": lambda: comp.adjugate / comp.det,
        "E": lambda: comp.E, "F": lambda: comp.F,
        "pseudo_velocity": lambda: generic.pseudo_velocity,
        "MF": lambda: sp.Matrix(generic.M) * sp.Matrix(comp.F),
        "reduced_inertia": lambda: None if primary is None else primary.reduced_inertia,
        "reduced_inertia_model": lambda: None if model is None else model.reduced_inertia}
    return values[key]()


def _symbolic(claim: StatedValue, study: Study, blocks: Blocks) -> Reference:
    key = claim.key
    computed = _computed(key, study, blocks)
    if computed is None:
        return Reference(key, False, f"{key}: the robot has no inertial data")
    stated = sp.Matrix(claim.value) if isinstance(claim.value, sp.MatrixBase) else claim.value
    ref = compare_expression(key, stated, computed)
    if blocks.note and key in DEPENDS_ON_D:
        ref = Reference(ref.name, ref.agrees, ref.detail + blocks.note, ref.stated,
                        ref.computed)
    return ref


def _reachable(claim: StatedReachable, study: Study, regioned: bool) -> Reference:
    key = claim.key
    rank = key == "rank_drop_reachable"
    reaches = study.rank_reach if rank else study.det_reach
    families = study.rank_families if rank else study.det_families
    what = ("$A$ loses rank on the constraint manifold" if rank
            else r"$\det \begin{pmatrix}A \\ D\end{pmatrix}$ vanishes on the constraint manifold")
    if families is None:
        return Reference(key, False, f"{what}: not decided symbolically")
    found, detail = _reach_detail(reaches, regioned)
    if not found and not rank and study.det_unsolved:
        return Reference(key, False, f"{what}: not decided — "
                         + ", ".join(equation(f) for f in study.det_unsolved)
                         + " was not solved symbolically")
    return compare_claim(key, claim.value, found, what=what, why=detail)


def _rank_drop(claim: StatedRankDrop, study: Study) -> Reference:
    key = claim.key
    stated = {_family_key(dict(family)) for family in claim.families}
    if study.rank_families is None:
        return Reference(key, False, "rank drop: armkit could not solve the minors "
                         "symbolically", stated, None)
    computed = {_family_key(dict(f.values)) for f in study.rank_families}
    if stated == computed:
        return Reference(key, True, f"$A$ loses rank exactly at the {len(computed)} stated "
                         "configuration families (mod 2π)", stated, computed)
    missing = [Family(dict(k)).tex() for k in computed - stated]
    extra = [Family(dict(k)).tex() for k in stated - computed]
    return Reference(key, False, "rank-drop configurations differ: "
                     + (f"armkit also finds {'; '.join(missing)}; " if missing else "")
                     + (f"stated but not a rank drop: {'; '.join(extra)}" if extra else ""),
                     stated, computed)


def _meaning(claim: StatedMeaning, study: Study, robot: Robot | None) -> Reference:
    key, point, axis = claim.key, claim.point, claim.axis
    if robot is None or point is None or axis is None:
        return Reference(key, False, "no [robot]: armkit cannot read the pseudo-velocity")
    row = sp.Matrix(robot.points[point][("xyz".index(axis)), 0:1]).jacobian(
        sp.Matrix(robot.q))
    D = sp.Matrix(study.completion.D)
    same = any(all(sp.expand(a - b) == 0 for a, b in zip(D[i, :], row, strict=True))
               for i in range(D.rows))
    text = (f"v = D q̇ is the velocity of {point} along {axis}0" if same else
            f"D has no row equal to the velocity of {point} along {axis}0; armkit reads v "
            f"as {'; '.join(study.meanings)}")
    return Reference(key, same, text, f"{point}/{axis}", "; ".join(study.meanings))


def _compare(claim: Claim, study: Study, blocks: Blocks, robot: Robot | None,
             regioned: bool) -> Reference:
    if isinstance(claim, StatedValue):
        return _symbolic(claim, study, blocks)
    if isinstance(claim, StatedCount):
        return compare_claim(claim.key, claim.value, study.constraints.m,
                             what="number of scalar constraints M")
    if isinstance(claim, StatedRankDrop):
        return _rank_drop(claim, study)
    if isinstance(claim, StatedReachable):
        return _reachable(claim, study, regioned)
    return _meaning(claim, study, robot)


def compare_references(stated: StatedReferences, study: Study, robot: Robot | None
                       ) -> tuple[Reference, ...]:
    """One :class:`Reference` per stated answer, in the order of the spec.

    Raises
    ------
    SingularConfigurationError
        When the stated D does not complete A.
    """
    if not stated.claims:
        return ()
    blocks = blocks_for(stated.D, study)
    regioned = any(r.in_region is not None for r in study.rank_reach + study.det_reach)
    return tuple(_compare(claim, study, blocks, robot, regioned) for claim in stated.claims)
