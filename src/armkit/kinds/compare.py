"""Compare answers stated elsewhere with what armkit computed.

The answers come from a textbook or a hand-written solution. Never used to adjust a
computation: only to report agree/disagree.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from armkit.report.labels import label as key_label
from armkit.results import Reference
from armkit.symbolic.latex import latex, numbers_tex

NUMERIC_RTOL = 5e-3
"""Relative tolerance for stated numbers (hand-written answers carry 3-4 digits)."""
NUMERIC_ATOL = 5e-4
"""Absolute tolerance for stated numbers near zero."""


def _as_matrix(value: Any) -> sp.Matrix:
    if isinstance(value, sp.MatrixBase):
        return sp.Matrix(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        m = sp.Matrix(value)
        return m
    return sp.Matrix([[value]])


def _shape_text(m: sp.Matrix) -> str:
    return f"{m.rows}x{m.cols}"


def compare_expression(name: str, stated: Any, computed: Any, *, rng: np.random.Generator | None
                       = None, samples: int = 12, what: str = "") -> Reference:
    """Compare two symbolic values (expressions or matrices) for identity.

    Exact when ``expand(trigsimp(stated - computed))`` vanishes; otherwise both are
    evaluated at seeded random values of their symbols, and a disagreement names the
    entry and the size of the difference.
    """
    a, b = _as_matrix(stated), _as_matrix(computed)
    label = what or key_label(name)
    if a.shape != b.shape:
        if a.shape == b.T.shape:
            b = b.T
        else:
            return Reference(name, False, f"{label}: stated shape {_shape_text(a)} differs from "
                             f"computed {_shape_text(b)}", stated, computed)
    difference = (a - b).applyfunc(sp.expand)
    if all(e == 0 for e in difference):
        return Reference(name, True, f"{label}: identical to armkit's result", stated, computed)
    rng = rng or np.random.default_rng(20200911)
    symbols = sorted(a.free_symbols | b.free_symbols, key=lambda s: s.name)
    worst, where = 0.0, (0, 0)
    scale = 0.0
    for _ in range(samples):
        values = {s: float(v)
                  for s, v in zip(symbols, rng.uniform(0.3, 1.7, len(symbols)), strict=True)}
        d = np.array(difference.subs(values).evalf(), dtype=complex).real
        ref = np.array(b.subs(values).evalf(), dtype=complex).real
        scale = max(scale, float(np.abs(ref).max()))
        k = int(np.abs(d).argmax())
        if abs(d.flat[k]) > worst:
            worst, where = float(abs(d.flat[k])), divmod(k, a.cols)
    if worst <= 1e-9 * max(1.0, scale):
        return Reference(name, True, f"{label}: equal to armkit's result (identity checked at "
                         f"{samples} random points)", stated, computed)
    i, j = where
    entry = f" entry ({i + 1},{j + 1})" if a.shape != (1, 1) else ""
    stated_entry, computed_entry = a[i, j], b[i, j]
    return Reference(name, False, f"{label}{entry} differs: stated ${latex(stated_entry)}$, "
                     f"armkit ${latex(sp.factor(computed_entry))}$ (largest difference "
                     f"{worst:.3g} at random parameter values)", stated, computed)


def compare_numeric(name: str, stated: Any, computed: Any, *, rtol: float = NUMERIC_RTOL,
                    atol: float = NUMERIC_ATOL, what: str = "") -> Reference:
    """Compare stated numbers with computed ones within hand-calculation tolerances."""
    a = np.atleast_1d(np.asarray(stated, dtype=float))
    b = np.atleast_1d(np.asarray(computed, dtype=float))
    label = what or key_label(name)
    if a.shape != b.shape:
        return Reference(name, False, f"{label}: stated shape {a.shape} differs from computed "
                         f"{b.shape}", stated, computed)
    close = np.isclose(a, b, rtol=rtol, atol=atol)
    if close.all():
        return Reference(name, True, f"{label}: agrees with armkit "
                         f"({_fmt(b)})", stated, computed)
    k = int(np.argmax(~close.ravel()))
    index = np.unravel_index(k, a.shape)
    at = "" if a.size == 1 else f" entry {tuple(int(i) + 1 for i in index)}"
    return Reference(name, False, f"{label}{at}: stated {a.flat[k]:.6g}, armkit computes "
                     f"{b.flat[k]:.6g} (full value {_fmt(b)})", stated, computed)


def compare_claim(name: str, stated: Any, computed: Any, *, what: str = "", why: str = ""
                  ) -> Reference:
    """Compare a stated boolean or categorical claim with armkit's."""
    agrees = stated == computed
    label = what or key_label(name)
    text = f"{label}: stated {_claim_text(stated)}, armkit finds {_claim_text(computed)}"
    if why:
        text += f" — {why}"
    return Reference(name, bool(agrees), text, stated, computed)


def _claim_text(value: Any) -> str:
    """``yes``/``no`` for booleans, ``FBL, GLB`` for lists, the value's text otherwise."""
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (list, tuple)):
        return ", ".join(_claim_text(v) for v in value)
    return str(value)


def _fmt(values: np.ndarray) -> str:
    """Numbers as inline math: a scalar, or a vector/matrix (4 significant digits)."""
    if values.size == 1:
        return f"{values.flat[0]:.6g}"
    return f"${numbers_tex(values)}$"
