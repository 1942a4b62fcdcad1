r"""Textbook LaTeX: ``sin(q1 + q2)`` prints as :math:`s_{12}`, ``dq1`` as :math:`\dot q_1`.

The shorthand applies when the argument of ``sin``/``cos`` is a plain sum of joint
variables ``q1 .. q9`` (each with coefficient one), as in De Luca's lecture slides and
Siciliano et al.; any other argument prints normally.
"""

from __future__ import annotations

import re
from typing import Callable

import numpy as np
import sympy as sp
from sympy.printing.latex import LatexPrinter

from armkit.symbolic.printed import remembered_text

_JOINT = re.compile(r"^q(\d+)$")
_DOT = re.compile(r"^(d{1,2})q(\d+)$")
_INDEXED = re.compile(r"^([A-Za-z]+?)_?(\d+)$")


def _joint_index(symbol: sp.Basic) -> int | None:
    if isinstance(symbol, sp.Symbol):
        match = _JOINT.match(symbol.name)
        if match:
            return int(match.group(1))
    return None


def joint_sum_indices(argument: sp.Basic) -> list[int] | None:
    """Return the joint indices of a plain sum ``q_i + q_j + ...``, else ``None``.

    Examples
    --------
    >>> q1, q2 = sp.symbols("q1 q2")
    >>> joint_sum_indices(q1 + q2)
    [1, 2]
    >>> joint_sum_indices(2 * q1) is None
    True
    """
    terms = sp.Add.make_args(argument)
    indices = [_joint_index(t) for t in terms]
    if any(i is None for i in indices):
        return None
    return sorted(i for i in indices if i is not None)


class TextbookLatexPrinter(LatexPrinter):
    """A SymPy LaTeX printer with robotics shorthand for trigonometric terms."""

    def _print_Function(self, expr, exp=None):  # noqa: D102 - SymPy printer hook
        name = type(expr).__name__
        if name in ("sin", "cos") and len(expr.args) == 1:
            indices = joint_sum_indices(expr.args[0])
            if indices and max(indices) <= 9:
                base = ("s" if name == "sin" else "c") + "_{" + "".join(map(str, indices)) + "}"
                return f"{base}^{{{exp}}}" if exp else base
        return super()._print_Function(expr, exp)

    def _print_sign(self, expr, exp=None):  # noqa: D102 - SymPy printer hook
        base = rf"\mathrm{{sgn}}\left({self._print(expr.args[0])}\right)"
        return f"{base}^{{{exp}}}" if exp else base

    def _print_Symbol(self, expr, style="plain"):  # noqa: D102 - SymPy printer hook
        match = _DOT.match(expr.name)
        if match:
            accent = r"\dot" if len(match.group(1)) == 1 else r"\ddot"
            return f"{accent}{{q}}_{{{match.group(2)}}}"
        return super()._print_Symbol(expr, style=style)


def latex(expr: sp.Basic | sp.MatrixBase, **settings) -> str:
    r"""Return textbook LaTeX for a SymPy expression or matrix.

    Examples
    --------
    >>> q1, q2, a2 = sp.symbols("q1 q2 a2")
    >>> latex(a2 * sp.cos(q2) + sp.sin(q1 + q2))
    'a_{2} c_{2} + s_{12}'
    >>> latex(sp.Symbol("dq1"))
    '\\dot{q}_{1}'
    >>> latex(sp.pi * q1)
    '\\pi q_{1}'
    """
    settings.setdefault("mat_delim", "(")
    try:
        key = (expr, tuple(sorted(settings.items())))
        found = _PRINTED.get(key)
    except TypeError:  # a mutable matrix or unhashable settings: print it
        return _print(expr, settings)
    if found is None:
        found = _print(expr, settings)
        if len(_PRINTED) >= _PRINTED_MAX:
            _PRINTED.clear()
        _PRINTED[key] = found
    return found


def _print(expr: sp.Basic | sp.MatrixBase, settings: dict) -> str:
    """Print ``expr``; a large one is kept on disk (:mod:`armkit.symbolic.printed`)."""
    return remembered_text("latex", expr, lambda: TextbookLatexPrinter(settings).doprint(expr),
                           repr(sorted(settings.items(), key=lambda kv: kv[0])))


