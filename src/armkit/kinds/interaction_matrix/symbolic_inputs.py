"""Reading a symbolic-only ``interaction-matrix`` spec (no ``[evaluate]``): :func:`read_symbolic`.

Without an evaluation point the question is symbolic (J, its generic rank and null space);
everything that needs numbers is refused at its line: ``[servo]`` and ``[robot]`` (a
simulation), the shapes (lines, moments, ellipses are built at an object given in
``[evaluate]``) and the stated numbers of ``[reference]`` (``J_value``, ``rank``,
``nullity``, ``nullity_at_least``, which are stated at the evaluation point).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import sympy as sp

from armkit.kinds.interaction_matrix.feature_inputs import (
    focal_expression,
    need_values,
    read_feature,
)
from armkit.spec.document import Spec, Table
from armkit.vision.features import Feature, ImageSymbols, image_symbols

NUMERIC_REFERENCE_KEYS = ("J_value", "rank", "nullity", "nullity_at_least")
"""``[reference]`` keys stated at the evaluation point: refused without ``[evaluate]``."""
NUMERIC_SECTIONS = ("servo", "robot")
"""Top-level sections that run a simulation: refused without ``[evaluate]``."""


@dataclass(frozen=True)
class SymbolicProblem:
    """A symbolic-only ``interaction-matrix`` problem (made by :func:`read_symbolic`).

    Attributes
    ----------
    spec : Spec
        The spec it was read from.
    symbols : ImageSymbols
        The image coordinates ``u_i, v_i``, depths ``Z_i`` and the focal length.
    feature : Feature
        The feature whose interaction matrix is derived.
    values : Mapping[sympy.Symbol, float]
        The ``[params]`` values given (used only for the generic rank, never shown as results).
    stated_J, stated_null_motions : sympy.Matrix, optional
        What ``[reference]`` states symbolically.
    """

    spec: Spec
    symbols: ImageSymbols
    feature: Feature
    values: Mapping[sp.Symbol, float]
    stated_J: sp.Matrix | None
    stated_null_motions: sp.Matrix | None


def _refuse_numeric(spec: Spec, reference: Table) -> None:
    """Raise at the first section or key that needs the evaluation point."""
    for section in NUMERIC_SECTIONS:
        if section in spec.data:
            raise spec.error((section,), f"[{section}] runs a simulation with numbers: it needs "
                             "[evaluate] (the image points u, v and depths Z); without "
                             "[evaluate] the problem is symbolic only")
    for key in NUMERIC_REFERENCE_KEYS:
        if key in reference:
            raise reference.error(key, f"[reference] {key} is stated at the evaluation point: "
                                  "it needs [evaluate] u, v, Z (without [evaluate] only the "
                                  "symbolic J and null_motions can be compared)")


def read_symbolic(spec: Spec, camera: Table, features: Table, n: int) -> SymbolicProblem:
    """Read a spec without ``[evaluate]``: the feature, the focal, the symbolic references.

    Raises
    ------
    armkit.errors.SpecError
        Located at the offending line (a section or key that needs numbers included).
    """
    reference = spec.table("reference")
    reference.check_keys(("J", "null_motions", *NUMERIC_REFERENCE_KEYS))
    _refuse_numeric(spec, reference)
    for key, what in (("image", "bounds the image of a servo run"),
                      ("mount", "places the camera on an arm for a simulation")):
        if key in camera:
            raise camera.error(key, f"[camera] {key} {what}: it needs [evaluate] and a "
                               "[servo] or [robot]")
    focal, value = focal_expression(spec, camera)
    symbols = image_symbols(n, focal)
    image_names = symbols.names()
    names = spec.names(**image_names)
    known = {s for s in names.values() if isinstance(s, sp.Symbol)}
    feature = read_feature(features, symbols, names, known)
    values = {s: v for s, v in spec.params.items() if s.name not in image_names}
    if value is not None and isinstance(focal, sp.Symbol):
        values[focal] = value
    J = reference.expr_matrix("J", names, None, shape=(feature.size, 6))
    motions = reference.expr_matrix("null_motions", names, None)
    if motions is not None:
        if motions.cols != 6:
            raise reference.error("null_motions", "[reference] null_motions: each motion has 6 "
                                  "entries")
        for k in range(motions.rows):
            need_values(reference, "null_motions", motions[k, :], known, f"motion {k + 1}")
    return SymbolicProblem(spec, symbols, feature, values, J, motions)


__all__ = ["NUMERIC_REFERENCE_KEYS", "NUMERIC_SECTIONS", "SymbolicProblem", "read_symbolic"]
