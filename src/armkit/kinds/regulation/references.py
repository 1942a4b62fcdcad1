"""The stated answers of a ``regulation`` spec compared with what armkit computed.

``[reference]`` keys: ``equilibria`` (a list of configurations, in any order: matched one to
one with the computed ones), ``steady_state_error`` (from ``q0``), ``alpha`` (the bound on
the gravity Jacobian), ``unique`` (whether the equilibrium is unique), ``stable`` (one
boolean per stated equilibrium).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from armkit.kinds.compare import NUMERIC_ATOL, NUMERIC_RTOL, compare_claim, compare_numeric
from armkit.results import Reference
from armkit.spec.document import Spec

REFERENCE_KEYS = ("equilibria", "steady_state_error", "alpha", "unique", "stable")


@dataclass(frozen=True)
class Stated:
    """One stated answer: its key and value (numbers, booleans or lists of them)."""

    key: str
    value: Any


def read_stated(spec: Spec, n: int) -> tuple[Stated, ...]:
    """Read ``[reference]`` (located errors for a wrong shape or type)."""
    table = spec.table("reference")
    table.check_keys(REFERENCE_KEYS)
    found = []
    for key in table.data:
        if key == "equilibria":
            value: Any = table.matrix(key)
            if value.shape[1] != n:
                raise table.error(key, f"[reference] equilibria: each needs {n} numbers, got "
                                  f"{value.shape[1]}")
        elif key in ("steady_state_error",):
            value = table.vector(key, length=n)
        elif key == "alpha":
            value = table.number(key, positive=True)
        elif key == "unique":
            value = table.boolean(key)
        else:
            raw = table.raw(key)
            if not isinstance(raw, list) or not all(isinstance(x, bool) for x in raw):
                raise table.error(key, "[reference] stable must be a list of true/false, one "
                                  "per stated equilibrium")
            value = tuple(raw)
        found.append(Stated(key, value))
    return tuple(found)


def _match(stated: np.ndarray, computed: np.ndarray) -> list[int | None]:
    """For each stated configuration, the index of the computed one it agrees with."""
    matched: list[int | None] = []
    for q in stated:
        close = [k for k, c in enumerate(computed)
                 if np.allclose(q, c, rtol=NUMERIC_RTOL, atol=NUMERIC_ATOL)]
        matched.append(close[0] if close else None)
    return matched


def compare_all(stated: tuple[Stated, ...], results: dict[str, Any]) -> list[Reference]:
    """One :class:`Reference` per stated answer."""
    computed = np.array(results["equilibria"], dtype=float)
    found = []
    matched = _match(np.array(next((s.value for s in stated if s.key == "equilibria"),
                                   np.zeros((0, computed.shape[1] if computed.size else 1)))),
                     computed)
    for item in stated:
        if item.key == "equilibria":
            ok = len(item.value) == len(computed) and None not in matched
            detail = (f"equilibria: stated {len(item.value)}, armkit finds {len(computed)} "
                      f"({np.round(computed, 4).tolist()})"
                      + ("" if None not in matched else
                         f"; stated {np.round(item.value[matched.index(None)], 4).tolist()} "
                         "is not among them"))
            found.append(Reference("equilibria", ok, detail, item.value.tolist(),
                                   computed.tolist()))
        elif item.key == "steady_state_error":
            found.append(compare_numeric(item.key, item.value,
                                         results.get("steady_state_error_from_q0", [np.nan]),
                                         what="steady-state error from q0"))
        elif item.key == "alpha":
            condition = results["gain_condition"]
            low, high = condition["alpha_attained"], condition["alpha"]
            ok = item.value >= low * (1 - NUMERIC_RTOL)
            found.append(Reference("alpha", bool(ok), f"alpha: stated {item.value:.6g}; the "
                                   f"supremum lies in [{low:.6g}, {high:.6g}]"
                                   + ("" if ok else " (the stated value is no upper bound)"),
                                   item.value, [low, high]))
        elif item.key == "unique":
            found.append(compare_claim("unique", item.value, len(computed) == 1,
                                       what="unique equilibrium"))
        else:
            stable = results["equilibria_stable"]
            mine = tuple(None if k is None else stable[k] for k in matched)
            found.append(compare_claim("stable", item.value, mine,
                                       what="stability of the stated equilibria"))
    return found


__all__ = ["REFERENCE_KEYS", "Stated", "compare_all", "read_stated"]
