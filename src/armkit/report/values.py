r"""Result values rendered for the report: SymPy as math, numbers, matrices, nested tables.

Two renderers share one reading of a value (:func:`classify`):
:func:`value_html` (MathML, nested ``<table>``) and :func:`value_markdown` (``$...$``
math; nested mappings are flattened to dotted names by :func:`flatten`).

Examples
--------
>>> format_number(0.285714285714)
'0.285714'
>>> matrix_latex([[1, 0.5], [0, -2]])
'\\begin{pmatrix}1 & 0.5 \\\\ 0 & -2\\end{pmatrix}'
>>> flatten({"a": {"b": 1, "c": 2}, "d": 3})
[('a.b', 1), ('a.c', 2), ('d', 3)]
"""

from __future__ import annotations

import dataclasses
import html
import math
from typing import Any, Mapping

import numpy as np
import sympy as sp

from armkit.report.labels import label
from armkit.report.markup import inline_html
from armkit.report.mathml import to_mathml
from armkit.symbolic.budgets import operation_count
from armkit.symbolic.latex import latex

MAX_MATRIX = 8        # largest number of rows/columns shown as a matrix
MAX_LIST = 12         # longest list shown in full
LONG_LATEX = 3000     # longer formulas are folded in a <details> element
MAX_OPERATIONS = 6000  # larger SymPy values are not printed (as in results.json)


