"""Compare the ``[reference]`` answers of an ``identification`` spec with what was found.

``coefficients.a_i`` (a stated definition of a dynamic coefficient, compared for identity)
and ``rank`` (the number of base parameters).
"""

from __future__ import annotations

from typing import Mapping

import sympy as sp

from armkit.kinds.compare import compare_claim, compare_expression
from armkit.kinds.identification.inputs import IdentificationInputs
from armkit.results import Reference


def compare_references(inputs: IdentificationInputs, definitions: Mapping[str, sp.Expr],
                       rank: int) -> tuple[Reference, ...]:
    """One :class:`Reference` per stated answer, in the order written."""
    found = []
    for name, stated in inputs.stated_coefficients:
        key = f"coefficients.{name}"
        if name not in definitions:
            found.append(compare_claim(key, "defined", "not found"))
        else:
            found.append(compare_expression(key, stated, definitions[name]))
    if inputs.stated_rank is not None:
        found.append(compare_claim("rank", inputs.stated_rank, rank,
                                   what="number of base parameters"))
    return tuple(found)
