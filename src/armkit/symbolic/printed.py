"""Printed forms of large expressions, kept on disk by the expression's content.

Printing a large result (SymPy's ``str`` form, LaTeX, its operation count) can take
longer than deriving it: the Coriolis vector of a 6-DOF arm prints for seconds. A run
that reads its derivation from the cache would print the same expressions again, so
:func:`remembered_text` keeps what was printed in the on-disk cache (:mod:`armkit.store`,
folder ``printed``) under :func:`expression_digest` of the value, the printer's name and
settings, SymPy's release and the source of the printing modules. Expressions below
:data:`MIN_NODES` nodes are printed directly (faster than a file).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any, Callable, TypeVar

import sympy as sp

from armkit.store import MISSING, entry_key, read_entry, source_digest, write_entry

T = TypeVar("T")

MIN_NODES = 400
"""Expressions with fewer nodes are printed again each time, never stored."""

MAX_NODES = 2_000_000
"""Expressions with more nodes (a tree walk that long) are never stored."""

PRINTING_MODULES = ("latex.py", "printed.py", "budgets.py")
"""The modules of :mod:`armkit.symbolic` whose source is part of every key."""

_DIGESTS: dict = {}
_DIGESTS_MAX = 4096
_CODE: list[str] = []


def expression_digest(value: Any) -> tuple[str, int] | None:
    """Return ``(SHA-256 of the value's structure, node count)``, or ``None``.

    The structure is what SymPy's equality compares (each node's type and hashable
    content, in argument order), so equal values give equal digests in any process, and
    different values different ones. Matrices, lists and tuples of expressions are walked
    too; ``None`` for any other value and for trees over :data:`MAX_NODES` nodes.

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> expression_digest(x + 1) == expression_digest(1 + x)
    True
    >>> expression_digest(x + 1) == expression_digest(x + 2)
    False
    """
    key, found = None, None
    if isinstance(value, sp.Basic):  # immutable, equal only when alike: remembered
        key = (type(value), value)
        found = _DIGESTS.get(key)
    if found is not None:
        return found
    if isinstance(value, sp.MatrixBase):  # the entries' own digests (each remembered)
        found = _matrix_digest(value)
    else:
        found = _walk(value)
    if key is not None and found is not None:
        if len(_DIGESTS) >= _DIGESTS_MAX:
            _DIGESTS.clear()
        _DIGESTS[key] = found
    return found


def _matrix_digest(matrix: sp.MatrixBase) -> tuple[str, int] | None:
    entries = [expression_digest(e) for e in matrix]
    if any(e is None for e in entries):
        return None
    text = f"{type(matrix).__name__}{matrix.shape}:" + ",".join(e[0] for e in entries if e)
    return hashlib.sha256(text.encode()).hexdigest(), 1 + sum(e[1] for e in entries if e)


def _walk(value: Any) -> tuple[str, int] | None:
    parts: list[str] = []
    stack = [value]
    nodes = 0
    while stack:
        node = stack.pop()
        nodes += 1
        if nodes > MAX_NODES:
            return None
        if isinstance(node, sp.Basic):
            content = node._hashable_content()
            parts.append(f"{type(node).__name__}/{len(content)}")
            for item in reversed(content):
                if isinstance(item, sp.Basic):
                    stack.append(item)
                else:
                    text = repr(item)
                    parts.append(f"={len(text)}:{text}")
        elif isinstance(node, sp.MatrixBase):
            parts.append(f"{type(node).__name__}{node.shape}")
            stack.extend(reversed(list(node)))
        elif isinstance(node, (list, tuple)):
            parts.append(f"{type(node).__name__}/{len(node)}")
            stack.extend(reversed(node))
        elif isinstance(node, (int, float, str)) and not isinstance(node, bool):
            text = repr(node)
            parts.append(f"{type(node).__name__}={len(text)}:{text}")
        else:
            return None
    return hashlib.sha256("\n".join(parts).encode()).hexdigest(), nodes


def _code_digest() -> str:
    if not _CODE:
        here = Path(__file__).parent
        _CODE.append(source_digest(*(here / name for name in PRINTING_MODULES)))
    return _CODE[0]


def remembered_text(tag: str, value: Any, compute: Callable[[], T], *settings: str) -> T:
    """Return ``compute()`` (a printed form of ``value``), stored on disk when ``value`` is large.

    Parameters
    ----------
    tag : str
        What is printed (``"sstr"``, ``"latex"``, ``"count_ops"`` ...).
    value : Expr, Matrix, or a list of them
    compute : callable
        Prints ``value``; its result must be picklable.
    *settings : str
        Everything else the printed form depends on (printer settings).
    """
    digest = expression_digest(value)
    if digest is None or digest[1] < MIN_NODES:
        return compute()
    key = entry_key((tag, digest[0], sp.__version__, _code_digest(), *settings))
    found = read_entry("printed", key)
    if found is not MISSING:
        return found
    result = compute()
    write_entry("printed", key, result)
    return result


__all__ = ["MIN_NODES", "expression_digest", "remembered_text"]
