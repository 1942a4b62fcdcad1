"""The interaction-matrix kind end to end, its built-in Exercise 2, and its input errors."""

import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from armkit.app import solve_spec
from armkit.errors import PhysicalValueError, SpecError
from armkit.kinds import SolveContext
from armkit.results import to_json_value
from armkit.spec.document import load_spec, parse_spec

RESULT_NAMES = {"J", "J_value", "rank", "nullity", "null_basis", "candidates",
                "null_basis_symbolic", "null_basis_orthonormal", "rank_generic", "null_motions",
                "barycenter_comparison", "servo"}


@pytest.fixture(scope="module")
def ex2(tmp_path_factory):
    """Return the solved built-in Exercise 2 and its output folder."""
    out = tmp_path_factory.mktemp("ex2")
    result = solve_spec(load_spec("exam-2020-09-11/ex2"), SolveContext("ex2", out))
    return result, out


def sums(values):
    """Return the u, v, Z and lambda arrays of a values table."""
    u, v, Z, lam = (np.array(values[k]) for k in ("u", "v", "Z", "lambda"))
    return u, v, Z, lam


@pytest.mark.slow
def test_ex2_gives_every_result_name_and_exports(ex2):
    """Exercise 2 has every documented result, exportable to JSON."""
    result, _ = ex2
    assert RESULT_NAMES <= set(result.results)
    json.dumps(result.to_json())  # every value is exportable
    assert result.results["rank"] == 2 and result.results["nullity"] == 4
    assert np.shape(result.results["null_basis"]) == (4, 6)


@pytest.mark.slow
def test_ex2_numbers_match_an_independent_computation(ex2):
    """J_b and the candidate residuals match the seed's summed form typed in by hand."""
    result, _ = ex2
    u, v, Z, lam = np.array([2.0, -1.5, 0.5]), np.array([1.0, 1.2, -2.5]), np.array(
        [1.0, 1.5, 2.0]), 8.0
    # the seed's J_b in its summed form, typed in independently
    S1, Su, Sv = (1 / Z).sum(), (u / Z).sum(), (v / Z).sum()
    J_b = np.array([
        [-lam * S1, 0, Su, (u * v).sum() / lam, -(u**2).sum() / lam - 3 * lam, v.sum()],
        [0, -lam * S1, Sv, (v**2).sum() / lam + 3 * lam, -(u * v).sum() / lam, -u.sum()]]) / 3
    np.testing.assert_allclose(result.results["J_value"], J_b, rtol=1e-13)
    basis = np.asarray(result.results["null_basis"])
    np.testing.assert_allclose(J_b @ basis.T, 0, atol=1e-12)
    # the seed's stated motions: the second row of J_b x is (2/3) lambda S1 Sv, resp.
    # -(2/3) lambda S1 sum(u) -- not zero; with V_y negated both are null motions
    seed1, seed2, fixed1, fixed2 = result.results["candidates"]
    assert not seed1["in_null_space"] and not seed2["in_null_space"]
    np.testing.assert_allclose(seed1["residual_vector"], [0, 2 / 3 * lam * S1 * Sv], atol=1e-12)
    np.testing.assert_allclose(seed2["residual_vector"], [0, -2 / 3 * lam * S1 * u.sum()],
                               atol=1e-12)
    assert seed1["residual"] == pytest.approx(2 / 3 * lam * S1 * abs(Sv))
    assert "V_y flipped" in seed1["fix"] and "V_y flipped" in seed2["fix"]
    assert fixed1["in_null_space"] and fixed2["in_null_space"]
    assert fixed1["in_null_space_symbolic"] and fixed2["in_null_space_symbolic"]


@pytest.mark.slow
def test_ex2_references(ex2):
    """The seed's J_b agrees; its two null motions do not (V_y has the wrong sign)."""
    result, _ = ex2
    refs = {r.name: r for r in result.references}
    assert refs["J"].agrees  # the seed's J_b is right
    assert not refs["null_motions"].agrees  # its two motions are not null motions
    assert "$V_y$ flipped" in refs["null_motions"].detail
    # the computed value: J x for each stated motion (one row each), not nothing
    assert refs["null_motions"].computed.shape == (2, 2)
    assert refs["nullity_at_least"].agrees
    assert any("null_motions: disagrees" in f for f in result.findings)


@pytest.mark.slow
def test_ex2_symbolic_null_basis_annihilates_J(ex2):
    """Each symbolic null-space basis motion gives J x = 0 identically."""
    result, _ = ex2
    J = result.results["J"]
    for b in result.results["null_basis_symbolic"]:
        assert (J * b).applyfunc(sp.simplify) == sp.zeros(2, 1)


