"""The Markdown-with-math subset (statements, step texts, captions) and value rendering."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.report.markup import block_html, inline_html, split_math
from armkit.report.mathml import to_mathml
from armkit.report.values import classify, flatten, format_number, value_html, value_markdown


def test_split_math_finds_inline_display_and_escaped_dollars():
    parts = list(split_math(r"cost \$3, $a_1$ and $$\frac{1}{2}$$ end $ unclosed"))
    assert parts == [("text", "cost $3, "), ("inline", "a_1"), ("text", " and "),
                     ("display", r"\frac{1}{2}"), ("text", " end $ unclosed")]


def test_display_math_over_several_lines_becomes_one_block():
    html = block_html("Text before\n\n$$\n\\begin{aligned} a &= b \\\\ c &= d \\end{aligned}"
                      "\n$$\n\nafter")
    assert html.count('<div class="math-display"><math') == 1
    assert 'display="block"' in html
    assert html.startswith("<p>Text before</p>") and html.endswith("<p>after</p>")


def test_html_in_text_is_escaped_except_sup_sub_br():
    html = inline_html('<script>alert(1)</script> x<sup>1</sup> <img src="http://e/x">')
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert "<img" not in html
    assert "<sup>1</sup>" in html


def test_program_text_keeps_its_stars():
    text = "J x = Matrix([[0, 2*lambda*(Z1*Z2 + Z1*Z3)*(Z1*v3)/(3*Z1**2*Z2**2)]])"
    assert inline_html(text) == text
    assert inline_html("a*b*c and x**2 but *this* and **that**.") == (
        "a*b*c and x**2 but <em>this</em> and <strong>that</strong>.")


def test_emphasis_code_headings_and_lists():
    html = block_html("# Exercise #3\n\nA **bold** and *italic* `code`.\n\n1. one\n2. two $x$\n\n"
                      "- a\n  continued\n- b\n\n---")
    assert '<h4 class="statement-heading">Exercise #3</h4>' in html
    assert "<strong>bold</strong>" in html and "<em>italic</em>" in html
    assert "<code>code</code>" in html
    assert "<ol><li>one</li><li>two <math" in html
    assert "<ul><li>a continued</li><li>b</li></ul>" in html
    assert html.endswith("<hr>")


def test_pipe_tables():
    html = block_html("Results:\n| law | rate | note |\n|---|---:|---|\n| FBL | 91% | $x$ |\n"
                      "| GLB | 2 \\| 3 |\n\nafter")
    assert html.startswith("<p>Results:</p><div class=\"table-wrap\"><table class=\"text-table\">")
    assert '<th style="text-align:right">rate</th>' in html
    assert "<tr><td>FBL</td><td style=\"text-align:right\">91%</td><td><math" in html
    assert '<td style="text-align:right">2 | 3</td><td></td></tr>' in html  # padded row
    assert html.endswith("<p>after</p>")


def test_the_seed_statements_convert_without_fallback():
    text = (r"Derive the $2 \times 6$ *interaction matrix* $\mathbf{J}_b$, namely" "\n\n"
            r"$$\dot{\mathbf{b}} = \mathbf{J}_b \begin{pmatrix} \mathbf{V} \\ \boldsymbol{\Omega}"
            r" \end{pmatrix},$$" "\n\n"
            r"$$\mathbf{q}_d(t) = \begin{pmatrix} \frac{\pi}{2} + 3 \sin \frac{\pi t}{2} \\ "
            r"1 - \cos 2\pi t \end{pmatrix}, \quad \mathbf{K}_P = 100 \cdot I_{2 \times 2}$$")
    html = block_html(text)
    assert html.count("<math") == 4
    assert "tex-fallback" not in html


def test_unreadable_latex_falls_back_to_its_source():
    assert to_mathml(r"\frac{1}{") == r'<code class="tex-fallback">\frac{1}{</code>'
    assert to_mathml("   ") == ""


@pytest.mark.parametrize(("value", "form"), [
    (None, "none"), (True, "bool"), (np.bool_(False), "bool"), (3, "number"),
    (np.float64(0.5), "number"), ("text", "text"), (sp.Symbol("x") + 1, "math"),
    (sp.Integer(4), "number"), (sp.Matrix([[1, 2]]), "math"), ([1.0, 2.0], "array"),
    (np.eye(3), "array"), ({"a": 1}, "mapping"), ([{"a": 1}, {"a": 2}], "records"),
    (["x", 1], "list"), ({"sympy": "x", "latex": "x"}, "math"),
])
def test_classify(value, form):
    assert classify(value)[0] == form


def test_number_formatting():
    assert format_number(2 / 7) == "0.285714"
    assert format_number(-0.0) == "0"
    assert format_number(1e-20) == "1e-20"
    assert format_number(float("nan")) == "nan"
    assert format_number(3) == "3"
    assert format_number(1 + 2j) == "1 + 2i"


def test_values_in_html():
    q2 = sp.Symbol("q2")
    html = value_html({"M": sp.Matrix([[q2**2, 0], [0, 1]]), "ok": True, "v": [0.5, 0.25]})
    assert html.startswith('<table class="kv nested">')
    assert html.count("<math") == 2
    assert '<span class="bool bool-yes">yes</span>' in html
    assert value_html(["V_x", "V_y", "Omega_z"]) == (
        '<span class="word-list">V_x, V_y, Omega_z</span>')
    grid = value_html({"switching": {"success": 0.9, "ok": True}, "qp": {"success": 0.8}})
    assert grid.startswith('<table class="grid nested">')
    assert ('<th scope="col"><span class="key" title="switching">switching</span></th>'
            '<th scope="col"><span class="key" title="qp">qp</span></th>') in grid
    assert ('<tr><th scope="row"><span class="key" title="ok">ok</span></th>'
            '<td><span class="bool bool-yes">yes</span></td><td></td>' in grid)
    long = value_html(np.linspace(0, 1, 500))
    assert "500 values" in long and "<math" not in long


def test_huge_symbolic_values_are_not_printed(monkeypatch):
    import armkit.report.values as values

    monkeypatch.setattr(values, "MAX_OPERATIONS", 20)
    x = sp.Symbol("x")
    big = sp.Add(*[sp.sin(k * x) * x**k for k in range(1, 12)])
    assert "too large to print" in value_html(big)
    assert "<math" in value_html(sp.sin(x))


def test_a_long_formula_is_folded_and_converted_once(monkeypatch, tmp_path):
    import armkit.report.mathml as mathml
    import armkit.report.values as values

    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))  # nothing converted before
    mathml.to_mathml.cache_clear()
    calls = []
    convert = mathml.convert
    monkeypatch.setattr(mathml, "convert", lambda *a, **k: calls.append(a) or convert(*a, **k))
    x = sp.Symbol("x")
    long = sp.Add(*[sp.sin(k * x) * x**k for k in range(1, 120)])
    html = value_html(long)
    assert len(values.latex(long)) > values.LONG_LATEX
    assert html.startswith('<details class="long-math">') and html.count("<math") == 1
    assert 'display="block"' in html and len(calls) == 1


def test_values_in_markdown_are_one_table_safe_line():
    assert value_markdown(sp.Abs(sp.Symbol("x"))) == r"$\left\vert {x}\right\vert $"
    assert value_markdown("a | b") == r"a \| b"
    assert value_markdown(np.eye(2)) == r"$\begin{pmatrix}1 & 0 \\ 0 & 1\end{pmatrix}$"
    assert value_markdown({"a": {"b": True}}) == "a · b: yes"
    assert flatten({"c": {"s": {"rate": 1}}, "n": 2}) == [("c.s.rate", 1), ("n", 2)]
