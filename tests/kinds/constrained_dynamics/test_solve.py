"""The ``constrained-dynamics`` kind end to end.

The built-in Exercise 4, its references, figures and JSON export; a spec without a
robot; located errors for bad input, all raised by ``read``.
"""

import dataclasses
import json
from pathlib import Path

import pytest

import armkit
from armkit.app import solve_spec
from armkit.errors import SpecError
from armkit.kinds import SolveContext
from armkit.kinds.constrained_dynamics.inputs import read as validate
from armkit.spec.document import load_spec, parse_spec

REQUIRED = {"h", "A", "D", "det_AD", "E", "F", "reduced_inertia", "pseudo_velocity"}


@pytest.fixture(scope="module")
def ex4(tmp_path_factory):
    """Solve the built-in Exercise 4 once (quick)."""
    out = tmp_path_factory.mktemp("ex4")
    context = SolveContext(problem_id="ex4", output_dir=out, quick=True)
    return solve_spec(load_spec("exam-2020-09-11/ex4"), context), out


@pytest.mark.slow
def test_builtin_exercise_4_results(ex4):
    """Exercise 4 gives every result name, and its numbers check."""
    result, out = ex4
    assert REQUIRED <= set(result.results)
    r = result.results
    assert str(r["det_AD"]) == "l1*l2*sin(q2)"
    assert r["constraint_count"] == 2
    assert r["pseudo_velocity_meaning"] == "the velocity of the tip of link 2 (joint 3) along y0"
    assert r["reduced_inertia_positive_definite"] == {"generic": True, "model": True}
    assert max(r["identities"].values()) < 1e-9
    assert r["simulation"]["q_gap"] < 1e-8 and r["simulation"]["stopped"] == ""
    assert r["hybrid"]["force_error"] < 1e-6
    assert r["at_q"]["on_manifold"] is True
    payload = json.dumps(result.to_json())
    assert "reduced_inertia_model" in payload
    for figure in result.figures:
        assert (out / figure.path).is_file() and figure.path.endswith(".svg")
    assert len(result.figures) == 3 and result.steps


@pytest.mark.slow
def test_builtin_exercise_4_references(ex4):
    """Exercise 4: the seed's two claims on the manifold disagree, the rest agree."""
    result, _ = ex4
    verdicts = {ref.name: ref.agrees for ref in result.references}
    assert set(verdicts) == {"constraint_count", "h", "A", "rank_drop", "rank_drop_reachable",
                             "D", "det_AD", "det_zero_reachable", "pseudo_velocity",
                             "pseudo_velocity_meaning", "inverse", "E", "F", "MF",
                             "reduced_inertia"}
    disagree = sorted(name for name, ok in verdicts.items() if not ok)
    assert disagree == ["det_zero_reachable", "rank_drop_reachable"]
    details = {ref.name: ref.detail for ref in result.references}
    assert "$q_{2} = 0$" in details["det_zero_reachable"]  # reader text: TeX math
    assert "$2 l_{1} - l_{2} < 0$" in details["rank_drop_reachable"]


SPEC = """
armkit = 1
kind = "constrained-dynamics"
title = "3R, generic inertia, no robot"
positive = ["l1", "l2", "k"]

[constraints]
joints = 3
h = ["q1 + q2 + q3 - pi/2", "l1*cos(q1) + l2*cos(q1 + q2) - k"]
D = [["l1*cos(q1) + l2*cos(q1 + q2)", "l2*cos(q1 + q2)", 0]]

[dynamics]
inertia = "generic"

[reference]
E = [
  [0, "l2*cos(q1 + q2)/(l1*l2*sin(q2))"],
  [0, "-(l1*cos(q1) + l2*cos(q1 + q2))/(l1*l2*sin(q2))"],
  [1, "l1*cos(q1)/(l2*l2*sin(q2))"],
]
"""


@pytest.mark.slow
def test_generic_spec_without_robot_and_a_wrong_reference(tmp_path):
    """Without a robot D must be given; a wrong stated E names its entry."""
    spec = parse_spec(SPEC, "generic.toml")
    result = solve_spec(spec, SolveContext(problem_id="g", output_dir=tmp_path))
    assert str(result.results["det_AD"]) == "l1*l2*sin(q2)"
    (ref,) = result.references
    assert ref.name == "E" and not ref.agrees and "entry (3,2)" in ref.detail


