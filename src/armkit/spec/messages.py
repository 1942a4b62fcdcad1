"""The words of spec error messages: what a value is, a short form of it, did-you-mean.

Examples
--------
>>> kind_of(3.5), kind_of([1, 2])
('a number', 'an array')
>>> suggest("robt", ["robot", "task"])
" (did you mean 'robot'?)"
"""

from __future__ import annotations

import difflib
import math
from typing import Any, Iterable

from armkit.symbolic.parser import MAX_MAGNITUDE

MISSING = object()
"""Sentinel for "no default given" in the readers."""
MAGNITUDE_LIMIT = f"1e{round(math.log10(MAX_MAGNITUDE))}"
"""The largest magnitude of a number in a spec, as it is printed in messages."""


def kind_of(value: Any) -> str:
    """Name the TOML type of ``value`` as a message says it (``"an integer"``)."""
    names = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
             list: "an array", dict: "a table"}
    return names.get(type(value), type(value).__name__)


def suggest(word: str, options: Iterable[str]) -> str:
    """Return `` (did you mean 'x'?)`` for the closest of ``options``, or ``""``."""
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def clip(text: str, width: int = 40) -> str:
    """Cut ``text`` to ``width`` characters, ending in ``...`` when cut."""
    return text if len(text) <= width else text[:width - 3] + "..."


def short(value: Any) -> str:
    """Return a short ``repr`` of ``value`` (huge integers in scientific notation)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**20:
        digits = str(abs(value))  # past ~308 digits an int has no float form
        sign = "-" if value < 0 else ""
        text = f"{sign}{digits[0]}.{digits[1:4]}e+{len(digits) - 1}"
    else:
        text = repr(value)
    return clip(text)


def shown(value: Any) -> str:
    """`` 3`` / `` 'abc'`` to follow "got a string" (nothing for arrays and tables)."""
    if isinstance(value, (list, dict)):
        return ""
    return f" {clip(repr(value))}" if not isinstance(value, int) else f" {short(value)}"
