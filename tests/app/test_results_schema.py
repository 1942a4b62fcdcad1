"""results.json has a published JSON Schema (``armkit/results.schema.json``).

``tests/conftest.py`` validates every payload the suite writes in-process; these tests check
the schema itself and one real run, written to disk by the command line.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

import armkit.app
from armkit.cli import main

SCHEMA = json.loads((Path(armkit.app.__file__).parent / "results.schema.json")
                    .read_text(encoding="utf-8"))
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "specs" / "planar_2r.toml"


def test_the_schema_is_a_valid_json_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


def test_a_solved_spec_gives_a_results_json_that_the_schema_accepts(tmp_path, capsys):
    assert main(["solve", str(EXAMPLE), "-o", str(tmp_path / "out")]) == 0
    payload = json.loads((tmp_path / "out" / "results.json").read_text(encoding="utf-8"))
    jsonschema.validate(payload, SCHEMA)
    problem = payload["problems"][0]
    assert payload["quick"] is False and payload["created"].endswith("+00:00")
    assert problem["status"] == "solved" and problem["seconds"] >= 0
    reference = {r["name"]: r for r in problem["references"]}["skew_check"]
    assert reference["stated"] is True and reference["computed"] is True


def test_the_schema_refuses_a_problem_without_its_status():
    payload = {"armkit": "0", "created": "2026-12-18T00:00:00+00:00", "quick": False,
               "problems": [{"id": "a", "kind": "dynamics", "title": "t", "spec": "s",
                             "results": {}, "findings": [], "references": [], "seconds": 1.0,
                             "quick": False, "figures": []}]}
    with pytest.raises(jsonschema.ValidationError, match="status"):
        jsonschema.validate(payload, SCHEMA)


def test_non_finite_results_are_undefined_never_numbers():
    """inf, nan and SymPy's oo/zoo become "undefined"; finite values and words stay."""
    import numpy as np
    import sympy as sp

    from armkit.results import ProblemResult, mark_non_finite

    results = {"ok": np.array([1.0, 2.0]), "eig": np.array([0.3, np.inf]), "n": 3,
               "word": "inf-norm", "flag": True, "sym": sp.oo, "zoo": sp.zoo / 2,
               "expr": sp.Symbol("a") + 1, "rows": [{"x": 1.0, "y": float("nan")}],
               "nested": {"deep": {"v": [1.0, -np.inf]}, "w": 2.5}}
    marked, names = mark_non_finite(results)
    assert names == ["eig", "sym", "zoo", "rows[0].y", "nested.deep.v"]
    assert marked["eig"] == marked["sym"] == marked["rows"][0]["y"] == "undefined"
    assert marked["nested"] == {"deep": {"v": "undefined"}, "w": 2.5}
    assert marked["ok"] is results["ok"] and marked["expr"] == results["expr"]
    exported = json.dumps(ProblemResult("p", "k", "t", "s", results=marked).to_json())
    assert '"inf"' not in exported and '"nan"' not in exported and "Infinity" not in exported


def test_a_large_symbolic_value_is_exported_in_stored_order_and_reads_back_equal():
    import sympy as sp

    from armkit.results import STORED_ORDER_OPS, symbolic_json
    from armkit.symbolic.budgets import operation_count

    q = sp.symbols("q1:7")
    big = sp.Add(*[sp.Rational(k, 7) * sp.cos(q[k % 6] + k * q[(k + 1) % 6]) * q[k % 5]
                   for k in range(1, 300)])
    small = q[0] + 2 * q[1]
    assert operation_count(big) > STORED_ORDER_OPS >= operation_count(small)
    for value in (big, sp.ImmutableMatrix([[big, small]]), small):
        text = symbolic_json(value)["sympy"]
        back = sp.sympify(text, locals={s.name: s for s in q} | {"Matrix": sp.ImmutableMatrix})
        assert back == value
    assert symbolic_json(small)["sympy"] == "q1 + 2*q2"  # small values print sorted
