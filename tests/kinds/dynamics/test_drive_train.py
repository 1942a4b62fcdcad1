"""The ``dynamics`` kind with a drive train: B_m in M, friction in u, textbook step, findings."""

import json

import numpy as np
import pytest

from armkit.cli import main

pytestmark = pytest.mark.slow  # a whole solve through the command line

SPEC = """armkit = 1
kind = "dynamics"
title = "2R with motors and friction"
[robot]
gravity = [0, "-9.81"]
[[robot.planar]]
joint = "R"
length = 1
com = 0.5
mass = 0
inertia = 0.1
motor_inertia = 0.01
gear_ratio = 10
viscous = 0.5
coulomb = [0.3, -0.2]
[[robot.planar]]
joint = "R"
length = 1
com = 0.5
mass = 1
inertia = 0.05
viscous = 0.2
[evaluate]
q = [0.3, 0.2]
dq = [1, -0.5]
ddq = [0, 0]
"""


def test_drive_train_results_steps_and_findings(tmp_path):
    spec = tmp_path / "drive.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    assert main(["solve", str(spec), "-o", str(out)]) == 0
    problem = json.loads((out / "results.json").read_text())["problems"][0]
    results = problem["results"]
    np.testing.assert_allclose(results["rotor_inertia"], [[1, 0], [0, 0]])
    assert "sign(dq1)" in results["friction"]["sympy"]
    # F_v dq + 1/2 (F+ - F-) sgn + 1/2 (F+ + F-) |sgn| at dq = (1, -0.5)
    np.testing.assert_allclose(results["friction_value"], [0.5 + 0.25 + 0.05, -0.1])
    u = np.asarray(results["u_value"])
    np.testing.assert_allclose(u, np.asarray(results["g_value"]) + results["c_value"]
                               + np.asarray(results["friction_value"]))
    assert results["M_value"][0][0] > 1.0  # the reflected 1 kg m^2 is in M
    assert any("massless" in f for f in problem["findings"])
    report = (out / "report.md").read_text()
    assert "Drive train and friction" in report and r"\mathrm{sgn}" in report
