"""Printed forms of large expressions: structural digests, kept on disk by content."""

from __future__ import annotations

import sympy as sp

from armkit.symbolic import printed
from armkit.symbolic.latex import TextbookLatexPrinter, latex
from armkit.symbolic.printed import MIN_NODES, expression_digest, remembered_text


def large(offset: int = 0) -> sp.Expr:
    q = sp.symbols("q1:7", real=True)
    return sp.Add(*[sp.Float(0.1 * k + offset, 17) * sp.cos(q[k % 6]) * sp.sin(q[k // 6 % 6])
                    * q[(k + 1) % 6] ** (1 + k // 36) for k in range(120)])


def test_digests_follow_the_structure():
    x = sp.Symbol("x")
    assert expression_digest(x + 1) == expression_digest(1 + x)
    assert expression_digest(sp.Matrix([x])) == expression_digest(sp.Matrix([x]))
    distinct = [x + 1, x + 2, sp.Symbol("x", real=True) + 1, sp.Float(0.5, 15) * x,
                sp.Float(0.5, 30) * x, sp.Rational(1, 2) * x, sp.Matrix([x + 1]),
                sp.ImmutableMatrix([x + 1]), sp.Matrix([[x + 1, 0]])]
    digests = {expression_digest(v)[0] for v in distinct}
    assert len(digests) == len(distinct)
    assert expression_digest(object()) is None


def test_large_values_are_printed_once_and_read_back(tmp_path, monkeypatch):
    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    value = large()
    assert expression_digest(value)[1] >= MIN_NODES
    calls = []

    def compute():
        calls.append(1)
        return sp.sstr(value)

    first = remembered_text("sstr", value, compute)
    again = remembered_text("sstr", large(), compute)  # an equal value built again
    assert first == again == sp.sstr(value) and len(calls) == 1
    remembered_text("sstr", large(1), compute)  # another value: printed
    remembered_text("sstr", value, compute, "other settings")
    assert len(calls) == 3
    small = sp.Symbol("y") + 1
    remembered_text("sstr", small, lambda: "y + 1")
    assert len(list((tmp_path / "printed").glob("*.pickle"))) == 3  # the small one not kept


def test_latex_read_back_is_what_the_printer_gives(tmp_path, monkeypatch):
    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    value = large(2)
    direct = TextbookLatexPrinter({"mat_delim": "("}).doprint(value)
    assert latex(value) == direct
    monkeypatch.setattr(printed, "_DIGESTS", {})  # as in a new process
    assert remembered_text("latex", value, lambda: "recomputed",
                           repr(sorted({"mat_delim": "("}.items()))) == direct