def format_number(value: float | int, digits: int = 6) -> str:
    """Format a number with ``digits`` significant digits (``-0`` shows as ``0``)."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (complex, np.complexfloating)):
        z = complex(value)
        if z.imag == 0:
            return format_number(z.real, digits)
        sign = "+" if z.imag >= 0 else "-"
        return f"{format_number(z.real, digits)} {sign} {format_number(abs(z.imag), digits)}i"
    v = float(value)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    text = f"{v:.{digits}g}"
    return "0" if text in ("-0", "0") else text


def _number_latex(value: Any) -> str:
    text = format_number(value)
    if text in ("inf", "-inf"):
        return text.replace("inf", r"\infty")
    if text == "nan":
        return r"\text{nan}"
    if "e" in text and "i" not in text:
        mantissa, exponent = text.split("e")
        return rf"{mantissa} \cdot 10^{{{int(exponent)}}}"
    return text


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, complex, np.number)) and not isinstance(
        value, (bool, np.bool_))


def _numeric_array(value: Any) -> np.ndarray | None:
    """Return a 1-D or 2-D numeric array for a list/array of numbers, else ``None``."""
    if isinstance(value, np.ndarray):
        array = value
    elif isinstance(value, (list, tuple)) and value:
        try:
            array = np.asarray(value)
        except (ValueError, TypeError):
            return None
    else:
        return None
    if array.dtype.kind not in "iufc" or array.ndim not in (1, 2) or array.size == 0:
        return None
    return array


def matrix_latex(rows: Any) -> str:
    """Return a ``pmatrix`` for a 2-D (or column for a 1-D) array of numbers."""
    array = np.asarray(rows)
    if array.ndim == 1:
        array = array.reshape(-1, 1)
    body = r" \\ ".join(" & ".join(_number_latex(x) for x in row) for row in array)
    return rf"\begin{{pmatrix}}{body}\end{{pmatrix}}"


def _plain(value: Any) -> Any:
    """Turn records into mappings (NamedTuple, dataclass) and leave the rest."""
    if hasattr(value, "_asdict"):
        return value._asdict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    return value


def classify(value: Any) -> tuple[str, Any]:
    """Return ``(form, payload)``: how a value is shown.

    Forms: ``"none"``, ``"bool"``, ``"number"``, ``"text"``, ``"math"`` (payload: LaTeX),
    ``"array"`` (payload: a numeric array), ``"mapping"``, ``"records"`` (a list of
    mappings), ``"list"``.
    """
    value = _plain(value)
    if value is None:
        return "none", None
    if isinstance(value, (bool, np.bool_)):
        return "bool", bool(value)
    if _is_number(value):
        return "number", value
    if isinstance(value, str):
        return "text", value
    if isinstance(value, sp.MatrixBase) and value.shape == (1, 1):
        return classify(value[0, 0])  # a 1 x 1 matrix reads as its scalar
    if isinstance(value, (sp.MatrixBase, sp.Basic)):
        if isinstance(value, sp.Basic) and value.is_number and not value.free_symbols:
            if value.is_Integer:
                return "number", int(value)
            if value.is_Float:
                return "number", float(value)
        operations = operation_count(value)
        if operations > MAX_OPERATIONS:
            return "text", (f"(symbolic value of {operations} operations, too large to print: "
                            "see its sympy form in results.json)")
        return "math", latex(value)
    if isinstance(value, Mapping):
        if set(value) == {"sympy", "latex"} and isinstance(value.get("latex"), str):
            return "math", value["latex"]
        return "mapping", value
    array = _numeric_array(value)
    if array is not None:
        if array.size == 1:
            return "number", array.reshape(-1)[0].item()
        return "array", array
    if isinstance(value, np.ndarray):
        return "list", value.tolist()
    if isinstance(value, (list, tuple, set, frozenset)):
        items = [_plain(v) for v in value]
        if items and all(isinstance(v, Mapping) for v in items):
            return "records", items
        return "list", items
    return "text", str(value)


# -------------------------------------------------------------------------------------------
# HTML
# -------------------------------------------------------------------------------------------
def _math_html(tex: str, display: bool = False) -> str:
    if len(tex) > LONG_LATEX:  # folded, shown as display math only (converted once)
        return (f'<details class="long-math"><summary>long expression ({len(tex)} characters '
                f'of LaTeX)</summary><div class="math-display">{to_mathml(tex, True)}</div>'
                "</details>")
    return to_mathml(tex, display=display)


def _array_html(array: np.ndarray) -> str:
    if array.ndim == 1 and array.size > MAX_LIST:
        head = ", ".join(format_number(x) for x in array[:6])
        tail = ", ".join(format_number(x) for x in array[-2:])
        return (f'<span class="array-summary">[{head}, …, {tail}] '
                f"({array.size} values, min {format_number(np.min(array.real))}, "
                f"max {format_number(np.max(array.real))})</span>")
    if array.ndim == 2 and max(array.shape) > MAX_MATRIX:
        return (f'<span class="array-summary">array of shape {array.shape[0]} × '
                f"{array.shape[1]}, min {format_number(np.min(array.real))}, "
                f"max {format_number(np.max(array.real))}</span>")
    return to_mathml(matrix_latex(array))


_SCALARS = ("none", "bool", "number", "text", "math")


def grid(payload: Any) -> tuple[dict[str, dict[str, Any]], list[str]] | None:
    """Return ``(columns, row names)`` for a table of a mapping of mappings, else ``None``.

    Applies to two or more mappings whose values are all scalars (numbers, booleans,
    text, formulas), such as metrics per controller.
    """
    payload = _plain(payload)
    if not isinstance(payload, Mapping) or len(payload) < 2 or not all(
            isinstance(_plain(v), Mapping) and _plain(v) for v in payload.values()):
        return None
    inner = {str(k): {str(a): b for a, b in _plain(v).items()} for k, v in payload.items()}
    rows: list[str] = []
    for mapping in inner.values():
        rows += [name for name in mapping if name not in rows]
    if any(classify(v)[0] not in _SCALARS for m in inner.values() for v in m.values()):
        return None
    return inner, rows


def _grid_html(payload: Mapping, depth: int) -> str:
    """Return a mapping of mappings of scalars as one table, or ``""``."""
    found = grid(payload)
    if found is None:
        return ""
    inner, rows = found
    head = "<th></th>" + "".join(f'<th scope="col">{key_html(c)}</th>' for c in inner)
    body = "".join(
        f'<tr><th scope="row">{key_html(r)}</th>'
        + "".join(f"<td>{value_html(m.get(r), depth + 1) if r in m else ''}</td>"
                  for m in inner.values()) + "</tr>" for r in rows)
    return (f'<table class="grid nested"><thead><tr>{head}</tr></thead><tbody>{body}</tbody>'
            "</table>")


def key_html(key: Any, symbols: bool = False) -> str:
    """Return a result key's reader-facing name (:func:`label`), the key as its tooltip.

    ``symbols``: name formula keys by their symbol (top-level results and references).
    """
    parts = str(key).split(".")
    shown = " · ".join(inline_html(label(part, symbols and i == 0))
                       for i, part in enumerate(parts))
    return f'<span class="key" title="{html.escape(str(key), quote=True)}">{shown}</span>'


def key_markdown(dotted: str, symbols: bool = False) -> str:
    """Return the reader-facing name of a dotted key (``a.b`` -> ``label(a) · label(b)``)."""
    return " · ".join(md_cell(label(part, symbols and i == 0))
                      for i, part in enumerate(str(dotted).split(".")))


def value_html(value: Any, depth: int = 0) -> str:
    """Return HTML for one result value (recursing into mappings and lists)."""
    form, payload = classify(value)
    if form == "none":
        return '<span class="none">—</span>'
    if form == "bool":
        word = "yes" if payload else "no"
        return f'<span class="bool bool-{word}">{word}</span>'
    if form == "number":
        return f'<span class="number">{html.escape(format_number(payload))}</span>'
    if form == "text":
        return inline_html(payload)
    if form == "math":
        return _math_html(payload)
    if form == "array":
        return _array_html(payload)
    if form == "mapping":
        if depth > 6:
            return html.escape(str(payload))
        grid = _grid_html(payload, depth)
        if grid:
            return grid
        rows = "".join(
            f'<tr><th scope="row">{key_html(k)}</th><td>{value_html(v, depth + 1)}</td>'
            "</tr>" for k, v in payload.items())
        return f'<table class="kv nested">{rows}</table>'
    if form == "records":
        columns: list[str] = []
        for record in payload:
            columns += [str(k) for k in record if str(k) not in columns]
        head = "".join(f'<th scope="col">{key_html(c)}</th>' for c in columns)
        body = ""
        for record in payload[:50]:
            by_name = {str(k): v for k, v in record.items()}
            cells = "".join(f"<td>{value_html(by_name.get(c), depth + 1)}</td>" for c in columns)
            body += f"<tr>{cells}</tr>"
        more = (f'<p class="more">… and {len(payload) - 50} more rows</p>'
                if len(payload) > 50 else "")
        return (f'<table class="records"><thead><tr>{head}</tr></thead><tbody>{body}</tbody>'
                f"</table>{more}")
    items = payload if len(payload) <= MAX_LIST * 4 else payload[:MAX_LIST * 4]
    if items and all(classify(v)[0] in ("math", "array", "number") for v in items):
        # a list of formulas or vectors: side by side, wrapping, like (v1, v2, ...)
        cells = "".join(f'<span class="math-item">{value_html(v, depth + 1)}</span>'
                        for v in items)
        extra = ("" if items is payload
                 else f"<span>… and {len(payload) - len(items)} more</span>")
        return f'<div class="math-list">{cells}{extra}</div>'
    if items and all(isinstance(v, str) and len(v) <= 24 for v in items):
        # short words (names, labels): one line, comma separated
        return '<span class="word-list">' + ", ".join(inline_html(v) for v in payload) + "</span>"
    more = "" if items is payload else f"<li>… and {len(payload) - len(items)} more</li>"
    return ('<ul class="value-list">' + "".join(f"<li>{value_html(v, depth + 1)}</li>"
                                                  for v in items) + more + "</ul>")


# -------------------------------------------------------------------------------------------
# Markdown
# -------------------------------------------------------------------------------------------
def flatten(value: Mapping, prefix: str = "") -> list[tuple[str, Any]]:
    """Flatten nested mappings into ``(dotted.name, leaf value)`` pairs."""
    pairs: list[tuple[str, Any]] = []
    for key, item in value.items():
        name = f"{prefix}{key}"
        item = _plain(item)
        if isinstance(item, Mapping) and not (set(item) == {"sympy", "latex"}):
            pairs += flatten(item, name + ".") if item else [(name, "{}")]
        else:
            pairs.append((name, item))
    return pairs


def md_math(tex: str) -> str:
    """Inline Markdown math, safe inside a table cell."""
    tex = " ".join(tex.split())
    return "$" + tex.replace("|", r"\vert ") + "$"


def md_cell(text: str) -> str:
    """Make text safe for one Markdown table cell."""
    return text.replace("|", r"\|").replace("\n", "<br>")


def value_markdown(value: Any, depth: int = 0) -> str:
    """Return Markdown (one line, table-cell safe) for one result value."""
    form, payload = classify(value)
    if form == "none":
        return "—"
    if form == "bool":
        return "yes" if payload else "no"
    if form == "number":
        return format_number(payload)
    if form == "text":
        return md_cell(payload)
    if form == "math":
        if len(payload) > LONG_LATEX:
            return f"(long expression, {len(payload)} characters of LaTeX: see index.html)"
        return md_math(payload)
    if form == "array":
        array = payload
        if (array.ndim == 1 and array.size > MAX_LIST) or (
                array.ndim == 2 and max(array.shape) > MAX_MATRIX):
            return (f"array of {array.size} values, min {format_number(np.min(array.real))}, "
                    f"max {format_number(np.max(array.real))}")
        return md_math(matrix_latex(array))
    if form == "mapping":
        return "; ".join(f"{key_markdown(k)}: {value_markdown(v, depth + 1)}"
                         for k, v in flatten(payload))
    if form == "records":
        return "<br>".join(
            "; ".join(f"{key_markdown(k)}: {value_markdown(v, depth + 1)}"
                      for k, v in record.items())
            for record in payload[:50])
    return ", ".join(value_markdown(v, depth + 1) for v in payload[:MAX_LIST * 4])
