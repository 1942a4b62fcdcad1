"""The obstacle-avoidance kind end to end (quick) and the example script, headless."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from obstacle_test_specs import write_small

from armkit.app import solve_command
from armkit.errors import SpecError
from armkit.kinds.obstacle_avoidance import read
from armkit.spec import load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[3]
NAMES = ("success_rate", "collision_rate", "path_error_rms", "path_error_max",
         "min_clearance", "switches", "max_dq_jump", "completion_time")


def validate(spec):
    """Return the scenario the kind reads from ``spec``."""
    return read(spec).scenario


def test_builtin_spec_validates():
    """The built-in ex1 reads into a 3R arm with the exam's law and every scheme."""
    scenario = validate(load_spec("exam-2020-09-11/ex1"))
    assert scenario.lengths == (1.0, 1.0, 1.0)
    assert {c.scheme for c in scenario.controllers} == {"switching", "task-priority", "cbf-qp",
                                                              "predictive", "neo"}


@pytest.mark.slow
def test_quick_solve_of_a_small_spec(tmp_path):
    """A quick solve writes every result name, the stated references and six figures."""
    spec_path = write_small(tmp_path / "small.toml", **{
        "[sweep]": "[reference]\ntracks_exactly_when_far = true\nmay_get_stuck = true\n\n[sweep]"})
    assert solve_command([str(spec_path)], output=str(tmp_path / "out"), quick=True) == 0
    payload = json.loads((tmp_path / "out" / "results.json").read_text())
    problem = payload["problems"][0]
    assert problem["kind"] == "obstacle-avoidance"
    results = problem["results"]
    for controller in ("switching", "switching-points", "task-priority", "cbf-qp"):
        for name in NAMES:
            assert name in results["controllers"][controller]
    assert "excluded_cases" in results and "blind_near_cases" in results
    references = {r["name"]: r for r in problem["references"]}
    assert set(references) == {"tracks_exactly_when_far", "may_get_stuck"}
    assert references["tracks_exactly_when_far"]["agrees"]
    figures = sorted((tmp_path / "out" / "figures").iterdir())
    assert len(figures) == 6 and any(f.suffix == ".gif" for f in figures)
    assert any(f.name == "small_failures.png" for f in figures)   # typical failures
    ranking = results["ranking"]
    assert [r["rank"] for r in ranking] == [1, 2, 3, 4]
    assert all(r["success_ci"][0] <= r["success"] <= r["success_ci"][1] for r in ranking)
    assert set(results["failure_modes"]) == {"switching", "switching-points", "task-priority",
                                             "cbf-qp"}
    assert all(f.stat().st_size > 1000 for f in figures)


@pytest.mark.parametrize("change, message", [
    (("v = 0.8", "v = -1"), "must be > 0"),
    (("rays = 90", "rays = 2"), "must be >= 4"),
    (('name = "cbf-qp"', 'name = "cbf"'), "must be one of"),
    (('B = ["0.4*L", "1.5*L"]', 'B = ["4*L", "0"]'), "out of reach"),
    (("T = 3.5", "T = 3.5\nfoo = 1"), "unknown key 'foo'"),
    (("[sensor]", "[sensors]"), "sensors"),
])
def test_bad_specs_are_located_errors(tmp_path, change, message):
    """Bad values are SpecErrors located at a line."""
    spec_path = write_small(tmp_path / "bad.toml", **{change[0]: change[1]})
    with pytest.raises(SpecError, match=message) as info:
        validate(load_spec(spec_path))
    assert info.value.line is not None


def test_radius_expression_uses_params():
    """Expressions in [obstacle] radius use the [params] values."""
    text = write_small.__globals__["SMALL"].replace("[params]\nL = 1.0", "[params]\nL = 2.0")
    scenario = validate(parse_spec(text, "mem.toml"))
    assert scenario.obstacles.radius == (0.15, 0.5)


@pytest.mark.slow
def test_example_runs_headless(tmp_path):
    """examples/obstacle_sweep.py runs without a display."""
    env = dict(os.environ, MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "obstacle_sweep.py"), "2",
                          str(tmp_path / "ex.sqlite")], capture_output=True, text=True,
                         env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "switching" in out.stdout and "rows in" in out.stdout


@pytest.mark.parametrize("change, message", [
    (("v = 0.8", 'v = "w"'),
     r"\[task\] v must be a number, got an expression in w without a value in \[params\]"),
    (('A = ["2*L", "1.5*L"]', 'A = ["2*w", "1.5*L"]'),
     r"\[task\] A\[0\] must be a number, got an expression in w without a value in \[params\]"),
])
def test_symbols_without_a_value_are_named(tmp_path, change, message):
    """A value that needs an unset symbol names it, in the words of every other reader."""
    spec_path = write_small(tmp_path / "bad.toml", **{
        change[0]: change[1], 'title = "short': 'symbols = ["w"]\ntitle = "short'})
    with pytest.raises(SpecError, match=message) as info:
        validate(load_spec(spec_path))
    assert info.value.line is not None


def test_read_keeps_the_stated_claims_in_spec_order(tmp_path):
    """``read`` holds each [reference] claim with its value; solve never reads the table."""
    spec_path = write_small(tmp_path / "refs.toml", **{
        "[sweep]": "[reference]\nmay_get_stuck = false\ntracks_exactly_when_far = true\n\n"
                   "[sweep]"})
    inputs = read(load_spec(spec_path))
    assert inputs.stated == (("may_get_stuck", False), ("tracks_exactly_when_far", True))
    with pytest.raises(SpecError, match="must be true or false"):
        read(parse_spec(spec_path.read_text().replace("may_get_stuck = false",
                                                      "may_get_stuck = 1"), "r.toml"))


def test_the_public_scenario_reader_and_simulation_api():
    """Scripts reach the scenario reader from the kind and the simulators from sim.avoidance."""
    import armkit.kinds.obstacle_avoidance as kind
    import armkit.sim.avoidance as avoidance

    scenario = kind.read_scenario(load_spec("exam-2020-09-11/ex1"))
    assert kind.read(load_spec("exam-2020-09-11/ex1")).scenario == scenario
    assert all(hasattr(avoidance, name) for name in avoidance.__all__)
    case = avoidance.representative_obstacle(scenario)
    assert case.center.shape == (1, 2) and not case.excluded[0]
