"""The ``tracking-comparison`` kind on a numeric 6-DOF arm (the Puma 560 built-in)."""

import numpy as np
import pytest

from armkit.app import solve_spec
from armkit.control.parametric import ParametricModel
from armkit.control.tracking import make_law
from armkit.kinds import SolveContext
from armkit.kinds.tracking_comparison.inputs import read
from armkit.kinds.tracking_comparison.numeric import compiled_plant, is_numeric, numeric_family
from armkit.model import derive_dynamics
from armkit.sim.tracking import TrackingCase, simulate_tracking
from armkit.spec.document import load_spec, parse_spec


def test_fixed_model_ignores_its_empty_parameters():
    n = 3
    model = ParametricModel.fixed(lambda q: np.broadcast_to(2 * np.eye(n), q.shape + (n,)),
                                  lambda q, dq: q * dq, lambda q: 9.81 * np.sin(q),
                                  lambda q, dq: np.zeros(q.shape + (n,)), n)
    q, dq = np.array([[0.1, 0.2, 0.3]]), np.array([[1.0, 2.0, 3.0]])
    M, c, g, S = model.bind().terms(q, dq)
    assert model.theta == () and M.shape == (1, 3, 3) and S.shape == (1, 3, 3)
    np.testing.assert_allclose(c, q * dq)
    np.testing.assert_allclose(model.bind().g(q), 9.81 * np.sin(q))
    ddq = model.bind().forward(q, dq, np.zeros((1, 3)))
    np.testing.assert_allclose(ddq, -(q * dq + 9.81 * np.sin(q)) / 2)


@pytest.mark.slow
def test_puma_computed_torque_error_is_the_closed_form_of_the_error_equation():
    """Exact-model FBL: ë + K_D ė + K_P e = 0, so e(t) = (e0 + (ė0 + ω e0) t) exp(-ω t).

    The gains of the built-in are K_P = 100, K_D = 20 (critically damped, ω = 10 1/s); the
    closed form is written by hand, the simulation integrates the compiled Puma 560 model
    (rotors and friction included) under the compiled controller.
    """
    inputs = read(load_spec("robots/puma560-tracking"))
    assert inputs.simulate is not None
    np.testing.assert_array_equal(inputs.gains.Kp, 100 * np.eye(6))
    np.testing.assert_array_equal(inputs.gains.Kd, 20 * np.eye(6))
    eom = derive_dynamics(inputs.robot)
    assert is_numeric(eom)
    plant = compiled_plant(eom)
    family = numeric_family(plant, ["fbl"])
    law = make_law("fbl", inputs.gains.Kp, inputs.gains.Kd, 6)
    sim = inputs.simulate
    (run,) = simulate_tracking(plant, family.model, [TrackingCase(law, "true", ())],
                               inputs.trajectory, sim.q0, sim.dq0, T=0.4, dt=sim.dt)
    qd0, dqd0, _ = inputs.trajectory.sample(0.0)
    e0, de0, w = qd0 - sim.q0, dqd0 - sim.dq0, 10.0
    t = run.t[:, None]
    expected = (e0 + (de0 + w * e0) * t) * np.exp(-w * t)
    assert np.abs(e0).min() > 0.01   # every joint starts off its reference
    np.testing.assert_allclose(run.e, expected, atol=1e-7 * np.abs(e0).max())
    expected_rate = (de0 - w * (de0 + w * e0) * t) * np.exp(-w * t)
    np.testing.assert_allclose(run.de, expected_rate, atol=1e-5 * np.abs(de0 + w * e0).max())


SPEC_SPATIAL_2 = """
armkit = 1
kind = "tracking-comparison"
title = "A numeric spatial 2-joint arm"
[robot]
gravity = [0, 0, "-9.81"]
[[robot.dh]]
joint = "R"
d = 0.3
a = 0
alpha = "pi/2"
mass = 2.0
com = [0, -0.1, 0]
inertia = [0.02, 0.01, 0.02]
[[robot.dh]]
joint = "R"
d = 0
a = 0.4
alpha = 0
mass = 1.5
com = [-0.2, 0, 0]
inertia = [0.005, 0.03, 0.03]
[trajectory]
qd = ["0.5*sin(t)", "1 + 0.3*cos(2*t)"]
[gains]
Kp = 50
Kd = 15
[evaluate]
t = "1/2"
q = [0.2, 1.1]
dq = [0.1, -0.2]
[simulate]
T = 0.5
dt = 0.005
q0 = [0.05, 1.25]
laws = ["fbl", "glb", "pd-gravity"]
"""


@pytest.mark.slow
def test_a_numeric_spatial_arm_takes_the_numeric_route(tmp_path):
    result = solve_spec(parse_spec(SPEC_SPATIAL_2, "spatial.toml"),
                        SolveContext("spatial", tmp_path))
    findings = result.findings
    assert any(f.startswith("The model is numeric (2 joints") for f in findings)
    assert any("no parameter to perturb" in f for f in findings)
    assert any(f.startswith("Δu = (M − I)") and "equals u_FBL − u_GLB at t*" in f
               for f in findings)
    assert any(f.startswith("Check: both laws evaluated numerically from the compiled")
               for f in findings)
    results = result.results
    assert results["delta_u_direct_check"] is True and "coefficients" not in results
    assert set(results["simulation"]) == {"fbl.true", "glb.true", "pd-gravity.true"}
    assert results["lyapunov_nonincreasing"] is True    # GLB: V = ½ėᵀMė + ½eᵀK_P e
    # independent route at t*: both laws from the compiled model's numbers by hand
    eom = derive_dynamics(read(parse_spec(SPEC_SPATIAL_2, "spatial.toml")).robot)
    plant = compiled_plant(eom)
    q, dq = np.array([0.2, 1.1]), np.array([0.1, -0.2])
    qd = np.array([0.5 * np.sin(0.5), 1 + 0.3 * np.cos(1.0)])
    dqd = np.array([0.5 * np.cos(0.5), -0.6 * np.sin(1.0)])
    ddqd = np.array([-0.5 * np.sin(0.5), -1.2 * np.cos(1.0)])
    e, de = qd - q, dqd - dq
    M, c, g, S = plant.M(q), plant.c(q, dq), plant.g(q), plant.S(q, dq)
    np.testing.assert_allclose(S @ dq, c, atol=1e-12)
    u_fbl = M @ (ddqd + 15 * de + 50 * e) + c + g
    u_glb = M @ ddqd + S @ dqd + g + 15 * de + 50 * e
    np.testing.assert_allclose(results["u_fbl"], u_fbl, atol=1e-9)
    np.testing.assert_allclose(results["u_glb"], u_glb, atol=1e-9)
