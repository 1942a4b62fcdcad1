"""The ``cartesian-inertia`` kind end to end: the seed's Exercise 3, and more.

A singular evaluation point, a redundant arm, and located errors for bad input.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from armkit.app import solve_spec
from armkit.errors import SpecError
from armkit.kinds import SolveContext
from armkit.kinds.cartesian_inertia.inputs import read as validate
from armkit.spec.document import load_spec, parse_spec

RESULT_NAMES = {"M", "J", "detJ", "singularities", "Mp", "Mp_value", "isotropic",
                "Mp_eigenvalues", "force_check"}
EX3 = load_spec("exam-2020-09-11/ex3").path.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def ex3(tmp_path_factory):
    """Solve the built-in once and write its output as ``armkit solve`` does."""
    from armkit.app import write_results

    out = tmp_path_factory.mktemp("ex3")
    result = solve_spec(load_spec("exam-2020-09-11/ex3"), SolveContext("ex3", out))
    write_results([result], out)
    return result, out


@pytest.mark.slow
def test_ex3_gives_every_result_name_and_exports_to_json(ex3):
    """Every documented result name, JSON export, three SVG figures."""
    result, out = ex3
    assert RESULT_NAMES <= set(result.results)
    payload = json.loads(json.dumps(result.to_json()))
    assert payload["results"]["M"]["sympy"].startswith("Matrix(")
    assert payload["results"]["singularities"] == ["$d_{2} + q_{2} = 0$"]
    for figure in result.figures:
        assert (out / figure.path).is_file() and figure.path.endswith(".svg")
    assert len(result.figures) == 3 and result.steps and result.statement


@pytest.mark.slow
def test_ex3_numbers_are_computed_not_copied(ex3):
    """The numbers at q* are armkit's, not the seed's."""
    result, _ = ex3
    r = result.results
    np.testing.assert_allclose(r["M_value"], [[6.875, -0.5], [-0.5, 0.5]], rtol=1e-12)
    np.testing.assert_allclose(r["Jinv_value"], [[2 / 7, 0], [2 / 7, -1]], rtol=1e-12)
    # M_p(q*) = diag((2/7)^2 (6.875 - 0.5), 0.5) = diag(0.52041, 0.5)
    np.testing.assert_allclose(r["Mp_value"], np.diag([(2 / 7) ** 2 * 6.375, 0.5]), atol=1e-12)
    assert r["isotropic"] is False
    checks = {tuple(c["force"]): c for c in r["force_check"]}
    assert checks[(1.0, 0.0)]["parallel"] and checks[(0.0, 1.0)]["parallel"]
    assert not checks[(1.0, 1.0)]["parallel"]
    np.testing.assert_allclose(checks[(1.0, 1.0)]["acceleration"], [1 / 0.520408163, 2.0])
    assert r["isotropic_configurations_value"] == ["$q_{2} = 3.5$ (any $q_{1}$)"]


@pytest.mark.slow
def test_ex3_reference_comparison_says_where_the_seed_slips(ex3):
    """The verdicts on the seed's answers and the reasons given."""
    result, _ = ex3
    verdict = {ref.name: ref for ref in result.references}
    agree = {"T1", "M", "J", "detJ", "singular", "Mp11", "Mp12", "Mp22", "Jinv_value"}
    disagree = {"T2", "M_value", "Mp_value", "isotropic", "accel_gain", "parallel"}
    assert set(verdict) == agree | disagree
    assert all(verdict[n].agrees for n in agree)
    assert not any(verdict[n].agrees for n in disagree)
    assert "6.875" in verdict["M_value"].detail and "6.625" in verdict["M_value"].detail
    assert "does not follow from the stated formula" in verdict["M_value"].detail
    assert "without the term $I_{1} = 0.25$" in verdict["M_value"].detail
    assert "$I_{1} = 0$ (given $0.25$)" in verdict["isotropic"].detail
    assert "inherits the stated $M(q^*)$" in verdict["Mp_value"].detail
    assert "$q_{2} = 3.5$" in verdict["isotropic"].detail
    assert (r"\text{computed} - \text{stated} = \frac{I_{2} \left(\dot{q}_{1} - \dot{q}_{2}"
            r"\right) \left(\dot{q}_{1} + \dot{q}_{2}\right)}{2}") in verdict["T2"].detail
    for ref in verdict.values():  # reader text: TeX math, never Python syntax
        assert "**" not in ref.detail and "sqrt(" not in ref.detail
    assert sum("DISAGREES" in f for f in result.findings) == len(disagree)


def test_singular_evaluation_point_is_a_finding_not_a_crash(tmp_path):
    """A singular q* is reported; the mobility still gives accelerations."""
    text = EX3.replace("q = [0, 3]", "q = [0.3, -0.5]")
    spec = parse_spec(text, "singular.toml")
    result = solve_spec(spec, SolveContext("sing", tmp_path))
    r = result.results
    assert r["singular_at_q"] is True
    assert r["Mp_value"] == r["Jinv_value"] == "does not exist: J is singular at q*"
    assert any("singular configuration" in f for f in result.findings)
    # the mobility still gives accelerations; a force along link 1 moves nothing (both
    # joints move the tip across link 1 when it sits at joint 2's height, q2 = -d2)
    axis = np.array([np.cos(0.3), np.sin(0.3)])
    np.testing.assert_allclose(np.asarray(r["Mp_inverse_value"]) @ axis, 0.0, atol=1e-12)
    verdict = {ref.name: ref for ref in result.references}
    assert not verdict["Mp_value"].agrees and "not defined" in verdict["Mp_value"].detail
    json.dumps(result.to_json())