@pytest.mark.slow
def test_ex2_barycenter_comparison(ex2):
    """The image and 3-D barycenters' matrices differ, and agree in four columns at equal depths."""
    result, _ = ex2
    comparison = result.results["barycenter_comparison"]
    assert not comparison["at_evaluation_point"]["agree"]
    assert comparison["at_evaluation_point"]["difference_norm"] > 0.1
    # with equal depths, the translational columns and Omega_z agree; Omega_x, Omega_y differ
    assert comparison["equal_depths"]["agreeing_columns"] == ["V_x", "V_y", "V_z", "Omega_z"]


@pytest.mark.slow
def test_ex2_servo_and_figures(ex2):
    """The IBVS run converges at the commanded rate and writes four SVG figures."""
    result, out = ex2
    servo = result.results["servo"]
    assert servo["converged"]
    assert servo["decay_rate"] == pytest.approx(1.0, rel=1e-2)
    assert servo["final_position_error"] < 1e-3
    assert len(result.figures) == 4
    for figure in result.figures:
        path = Path(out) / figure.path
        assert path.suffix == ".svg" and path.read_text().lstrip().startswith("<?xml")
    assert any(step.title == "Interaction matrix" for step in result.steps)


SPEC = """armkit = 1
kind = "interaction-matrix"
symbols = ["f"]
[params]
f = 1.5
[camera]
focal = "f"
[features]
points = 2
feature = ["u1 - u2", "v1 - v2"]
[evaluate]
u = [0.1, -0.3]
v = [0.2, 0.4]
Z = [1.0, 2.0]
candidates = [[0, 0, 0, 0, 0, 0]]
"""


def test_custom_expression_feature():
    """A difference of two points as an expression feature has rank 2."""
    result = solve_spec(parse_spec(SPEC, "custom.toml"), SolveContext("c", Path("/tmp")))
    # a difference of two points: rank 2, null space of dimension 4 (generic)
    assert (result.results["rank"], result.results["nullity"]) == (2, 4)
    J = np.asarray(to_json_value(result.results["J_value"]))
    assert J.shape == (2, 6)
    assert result.results["candidates"][0]["in_null_space"]  # the zero motion, trivially


@pytest.mark.parametrize(("change", "message", "line"), [
    (('focal = "f"', 'focal = "g"'), "not a declared symbol", 7),
    (("Z = [1.0, 2.0]", "Z = [1.0, -2.0]"), "depths must be > 0", 14),
    (("candidates = [[0, 0, 0, 0, 0, 0]]", "candidates = [[0, 0, 0]]"), "6 entries", 15),
    (('feature = ["u1 - u2", "v1 - v2"]', 'feature = ["u1*Z1"]'), "depth Z1", 10),
    (('feature = ["u1 - u2", "v1 - v2"]', 'feature = "centroid"'), "one of 'points'", 10),
    (("points = 2", "points = 0"), ">= 1", 9),
    (("[evaluate]", "[evaluate]\nq = [1]"), "unknown key 'q'", 12),
])
def test_bad_input_is_one_located_error(change, message, line):
    """Each bad value is one SpecError at its line."""
    text = SPEC.replace(*change)
    with pytest.raises(SpecError, match=message) as info:
        solve_spec(parse_spec(text, "bad.toml"), SolveContext("b", Path("/tmp")))
    assert info.value.source == "bad.toml" and info.value.line == line


def test_servo_pose_behind_the_points_is_a_physical_error():
    """A servo pose with the points behind the camera is a PhysicalValueError."""
    text = SPEC + """[servo]
points = [[0, 0, 0], [0.1, 0, 0]]
[servo.initial]
position = [0, 0, 1]
[servo.desired]
position = [0, 0, -1]
"""
    with pytest.raises(PhysicalValueError, match="not in front of the camera"):
        solve_spec(parse_spec(text, "servo.toml"))


SERVO_SPEC = """armkit = 1
kind = "interaction-matrix"
[camera]
focal = 1.0
[features]
points = 4
feature = "points"
[evaluate]
u = [-0.2, 0.2, 0.2, -0.2]
v = [-0.2, -0.2, 0.2, 0.2]
Z = [1, 1, 1, 1]
[servo]
points = [[-0.2, -0.2, 0], [0.2, -0.2, 0], [0.2, 0.2, 0], [-0.2, 0.2, 0]]
gain = 2.0
interaction = "mean"
depth = "estimated"
depth_initial = [2, 2, 2, 2]
T = 3.0
dt = 0.02
tolerance = 1e-3
[servo.initial]
position = [0.1, 0.05, -1.3]
look_at = [0, 0, 0]
roll = 0.3
[servo.desired]
position = [0, 0, -1]
look_at = [0, 0, 0]
[[servo.secondary]]
velocity = [0, 0, 0, 0, 0, 0.1]
"""


