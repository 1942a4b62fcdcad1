"""Readers shared by the numeric and the symbolic-only ``interaction-matrix`` specs.

The focal length (a number, or a declared symbol) and the image feature (a name or a list
of expressions in the image coordinates), each located at its line.
"""

from __future__ import annotations

from typing import Mapping

import sympy as sp

from armkit.errors import ModelError, PhysicalValueError
from armkit.kinds.interaction_matrix.shapes import SHAPES
from armkit.spec.document import Spec, Table
from armkit.vision.features import (
    Feature,
    ImageSymbols,
    barycenter_feature,
    expression_feature,
    points_feature,
)


def focal_expression(spec: Spec, camera: Table) -> tuple[sp.Expr, float | None]:
    """Return ``[camera] focal`` as an expression and its value (``None``: no value given).

    A number, or a declared symbol (``symbols`` or ``positive``), kept positive in J; its
    value is ``[params]``, checked > 0.
    """
    raw = camera.raw("focal")
    if isinstance(raw, str) and raw.strip() in spec.symbols:
        name = raw.strip()
        symbol = spec.symbols[name]
        if symbol not in spec.params:
            return sp.Symbol(name, positive=True), None
        value = spec.params[symbol]
        if not value > 0:
            raise spec.error(("params", name), f"[params] {name} is the focal length and must "
                             f"be > 0, got {value:g}", PhysicalValueError)
        return sp.Symbol(name, positive=True), value
    if isinstance(raw, str) and raw.strip().isidentifier():
        name = raw.strip()
        raise camera.error("focal", f"[camera] focal {name!r} is not a declared symbol: add "
                           f"positive = [\"{name}\"] at the top level (and [params] {name} = "
                           "... for numeric results), or give a number")
    value = camera.number("focal", positive=True)
    return sp.Float(value), value


def read_focal(spec: Spec, camera: Table) -> tuple[sp.Expr, float]:
    """Return ``[camera] focal`` and its value, which the numeric results need."""
    expr, value = focal_expression(spec, camera)
    if value is None:
        raise camera.error("focal", f"[camera] focal {expr} needs a numeric value for the "
                           f"numeric results that [evaluate] asks for: add [params] {expr} = "
                           "... (or remove [evaluate] for a symbolic-only problem)")
    return expr, value


def need_values(table: Table, key: str, expr: sp.Basic, known: set, what: str) -> None:
    """Raise, located at ``key``, when ``expr`` uses a symbol outside ``known``."""
    missing = expr.free_symbols - known
    if missing:
        names = ", ".join(sorted(map(str, missing)))
        raise table.error(key, f"{table.where(key)}: {what} uses {names}, which has no "
                          "numeric value (give it in [params])")


def read_feature(features: Table, symbols: ImageSymbols, names: Mapping[str, sp.Basic],
                 known: set) -> Feature:
    """Read ``feature`` of ``features``: a name or a list of expressions, located."""
    raw = features.raw("feature", "barycenter")
    if isinstance(raw, str):
        choice = features.string("feature", "barycenter",
                                 choices=("points", "barycenter", *SHAPES))
        return points_feature(symbols) if choice == "points" else barycenter_feature(symbols)
    expressions = features.expr_vector("feature", names)
    if not expressions:
        raise features.error("feature", "[features] feature: an expression list needs at least "
                             "one entry")
    try:
        feature = expression_feature(expressions, symbols)
    except ModelError as exc:
        raise features.error("feature", f"[features] feature: {exc}") from None
    for e in expressions:
        need_values(features, "feature", e, known, "the feature")
    return feature


__all__ = ["focal_expression", "need_values", "read_feature", "read_focal"]