_PRINTED: dict = {}
_PRINTED_MAX = 2048
"""LaTeX already printed, per (immutable) value and settings: a result is printed for
results.json, the HTML and the Markdown report, once."""


def matrix_latex(matrix: sp.MatrixBase, entry: Callable[[sp.Basic], str] | None = None) -> str:
    r"""Return textbook LaTeX of a matrix, each entry printed by ``entry``.

    The layout is that of :func:`latex` on a matrix of up to 10 columns (round brackets,
    ``matrix`` environment); ``entry`` (default :func:`latex`) lets a caller print the
    entries its own way, e.g. in its own term order.

    Examples
    --------
    >>> q1 = sp.Symbol("q1")
    >>> M = sp.Matrix([[sp.cos(q1), 0], [1, q1]])
    >>> matrix_latex(M)
    '\\left(\\begin{matrix}c_{1} & 0\\\\1 & q_{1}\\end{matrix}\\right)'
    >>> matrix_latex(M) == latex(M)
    True
    """
    show = entry if entry is not None else latex
    rows = [" & ".join(show(e) for e in matrix.row(i)) for i in range(matrix.rows)]
    return r"\left(\begin{matrix}" + r"\\".join(rows) + r"\end{matrix}\right)"


def inline(expr: sp.Basic | sp.MatrixBase) -> str:
    r"""Return ``$...$``: an expression as inline math for reader-facing text.

    Findings and reference details are Markdown with TeX math (MathML in the HTML
    report, LaTeX in ``report.md``), so formulas in them are written this way, never as
    Python text (``q2**2``).

    Examples
    --------
    >>> inline(sp.Symbol("q2") ** 2 / 2)
    '$\\frac{q_{2}^{2}}{2}$'
    """
    return f"${latex(expr)}$"


def equation(lhs: sp.Basic | sp.MatrixBase, rhs: sp.Basic | sp.MatrixBase | int = 0,
             relation: str = "=") -> str:
    r"""Return ``$lhs = rhs$`` (or another ``relation``: ``"<"``, ``r"\ne"``, ...).

    Examples
    --------
    >>> equation(sp.Symbol("d2") + sp.Symbol("q2"))
    '$d_{2} + q_{2} = 0$'
    """
    return f"${latex(lhs)} {relation} {latex(sp.sympify(rhs))}$"


def number_tex(value: float, digits: int = 4) -> str:
    r"""Return one number as LaTeX with ``digits`` significant digits (``10^{k}`` exponents).

    Examples
    --------
    >>> number_tex(1.5e-7)
    '1.5 \\cdot 10^{-7}'
    >>> number_tex(-0.0)
    '0'
    """
    text = f"{float(value):.{digits}g}"
    if text in ("-0", "0"):
        return "0"
    if text in ("inf", "-inf", "nan"):
        return {"inf": r"\infty", "-inf": r"-\infty", "nan": r"\text{nan}"}[text]
    if "e" in text:
        mantissa, exponent = text.split("e")
        return rf"{mantissa} \cdot 10^{{{int(exponent)}}}"
    return text


def numbers_tex(value, digits: int = 4) -> str:
    r"""Return numbers as LaTeX: a scalar, a column for a vector, a ``pmatrix`` for a matrix.

    A 1 × 1 array prints as its scalar.

    Examples
    --------
    >>> numbers_tex([[6.875, -0.5], [-0.5, 0.5]])
    '\\begin{pmatrix}6.875 & -0.5 \\\\ -0.5 & 0.5\\end{pmatrix}'
    >>> numbers_tex([[2.0]])
    '2'
    """
    array = np.asarray(value, dtype=float)
    if array.size == 1:
        return number_tex(array.reshape(-1)[0], digits)
    if array.ndim == 1:
        array = array.reshape(-1, 1)
    body = r" \\ ".join(" & ".join(number_tex(x, digits) for x in row) for row in array)
    return rf"\begin{{pmatrix}}{body}\end{{pmatrix}}"