@pytest.mark.parametrize("change, message", [
    (('h = ["q1 + q2 + q3 - pi/2", "l1*cos(q1) + l2*cos(q1 + q2) - k"]', 'h = ["k - 1"]'),
     "does not depend on q1..q3"),
    (('D = [["l1*cos(q1) + l2*cos(q1 + q2)", "l2*cos(q1 + q2)", 0]]', 'D = [[1, 0]]'),
     "must be 1x3"),
    (("joints = 3", "joints = 3\nassume = [\"l1 + k\"]"), "has no <"),
    (('inertia = "generic"', 'inertia = "model"'), "needs a \\[robot\\]"),
    (("joints = 3", "joints = 3\nfoo = 1"), "unknown key 'foo'"),
    (("[reference]", "[simulate]\nT = 1\n[reference]"), "needs a \\[robot\\]"),
    (("[reference]", "[reference]\nrank_drop = [1, 2]"), "must be an array of inline tables"),
    (("[reference]", '[reference]\nrank_drop = [{q1 = "pie"}]'), "unknown name 'pie'"),
    (("[reference]", "[reference]\nD = [[1, 0]]"), r"\[reference\] D must be 1x3, got 1x2"),
    (("[reference]", '[reference]\nconstraint_count = "two"'), "constraint_count"),
    (("[reference]", "[reference]\ndet_zero_reachable = 1"), "det_zero_reachable"),
])
def test_bad_input_is_a_located_spec_error(change, message):
    """Every bad value is a SpecError at its line, raised by read."""
    old, new = change
    text = SPEC.replace(old, new)
    assert text != SPEC
    with pytest.raises(SpecError, match=message) as info:
        validate(parse_spec(text, "bad.toml"))
    assert info.value.source == "bad.toml" and info.value.line is not None


EX4 = (Path(armkit.__file__).parent / "problems" / "builtin" / "exam-2020-09-11"
       / "ex4.toml").read_text(encoding="utf-8")
DECLARE_W = ('positive = ["l1", "l2", "l3", "k", "m1", "m2", "m3"]',
             'positive = ["l1", "l2", "l3", "k", "m1", "m2", "m3"]\nsymbols = ["w"]')


@pytest.mark.parametrize("changes, message", [
    ([('point = "joint3"', 'point = "joint9"')], "joint9"),
    ([DECLARE_W, ('"-0.1"]', '"-0.1*w"]')],
     r"\[simulate\] torque needs numeric values in \[params\] for w"),
    ([DECLARE_W, ('lambda = ["0.2", "-3"]', 'lambda = ["0.2*w", "-3"]')],
     r"\[simulate.hybrid\] lambda needs numeric values in \[params\] for w"),
    ([("m3 = 1.0\n", "")], r"\[evaluate\] needs numeric values in \[params\] for m3"),
])
def test_bad_ex4_values_are_located_by_read(changes, message):
    """References, torques and the robot's dynamics at [evaluate] are checked by read."""
    text = EX4
    for old, new in changes:
        assert old in text
        text = text.replace(old, new)
    with pytest.raises(SpecError, match=message) as info:
        validate(parse_spec(text, "bad.toml"))
    assert info.value.source == "bad.toml" and info.value.line is not None


def test_read_gives_a_frozen_typed_record():
    """The record holds typed sections, read-only arrays and the references in spec order."""
    inputs = validate(load_spec("exam-2020-09-11/ex4"))
    assert inputs.simulate is not None and inputs.simulate.hybrid is not None
    assert inputs.simulate.hybrid.Kv.shape == (1, 1) and inputs.simulate.dt == 0.005
    assert not inputs.simulate.q0.flags.writeable
    assert inputs.evaluate is not None and inputs.evaluate.u is not None
    assert [c.key for c in inputs.references.claims][:3] == ["constraint_count", "h", "A"]
    assert inputs.references.D is not None and inputs.references.D.shape == (1, 3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        inputs.inertia = "model"  # type: ignore[misc]


def test_a_stated_D_that_does_not_complete_A_is_located(tmp_path):
    """The blocks are recomputed from a stated D; one that is singular is a located error."""
    text = SPEC.replace("[reference]", "[reference]\nD = [[1, 1, 1]]")
    with pytest.raises(SpecError, match=r"\[reference\] D: det \[A; D\] is identically zero"
                       ) as info:
        solve_spec(parse_spec(text, "d.toml"), SolveContext(problem_id="d", output_dir=tmp_path))
    assert info.value.line is not None


def test_assume_accepts_chained_inequalities():
    """``0 < l1 < k`` reads as two inequalities."""
    from armkit.kinds.constrained_dynamics.inputs import read

    text = SPEC.replace("joints = 3", 'joints = 3\nassume = ["0 < l1 < k", "k <= l1 + l2"]')
    setup = read(parse_spec(text, "chain.toml"))
    assert [(str(a), op, str(b)) for a, op, b in setup.inequalities] == [
        ("0", "<", "l1"), ("l1", "<", "k"), ("k", "<=", "l1 + l2")]
