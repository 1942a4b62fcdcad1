"""``check`` and ``solve`` agree: what check accepts solves, what one refuses both refuse.

A numeric request that needs a value the spec does not give is refused by both at the line
that asked for it (``FILE:LINE``, exit 2); a symbolic-only problem needs no ``[evaluate]``
and keeps its symbolic derivation. ``--json-only`` writes results.json and prints nothing.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import pytest

from armkit.cli import main
from armkit.spec.builtin import resolve_builtin

DYNAMICS = """armkit = 1
kind = "dynamics"
title = "2R with symbolic second link"
positive = ["l1", "l2", "d1", "d2", "m1", "m2", "I1", "I2"]

[robot]
gravity = [0, -9.81]

[[robot.planar]]
joint = "R"
length = "l1"
com = "d1"
mass = "m1"
inertia = "I1"

[[robot.planar]]
joint = "R"
length = "l2"
com = "d2"
mass = "m2"
inertia = "I2"

[params]
l1 = 1
d1 = 0.5
m1 = 2
I1 = 0.1
I2 = 0.1
d2 = 0.4

[evaluate]
q = [0.1, 0.2]
"""


EX3 = (resolve_builtin("exam-2020-09-11/ex3") or [Path("missing")])[0]


def run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


def line_of(text: str, start: str) -> int:
    """Return the 1-based number of the first line of ``text`` that starts with ``start``."""
    return next(i for i, line in enumerate(text.splitlines(), 1) if line.startswith(start))


def refused_at(argv: list[str], path: Path, line: int) -> str:
    status, out, err = run(argv)
    assert status == 2, (status, out, err)
    assert re.search(rf"^error: {re.escape(str(path))}:{line}: ", err, re.M), err
    assert "Traceback" not in err
    return err


def _without(text: str, section: str) -> str:
    """Return a spec's text without the table ``[section]`` (up to the next table)."""
    out, skip = [], False
    for line in text.splitlines():
        if line.startswith("["):
            skip = line.split("]")[0].strip("[") == section
        if not skip:
            out.append(line)
    return "\n".join(out) + "\n"


def test_a_dynamics_evaluation_with_symbolic_parameters_is_refused_by_both(tmp_path):
    spec = tmp_path / "dyn.toml"
    spec.write_text(DYNAMICS, encoding="utf-8")
    line = line_of(DYNAMICS, "[evaluate]")
    for argv in (["check", str(spec)], ["solve", str(spec), "-o", str(tmp_path / "out")]):
        err = refused_at(argv, spec, line)
        assert "needs numeric values for m2" in err and "[params]" in err
    assert not (tmp_path / "out").exists()


def test_a_stated_number_without_evaluation_point_is_refused_by_both(tmp_path):
    text = _without(EX3.read_text(encoding="utf-8"),
                    "evaluate")
    spec = tmp_path / "ci.toml"
    spec.write_text(text, encoding="utf-8")
    line = line_of(text, "M_value")
    for argv in (["check", str(spec)], ["solve", str(spec), "-o", str(tmp_path / "out")]):
        err = refused_at(argv, spec, line)
        assert "[evaluate] q" in err


@pytest.mark.slow
def test_a_symbolic_cartesian_inertia_problem_needs_no_evaluate(tmp_path):
    """Without [evaluate] and stated numbers: the symbolic derivation, no numbers."""
    text = EX3.read_text(encoding="utf-8")
    text = _without(_without(text, "evaluate"), "reference")
    spec = tmp_path / "ci.toml"
    spec.write_text(text, encoding="utf-8")
    status, out, err = run(["check", str(spec)])
    assert status == 0 and out.startswith("ok: "), err
    status, out, err = run(["solve", str(spec), "-o", str(tmp_path / "out"), "--json-only"])
    assert status == 0, err
    assert out == "" and err == ""  # --json-only: nothing but errors
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [".armkit-manifest.json",
                                                                     "results.json"]
    problem = json.loads((tmp_path / "out" / "results.json").read_text())["problems"][0]
    assert problem["status"] == "solved" and problem["figures"] == []
    results = problem["results"]
    assert results["Mp"]["sympy"].startswith("Matrix(")  # the symbolic M_p(q) is kept
    assert "M_value" not in results  # and no number was made up
    assert results["isotropic_configurations"]
