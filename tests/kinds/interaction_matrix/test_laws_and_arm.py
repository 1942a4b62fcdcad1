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
