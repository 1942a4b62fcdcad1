"""What a reader sees: names in words, the differences first, no repeats, plain terminal text."""

from __future__ import annotations

import numpy as np
import sympy as sp

from armkit.report.document import difference, disagreements, reader_findings
from armkit.report.html import render_html
from armkit.report.labels import label
from armkit.report.markdown import render_markdown
from armkit.report.terminal import plain_math, print_differences
from armkit.report.values import value_html, value_markdown
from armkit.results import ProblemResult, Reference

q1, q2, m = sp.symbols("q1 q2 m")


def _result() -> ProblemResult:
    refs = [Reference("M_value", False, "stated $6.625$, computed $6.875$: the term $I_1$ is "
                      "missing", np.array([[6.625]]), np.array([[6.875]])),
            Reference("T2", False, "T2 differs", m * sp.sin(q1) ** 2,
                      m * sp.sin(q1) ** 2 + m * sp.cos(q1) ** 2),
            Reference("J", True, "identical", q1, q1)]
    return ProblemResult(id="ex3", kind="cartesian-inertia", title="RP", spec="ex3.toml",
                         results={"path_error_rms": 0.5, "Mp_value": sp.Matrix([[q2]])},
                         references=refs,
                         findings=["Reference M_value: DISAGREES - stated $6.625$, computed "
                                   "$6.875$: the term $I_1$ is missing", "A new fact."])


def test_keys_are_named_in_words_with_units_or_by_their_symbol():
    assert label("path_error_rms") == "path error RMS [m]"
    assert label("completion_time") == "completion time [s]"
    assert label("Mp_value") == "$M_p(q^*)$"
    assert label("Mp12") == "$M_{p,12}$"
    assert label("detJ_meaning") == "meaning of the determinant"
    assert label("M", symbols=False) == "M"  # nested keys keep their meaning
    assert "_" not in label("some_new_key_max")


def test_disagreements_are_listed_first_with_stated_computed_and_why(tmp_path):
    result = _result()
    assert [ref.name for _, ref in disagreements([result])] == ["M_value", "T2"]
    page = render_html([result], tmp_path)
    assert page.index('id="differences"') < page.index('id="introduction"')
    summary = page[page.index('id="differences"'):page.index('id="introduction"')]
    assert summary.count('<li class="difference">') == 2 and "the term" in summary
    text = render_markdown([result], tmp_path)
    assert text.index("## Where the stated solution differs") < text.index("## About this")
    assert "| [ex3](#ex3-rp) | $M_p(q^*)$" not in text  # the summary names the answer
    assert "| [ex3](#ex3-rp) | $M(q^*)$ | 6.625 | 6.875 |" in text
    assert "path error RMS [m]" in text and "`path_error_rms`" not in text


def test_findings_do_not_repeat_reference_cards():
    assert reader_findings(_result()) == ["A new fact."]


def test_a_1x1_matrix_reads_as_its_scalar():
    assert value_markdown(sp.Matrix([[q2]])) == "$q_{2}$"
    assert value_markdown(np.array([[2.5]])) == "2.5"
    assert "<mtable" not in value_html(sp.Matrix([[q2]]))


def test_the_card_difference_folds_pythagoras():
    assert difference(m * sp.sin(q1) ** 2, m * sp.sin(q1) ** 2 + m * sp.cos(q1) ** 2) == \
        m * sp.cos(q1) ** 2
    assert difference(np.array([[6.625]]), np.array([[6.875]])) == 0.25
    assert difference(True, False) is None


def test_the_terminal_lists_the_differences_in_plain_text():
    from rich.console import Console

    console = Console(width=200, record=True)
    print_differences([_result()], console)
    text = console.export_text()
    assert "Where the stated solution differs (2):" in text
    assert "ex3 M(q^*): stated 6.625, computed 6.875 — stated 6.625" in text
    assert plain_math(r"$\frac{\dot{q}_{1}^{2}}{2}$") == "(q̇1²)/(2)"


def test_a_superscript_on_a_matrix_is_a_superscript():
    """A pmatrix raised to -1: the <msup> holds the matrix and the exponent, nothing else."""
    import re

    from armkit.report.mathml import to_mathml

    markup = to_mathml(r"\begin{pmatrix}A \\ D\end{pmatrix}^{-1}")
    inner = markup[markup.index("<msup>") + len("<msup>"):markup.rindex("</msup>")]
    depth, children = 0, 0
    for tag in re.finditer(r"<(/?)(\w+)[^>]*?(/?)>", inner):
        closing, self_closing = tag.group(1), tag.group(3)
        if not closing and depth == 0:
            children += 1
        depth += 0 if self_closing else (-1 if closing else 1)
    assert children == 2, markup