REDUNDANT = """
armkit = 1
kind = "cartesian-inertia"
title = "redundant 3R"
[[robot.planar]]
joint = "R"
length = 1
com = 0.5
mass = 2
inertia = 0.1
[[robot.planar]]
joint = "R"
length = 0.8
com = 0.4
mass = 1.5
inertia = 0.05
[[robot.planar]]
joint = "R"
length = 0.5
com = 0.25
mass = 1
inertia = 0.02
[evaluate]
q = [0.3, 0.9, -0.6]
forces = [[1, 0]]
"""


@pytest.mark.slow
def test_redundant_arm_spec(tmp_path):
    """A redundant 3R spec: det(J J^T), M_p from the mobility, minor singular set."""
    result = solve_spec(parse_spec(REDUNDANT, "r.toml"), SolveContext("r", tmp_path))
    r = result.results
    assert RESULT_NAMES <= set(r) and r["detJ_meaning"].startswith(r"$\det(J J^T)$")
    Mp = np.asarray(r["Mp_value"])
    np.testing.assert_allclose(np.linalg.inv(Mp), r["Mp_inverse_value"], rtol=1e-10)
    assert any("$q_{2} = 0$, $q_{3} = 0$" in s for s in r["singular_configurations"])


@pytest.mark.parametrize("old, new, message", [
    ("forces = [[1, 0], [0, 1], [1, 1], [-2, 0.5]]", "forces = [[1, 0, 0]]",
     "must have 2 components"),
    ("q = [0, 3]", "q = [0, 3, 1]", "must have 2 entries"),
    ("q = [0, 3]", "q = [0, 3]\ntask = \"pose\"", "3 coordinates but the robot has 2 joints"),
    ("isotropic = true", "isotropc = true", "did you mean 'isotropic'"),
    ("q = [0, 3]", "q = [0, 3]\nspeed = 2", "unknown key 'speed'"),
])
def test_bad_input_is_a_located_spec_error(old, new, message):
    """Bad input is refused by ``read`` at its line."""
    text = EX3.replace(old, new)
    assert text != EX3
    spec = parse_spec(text, "bad.toml")
    with pytest.raises(SpecError, match=message) as info:
        validate(spec)
    assert info.value.source == "bad.toml" and info.value.line is not None


@pytest.mark.slow
def test_results_json_has_every_name_and_the_verdicts(ex3):
    """results.json has every name, the verdicts and the report files."""
    _, out = ex3
    (problem,) = json.loads((out / "results.json").read_text(encoding="utf-8"))["problems"]
    assert problem["kind"] == "cartesian-inertia" and RESULT_NAMES <= set(problem["results"])
    verdicts = {r["name"]: r["agrees"] for r in problem["references"]}
    assert verdicts["M"] and not verdicts["M_value"] and not verdicts["Mp_value"]
    assert (out / "index.html").is_file() and (out / "report.md").is_file()


SKELETON_K = ('skeleton = [[0, 0], ["l1*cos(q1)", "l1*sin(q1)"], '
              '["l1*cos(q1) + (q2 + k)*sin(q1)", "l1*sin(q1) - (q2 + k)*cos(q1)"]]\n')


def _with_skeleton_k(text: str) -> str:
    start, end = text.index("skeleton = [[0, 0]"), text.index("grid = ")
    text = text[:start] + SKELETON_K + text[end:]
    return text.replace("positive = [", 'symbols = ["k"]\npositive = [', 1)


def test_a_skeleton_symbol_without_value_is_refused_when_figures_are_drawn():
    """The skeleton is drawn with numbers: ``read`` refuses a symbol without a value."""
    text = _with_skeleton_k(EX3)
    with pytest.raises(SpecError, match=r"skeleton needs numeric values for k \(give them in "
                                        r"\[params\]\)") as info:
        validate(parse_spec(text, "skel.toml"))
    assert info.value.line == text.splitlines().index(SKELETON_K.strip()) + 1


def test_a_symbolic_skeleton_is_fine_when_nothing_is_drawn(tmp_path):
    """Without numbers (I2 has no value) no figure is drawn, so the skeleton may stay symbolic.

    (Its stated numbers go: a stated number armkit cannot compute is refused at its line.)
    """
    text = _with_skeleton_k(EX3).replace("I2 = 0.875\n", "")
    text = text[:text.index("\n[reference]")]
    result = solve_spec(parse_spec(text, "skel.toml"), SolveContext("skel", tmp_path))
    assert result.summary.startswith("symbolic only") and not result.figures, result.summary
    assert any(f.startswith("No numbers: M(q) needs numeric values for I2") for f in
               result.findings)
