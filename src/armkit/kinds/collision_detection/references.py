"""The stated answers of a ``collision-detection`` spec compared with armkit's.

``[reference]`` keys: ``detected_at`` [s] (agrees within one sampling step), ``isolated_link``
(1-based), ``false_alarms`` (a count), ``force_estimate`` [N].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from armkit.kinds.compare import compare_claim, compare_numeric
from armkit.results import Reference
from armkit.spec.document import Spec

REFERENCE_KEYS = ("detected_at", "isolated_link", "false_alarms", "force_estimate")


@dataclass(frozen=True)
class Stated:
    """One stated answer."""

    key: str
    value: Any


def read_stated(spec: Spec, dims: int) -> tuple[Stated, ...]:
    """Read ``[reference]`` (located errors for a wrong type)."""
    table = spec.table("reference")
    table.check_keys(REFERENCE_KEYS)
    found = []
    for key in table.data:
        if key == "detected_at":
            value: Any = table.number(key, minimum=0.0)
        elif key == "force_estimate":
            value = table.vector(key, length=dims)
        else:
            value = table.integer(key, minimum=0 if key == "false_alarms" else 1)
        found.append(Stated(key, value))
    return tuple(found)


def compare_all(stated: tuple[Stated, ...], results: dict[str, Any], dt: float
                ) -> list[Reference]:
    """One :class:`Reference` per stated answer."""
    found = []
    for item in stated:
        computed = results.get(item.key)
        if item.key == "detected_at":
            ok = computed is not None and abs(item.value - computed) <= dt * 1.0001
            found.append(Reference(item.key, bool(ok), f"detection time: stated "
                                   f"{item.value:.6g} s, armkit {computed} s (within one step "
                                   f"dt = {dt:g} s)", item.value, computed))
        elif item.key == "force_estimate":
            if computed is None:
                found.append(Reference(item.key, False, "force estimate: no contact sample",
                                       item.value.tolist(), None))
            else:
                found.append(compare_numeric(item.key, item.value, computed,
                                             what="contact-force estimate"))
        else:
            found.append(compare_claim(item.key, item.value, computed,
                                       what=item.key.replace("_", " ")))
    return found


__all__ = ["REFERENCE_KEYS", "Stated", "compare_all", "read_stated"]
