"""The ``tracking-comparison`` kind on a numeric 6-DOF arm (the Puma 560 built-in)."""

import numpy as np
import pytest

from armkit.control.parametric import ParametricModel
from armkit.control.tracking import make_law
from armkit.kinds.tracking_comparison.inputs import read
from armkit.kinds.tracking_comparison.numeric import compiled_plant, is_numeric, numeric_family
from armkit.model import derive_dynamics
from armkit.sim.tracking import TrackingCase, simulate_tracking
from armkit.spec.document import load_spec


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
