"""The robot form ``urdf`` in a spec, and ``armkit check/solve ROBOT.urdf``.

Paths are relative to the spec; every URDF problem is one located line (exit 2).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from armkit.app import check_command, solve_spec
from armkit.errors import SpecError
from armkit.spec import load_spec, robot_from_spec

URDF = """<?xml version="1.0"?>
<robot name="two-link">
  <link name="base"/>
  <link name="upper"><inertial><origin xyz="0.25 0 0"/><mass value="2"/>
    <inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="lower"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.03" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="{elbow}"><parent link="upper"/><child link="lower"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="flange" type="fixed"><parent link="lower"/><child link="tool"/>
    <origin xyz="0.4 0 0"/></joint>
</robot>
"""


def write(folder: Path, elbow: str = "revolute", robot: str = "") -> Path:
    (folder / "robots").mkdir(exist_ok=True)
    (folder / "robots" / "arm.urdf").write_text(URDF.replace("{elbow}", elbow))
    spec = folder / "arm.toml"
    spec.write_text('armkit = 1\nkind = "dynamics"\n[robot]\nurdf = "robots/arm.urdf"\n'
                    f'{robot}[evaluate]\nq = [0.3, 0.5]\ndq = [1, -1]\n')
    return spec


def test_a_urdf_spec_reads_relative_to_the_spec(tmp_path):
    robot = robot_from_spec(load_spec(write(tmp_path, robot='tip = "tool"\n')))
    assert robot.n == 2 and robot.form == "urdf"
    np.testing.assert_allclose(np.array(robot.gravity.tolist(), dtype=float).ravel(),
                               [0, 0, -9.81])
    tip = np.array(robot.tip.subs({robot.q[0]: 0, robot.q[1]: 0}).tolist(), dtype=float)
    np.testing.assert_allclose(tip.ravel(), [0.9, 0, 0])


@pytest.mark.parametrize("robot, line, message", [
    ('tip = "tol"\n', 5, "tip 'tol' is not a link of the URDF (did you mean 'tool'?)"),
    ('base = "bottom"\n', 5, "base 'bottom' is not a link"),
    ('tipp = "tool"\n', 5, "unknown key 'tipp'"),
])
def test_urdf_errors_are_located(tmp_path, robot, line, message):
    with pytest.raises(SpecError) as caught:
        robot_from_spec(load_spec(write(tmp_path, robot=robot)))
    assert caught.value.line == line and message in caught.value.message


def test_a_floating_joint_is_one_line_exit_2(tmp_path, capsys):
    spec = write(tmp_path, elbow="floating")
    assert check_command([str(spec)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "arm.toml:4: joint 'elbow' is floating" in err[0]


def test_solving_a_urdf_file_runs_the_dynamics_kind(tmp_path):
    write(tmp_path)
    spec = load_spec(tmp_path / "robots" / "arm.urdf")
    assert spec.kind == "dynamics" and spec.title == "arm (URDF)"
    result = solve_spec(spec)
    assert result.results["skew_check"] is True
    M = np.array(result.results["M"].subs(sp.Symbol("q2", real=True), 0).tolist(), dtype=float)
    # planar 2R about z: M11 at q2 = 0 from the parallel-axis theorem
    m11 = 0.05 + 2 * 0.25**2 + 0.03 + 1 * 0.7**2
    assert M[0, 0] == pytest.approx(m11, rel=1e-14)
    assert "J_value" not in result.results  # no [evaluate]: no numbers


def test_the_evaluation_gives_the_tip_jacobian(tmp_path):
    result = solve_spec(load_spec(write(tmp_path, robot='tip = "tool"\n')))
    J = np.asarray(result.results["J_value"])
    q1, q12 = 0.3, 0.8  # planar 2R, l1 = 0.5, l2 = 0.4 to the tool: dx/dq1, dy/dq1
    np.testing.assert_allclose(J[:2, 0], [-0.5 * np.sin(q1) - 0.4 * np.sin(q12),
                                          0.5 * np.cos(q1) + 0.4 * np.cos(q12)], atol=1e-14)
    np.testing.assert_allclose(J[5], [1, 1])
    np.testing.assert_allclose(J[2:5], 0, atol=1e-15)
