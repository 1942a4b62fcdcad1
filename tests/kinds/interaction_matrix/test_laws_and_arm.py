"""[servo] compare / [camera] image / fov, and eye-in-hand with a [robot], through the spec."""

import numpy as np
import pytest

from armkit.errors import SpecError
from armkit.kinds import SolveContext
from armkit.kinds.interaction_matrix import read, solve
from armkit.kinds.interaction_matrix.comparison import comparison_result, run_comparison
from armkit.spec import resolve_builtin
from armkit.spec.document import parse_spec


def _builtin_text(name, **replace):
    paths = resolve_builtin(f"vision/{name}")
    assert paths, name
    text = paths[0].read_text(encoding="utf-8")
    for old, new in replace.items():
        text = text.replace(old, new)
    return text


def _solve(text, tmp_path):
    return solve(read(parse_spec(text, "s.toml")), SolveContext("s", tmp_path))


def _compare(text):
    """Read a spec and run its law comparison only (no IBVS run, no figures)."""
    problem = read(parse_spec(text, "s.toml"))
    servo = problem.servo
    outcome = run_comparison(problem.comparison, np.asarray(servo.points_world),
                             np.asarray(servo.initial_pose), np.asarray(servo.desired_pose),
                             servo.focal, servo.primary.gain, servo.dt, servo.duration)
    return comparison_result(outcome)


def test_three_laws_from_the_same_start():
    """A comparison: one summary per law, PBVS straight, IBVS far from straight."""
    laws = _compare(_builtin_text("servo-laws", **{"T = 4.0": "T = 2.0"}))
    assert set(laws) == {"ibvs", "pbvs", "2.5d"}
    assert laws["pbvs"]["camera_path_straightness"] == pytest.approx(1.0, abs=1e-4)
    assert laws["ibvs"]["camera_path_straightness"] < 0.5
    assert laws["pbvs"]["left_image"] and not laws["ibvs"]["left_image"]


def test_fov_qp_keeps_every_law_inside():
    """With fov = "qp" no law lets a point leave the image."""
    laws = _compare(_builtin_text("servo-laws-fov", **{"T = 4.0": "T = 2.0"}))
    assert not any(s["left_image"] for s in laws.values())
    assert laws["pbvs"]["qp_active_samples"] > 0


@pytest.mark.slow
def test_puma_eye_in_hand(tmp_path):
    """The arm's image error decays at about the commanded rate, joints reach q_goal."""
    result = _solve(_builtin_text("puma-eye-in-hand", **{"dt = 0.01": "dt = 0.02"}), tmp_path)
    arm = result.results["eye_in_hand"]
    assert arm["decay_rate"] == pytest.approx(1.0, rel=0.03)
    assert arm["final_joint_error"] < 0.02
    assert arm["limit_active_samples"] == 0
    assert np.asarray(arm["q_final"]).shape == (6,)
    assert arm["fov"]["left_image"] is False


@pytest.mark.parametrize("name, old, new, match", [
    ("servo-laws", 'compare = ["ibvs", "pbvs", "2.5d"]', 'compare = ["ibvs", "pvbs"]',
     "distinct laws"),
    ("servo-laws", "image = [-0.21, 0.21, -0.21, 0.21]", "image = [0.21, -0.21, -0.21, 0.21]",
     "u_min < u_max"),
    ("servo-laws-fov", "image = [-0.21, 0.21, -0.21, 0.21]", "", "needs \\[camera\\] image"),
    ("puma-eye-in-hand", "q0 = [0.18, 0.54, -0.35, 0.3, -0.78, 0.42]",
     "q0 = [0.18, 0.54]", "q0"),
    ("puma-eye-in-hand", "q_min = [", "q_mix = [", "q_mix"),
])
def test_bad_servo_keys_are_located(name, old, new, match):
    """Bad laws, bounds, joint vectors and limits are located errors at read time."""
    with pytest.raises(SpecError, match=match):
        read(parse_spec(_builtin_text(name, **{old: new}), "bad.toml"))


PLANAR_ARM = """armkit = 1
kind = "interaction-matrix"
[params]
lambda = 1.0
[robot]
[[robot.planar]]
joint = "R"
length = 0.4
[[robot.planar]]
joint = "R"
length = 0.4
[[robot.planar]]
joint = "R"
length = 0.4
[[robot.planar]]
joint = "R"
length = 0.4
[camera]
focal = "lambda"
[camera.mount]
rpy = [1.5707963267948966, 0.0, 1.5707963267948966]
[features]
points = 2
feature = "points"
[evaluate]
u = [-0.1, 0.1]
v = [0.0, 0.0]
Z = [1.0, 1.0]
[servo]
points = [[2.1034, 1.1267, 0.0], [2.1555, 1.4047, 0.05]]
q_goal = [0.3, 0.4, -0.3, 0.2]
q0 = [0.35, 0.35, -0.25, 0.25]
T = 3.0
dt = 0.02
limit_gain = 2.0
[limits]
q_min = [-0.7, -0.6, -1.3, -0.8]
q_max = [1.3, 1.4, 0.7, 1.2]
"""


def test_planar_redundant_arm_through_the_spec():
    """A planar 4R arm read from the spec: the camera sees the points and the servo converges."""
    from armkit.vision.eye_in_hand import simulate_eye_in_hand

    problem = read(parse_spec(PLANAR_ARM, "arm.toml"))
    assert problem.arm is not None and problem.servo is None
    run = simulate_eye_in_hand(problem.arm)
    assert run.error_norm[-1] < 0.1 * run.error_norm[0]
    assert not run.limit_active.any()
