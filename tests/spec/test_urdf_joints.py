"""``[[robot.joints]]`` rows of a URDF robot: the drive train of named joints.

M gets B_m = diag(k_r^2 I_m) on the named joints and u gets F_v dq + F_s sgn(dq), in chain
order; the links alone are unchanged. Checked on a small URDF and on the shipped UR5
against Pinocchio with ``model.armature`` set (its rnea adds armature * ddq).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from armkit.app import check_command
from armkit.errors import SpecError
from armkit.kinds.dynamics.inputs import read
from armkit.kinds.dynamics.solve import evaluate
from armkit.model.dynamics import derive_dynamics
from armkit.numeric.cache import content_key
from armkit.spec import load_spec, robot_from_spec

from .test_urdf_form import write

ROBOTS = Path(__file__).parents[2] / "src" / "armkit" / "problems" / "builtin" / "robots"

ROWS = ('[[robot.joints]]\nname = "elbow"\nviscous = 0.5\ncoulomb = [0.3, -0.2]\n'
        '[[robot.joints]]\nname = "shoulder"\nmotor_inertia = "I_m"\ngear_ratio = 10\n')


def _spec(folder: Path, rows: str, params: str = "") -> Path:
    """Write the two-link URDF spec with ``rows`` after ``[robot]`` (TOML order kept)."""
    spec = write(folder)
    text = spec.read_text().replace("[evaluate]", f"{rows}[evaluate]")
    spec.write_text(f"{text}{params}")
    return spec


def _evaluation(spec: Path):
    inputs = read(load_spec(spec))
    return inputs.robot, evaluate(inputs, derive_dynamics(inputs.robot))


def test_rows_add_reflected_inertia_and_friction_in_chain_order(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    plain_robot, plain = _evaluation(_spec(tmp_path / "a", ""))
    robot, driven = _evaluation(_spec(tmp_path / "b", ROWS, "[params]\nI_m = 0.002\n"))
    assert plain_robot.drive is None and robot.drive is not None
    assert content_key(plain_robot) != content_key(robot)  # cached compiled code stays apart
    np.testing.assert_allclose(driven.M - plain.M, np.diag([100 * 0.002, 0.0]), atol=1e-12)
    dq = np.array([1.0, -1.0])  # the spec's [evaluate] dq
    friction = np.array([0.0, 0.5 * dq[1] - 0.2])  # F_v dq + F_s^- for dq < 0
    np.testing.assert_allclose(driven.friction, friction, atol=1e-12)
    np.testing.assert_allclose(driven.u - plain.u, friction, atol=1e-12)  # ddq = 0


def test_check_accepts_the_rows(tmp_path, capsys):
    spec = _spec(tmp_path, ROWS, "[params]\nI_m = 0.002\n")
    assert check_command([str(spec)]) == 0, capsys.readouterr().err


@pytest.mark.parametrize("rows, line, message", [
    ('[[robot.joints]]\nname = "elbo"\nviscous = 1\n', 6,
     "[[robot.joints]] row 1: 'elbo' is not a moving joint of the chain (did you mean "
     "'elbow'?); its joints are shoulder, elbow"),
    ('[[robot.joints]]\nname = "flange"\nviscous = 1\n', 6,
     "'flange' is not a moving joint of the chain"),
    ('[[robot.joints]]\nname = "elbow"\nviscous = 1\n'
     '[[robot.joints]]\nname = "elbow"\ncoulomb = 1\n', 9,
     "[[robot.joints]] row 2: joint 'elbow' is given twice (also in row 1)"),
    ('[[robot.joints]]\nname = "elbow"\nviscus = 1\n', 7, "unknown key 'viscus'"),
    ('[[robot.joints]]\nviscous = 1\n', 5, "missing required key 'name'"),
    ('[[robot.joints]]\nname = "elbow"\nviscous = -1\n', 7, "viscous must be >= 0"),
])
def test_bad_rows_are_located(tmp_path, rows, line, message):
    with pytest.raises(SpecError) as caught:
        robot_from_spec(load_spec(_spec(tmp_path, rows)))
    assert caught.value.line == line and message in caught.value.message


@pytest.mark.slow  # the UR5's closed form and Pinocchio: 0.9-2.1 s
def test_ur5_rows_match_pinocchio_armature_and_friction(tmp_path):
    pin = pytest.importorskip("pinocchio")
    shutil.copy(ROBOTS / "ur5.urdf", tmp_path / "ur5.urdf")
    text = (ROBOTS / "ur5.toml").read_text().replace("[evaluate]", (
        '[[robot.joints]]\nname = "elbow_joint"\nmotor_inertia = 3e-4\ngear_ratio = 100\n'
        'viscous = 2\ncoulomb = 1.5\n'
        '[[robot.joints]]\nname = "shoulder_pan_joint"\nmotor_inertia = 2e-4\n'
        'gear_ratio = 50\n[evaluate]'))
    (tmp_path / "ur5.toml").write_text(text)
    robot, value = _evaluation(tmp_path / "ur5.toml")
    model = pin.buildModelFromUrdf(str(tmp_path / "ur5.urdf"))
    data = model.createData()
    q = value.q
    dq = np.array([0.5, -0.4, 0.3, 0.8, -0.6, 0.2])
    ddq = np.array([1.0, -0.5, 0.8, 0.3, -1.2, 0.6])
    armature = np.zeros(6)
    armature[[2, 0]] = [100**2 * 3e-4, 50**2 * 2e-4]
    model.armature = armature
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    np.testing.assert_allclose(value.M, M, rtol=1e-10, atol=1e-12)
    friction = np.zeros(6)
    friction[2] = 2 * dq[2] + 1.5 * np.sign(dq[2])
    u = pin.rnea(model, data, q, dq, ddq) + friction  # rnea adds armature * ddq
    np.testing.assert_allclose(value.u, u, rtol=1e-10, atol=1e-10)
    assert robot.drive is not None and robot.drive.n == 6
