"""A symbolic-only interaction-matrix problem: no [evaluate], a symbolic focal length.

The exam's Exercise 2 without [evaluate] (and without what needs it) solves through the
CLI, and its J equals, entry by entry, J of the full built-in spec (an independent read
and derivation); a symbolic λ stays in J as in the textbook point matrix; what needs
numbers is refused by check and solve at its line.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from sympy.parsing.sympy_parser import parse_expr

from armkit.cli import main
from armkit.kinds.interaction_matrix import read
from armkit.spec.builtin import resolve_builtin
from armkit.spec.document import load_spec

EX2 = (resolve_builtin("exam-2020-09-11/ex2") or [Path("missing")])[0]

POINT = """armkit = 1
kind = "interaction-matrix"
positive = ["lambda"]
[camera]
focal = "lambda"
[features]
points = 1
feature = "points"
"""


def run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


def without(text: str, *sections: str) -> str:
    """Return ``text`` without the tables ``[section]`` and ``[section.*]``."""
    out, skip = [], False
    for line in text.splitlines():
        if line.startswith("["):
            skip = line.strip("[]").split("]")[0].split(".")[0] in sections
        if not skip:
            out.append(line)
    return "\n".join(out) + "\n"


def symbolic_ex2() -> str:
    text = without(EX2.read_text(encoding="utf-8"), "evaluate", "servo")
    assert "nullity_at_least = 4\n" in text
    return text.replace("nullity_at_least = 4\n", "")


def solved(tmp_path: Path, text: str) -> dict:
    spec = tmp_path / "spec.toml"
    spec.write_text(text, encoding="utf-8")
    status, out, err = run(["check", str(spec)])
    assert status == 0 and out.startswith("ok: "), err
    status, out, err = run(["solve", str(spec), "-o", str(tmp_path / "out"), "--json-only"])
    assert status == 0 and out == "" and err == "", err
    problem = json.loads((tmp_path / "out" / "results.json").read_text())["problems"][0]
    assert problem["status"] == "solved" and problem["figures"] == []
    return problem


def matrix(value: dict) -> sp.Matrix:
    """Parse a results.json matrix back (names as plain symbols, ``lambda`` as ``lam``)."""
    return sp.Matrix(parse_expr(re.sub(r"\blambda\b", "lam", value["sympy"]), evaluate=True))


def by_name(expr: sp.Basic) -> sp.Basic:
    """Replace every symbol by a plain symbol of the same name (assumptions dropped)."""
    return expr.subs({s: sp.Symbol("lam" if s.name == "lambda" else s.name)
                      for s in expr.free_symbols})


def test_ex2_without_evaluate_gives_the_j_of_the_full_solve(tmp_path):
    problem = solved(tmp_path, symbolic_ex2())
    results = problem["results"]
    J = matrix(results["J"])
    full = read(load_spec(EX2))
    J_full = by_name(full.feature.interaction_matrix())  # what the full solve derives as J
    assert J.shape == J_full.shape == (2, 6)
    for a, b in zip(J, J_full, strict=True):
        assert sp.cancel(a - b) == 0, (a, b)
    assert results["evaluated"] is False and "J_value" not in results
    assert results["rank_generic"] == 2 and results["nullity_generic"] == 4
    assert "random" in results["rank_generic_method"]
    basis = [matrix(b) for b in results["null_basis_symbolic"]]
    assert len(basis) == 4
    for b in basis:  # each basis motion is in the null space identically
        assert (J * b).applyfunc(sp.cancel) == sp.zeros(2, 1)
    refs = {r["name"]: r["agrees"] for r in problem["references"]}
    assert refs["J"] is True
    assert refs["null_motions"] is False  # the seed's motions fail (the sign of V_y)


def test_a_symbolic_focal_stays_in_j_as_the_point_matrix(tmp_path):
    results = solved(tmp_path, POINT)["results"]
    J = matrix(results["J"])
    lam, u, v, Z = sp.symbols("lam u1 v1 Z1")
    expected = sp.Matrix([[-lam / Z, 0, u / Z, u * v / lam, -(lam**2 + u**2) / lam, v],
                          [0, -lam / Z, v / Z, (lam**2 + v**2) / lam, -u * v / lam, -u]])
    assert (J - expected).applyfunc(sp.cancel) == sp.zeros(2, 6)
    assert results["rank_generic"] == 2
    rng = np.random.default_rng(0)  # the symbolic basis annihilates J at random points
    for b in map(matrix, results["null_basis_symbolic"]):
        point = {lam: rng.uniform(1, 2), u: rng.uniform(-1, 1), v: rng.uniform(-1, 1),
                 Z: rng.uniform(1, 2)}
        assert np.abs(np.array((J * b).subs(point), dtype=float)).max() < 1e-12


def refused(tmp_path: Path, text: str, start: str, words: str) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text(text, encoding="utf-8")
    line = next(i for i, s in enumerate(text.splitlines(), 1) if s.startswith(start))
    for argv in (["check", str(spec)], ["solve", str(spec), "-o", str(tmp_path / "out")]):
        status, out, err = run(argv)
        assert status == 2, (status, out, err)
        assert re.search(rf"^error: {re.escape(str(spec))}:{line}: ", err, re.M), err
        assert words in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("extra", "start", "words"), [
    ("[servo]\ngain = 1.0\n", "[servo]", "needs [evaluate]"),
    ("[reference]\nrank = 2\n", "rank", "[reference] rank is stated at the evaluation point"),
    ("[reference]\nJ_value = [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]\n", "J_value",
     "needs [evaluate]"),
])
def test_what_needs_numbers_is_refused_without_evaluate(tmp_path, extra, start, words):
    refused(tmp_path, POINT + extra, start, words)


def test_a_shape_feature_needs_evaluate(tmp_path):
    text = POINT.replace('feature = "points"', 'feature = "line"')
    refused(tmp_path, text, "feature", "[evaluate]")


def test_numbers_asked_of_a_focal_without_value_are_refused(tmp_path):
    text = POINT + "[evaluate]\nu = [0.1]\nv = [0.2]\nZ = [1.0]\n"
    refused(tmp_path, text, "focal", "[params] lambda")