def test_servo_keys_end_to_end(tmp_path):
    """Every servo key together: mean J, estimated depths, a secondary velocity task."""
    result = solve_spec(parse_spec(SERVO_SPEC, "servo.toml"), SolveContext("s", tmp_path))
    servo = result.results["servo"]
    # four points fix the pose: nullity 0, and the velocity task has no room left at the goal
    assert result.results["nullity"] == 0
    assert servo["converged"] and servo["final_position_error"] < 1e-2
    assert len(result.figures) == 4


@pytest.mark.parametrize(("change", "message"), [
    (('interaction = "mean"', 'interaction = "avg"'), "must be one of 'current'"),
    (("look_at = [0, 0, 0]\nroll = 0.3", "look_at = [0, 0, 0]\nrpy = [0, 0, 0]"),
     "either rpy or look_at"),
    (("velocity = [0, 0, 0, 0, 0, 0.1]", 'velocity = [0, 0, 0, 0, 0, 0.1]\nfeature = "points"'),
     "exactly one of"),
    (("dt = 0.02", "dt = 5"), "must not exceed T"),
    (("points = [[-0.2, -0.2, 0], ", "points = [[-0.2, 0], "), "rows of different lengths"),
])
def test_bad_servo_input(change, message):
    """Bad servo values are spec errors with their messages."""
    with pytest.raises(SpecError, match=message):
        solve_spec(parse_spec(SERVO_SPEC.replace(*change), "servo.toml"))


@pytest.mark.slow
def test_ex2_J_value_matches_finite_differences_of_its_scene(ex2):
    """The evaluation point of ex2 is the view from its desired pose.

    J_value must be the rate of change of the barycenter of the projected [servo] points
    under camera motion.
    """
    from armkit.vision.camera import move_camera, points_in_camera, pose, project

    result, _ = ex2
    P_w = np.array([[0.25, 0.125, 0.0], [-0.28125, 0.225, 0.5], [0.125, -0.625, 1.0]])
    T = pose([0.0, 0.0, -1.0], np.eye(3))
    s = project(points_in_camera(T, P_w), 8.0)
    np.testing.assert_allclose(s, [[2.0, 1.0], [-1.5, 1.2], [0.5, -2.5]], atol=1e-12)

    def barycenter(T_):
        return project(points_in_camera(T_, P_w), 8.0).mean(axis=0)

    h = 1e-6
    J_fd = np.column_stack([(barycenter(move_camera(T, e, h)) - barycenter(move_camera(T, e, -h)))
                            / (2 * h) for e in np.eye(6)])
    np.testing.assert_allclose(result.results["J_value"], J_fd, rtol=1e-7, atol=1e-8)


def test_a_diverging_servo_keeps_the_matrix_results():
    """A diverging IBVS run is a finding; J and its null space stand."""
    text = """armkit = 1
kind = "interaction-matrix"
[camera]
focal = 1.0
[features]
points = 1
feature = ["sqrt(u1)", "v1"]
[evaluate]
u = [0.25]
v = [0.0]
Z = [1.0]
[servo]
points = [[-0.1, 0.0, 0.0]]
[servo.initial]
position = [0, 0, -1]
[servo.desired]
position = [-0.2, 0, -1]
"""
    with np.errstate(invalid="ignore"):
        result = solve_spec(parse_spec(text, "nan.toml"))
    assert result.results["servo"]["converged"] is False
    assert "not finite" in result.results["servo"]["reason"]
    assert result.results["rank"] == 2 and not result.figures


@pytest.mark.slow
def test_ex2_solution_sheet_prints_J_b_in_textbook_form(ex2):
    """J_b prints with 1/3 pulled out, terms in point order, and in summed form."""
    result, _ = ex2
    steps = {step.title: step for step in result.steps}
    J_b = steps["Interaction matrix"].equations[0]
    assert J_b.startswith(r"J = \frac{1}{3}\left(\begin{matrix}- \frac{\lambda}{Z_{1}} - ")
    assert r"- \frac{u_{3}^{2}}{\lambda} - 3 \lambda" in J_b  # terms in point order
    assert any(r"\sum_{i=1}^{3}" in e for e in steps["Interaction matrix"].equations)
    candidate = steps["Candidate motion: seed motion 1 (pure translation)"]
    assert "NOT in the null space" in candidate.text
