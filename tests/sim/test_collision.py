"""The momentum residual: zero without contact, the lag of J_c^T F with one, isolation.

It also agrees with the joint-space residual built from the simulator's accelerations.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.control.model_error import mismatched_robot
from armkit.control.residual import detect
from armkit.control.trajectory import JointTrajectory
from armkit.model import PlanarLink, planar_chain
from armkit.model import t as TIME
from armkit.model.kinematics import point_jacobian
from armkit.numeric.evaluate import compile_dynamics, numeric_function
from armkit.sim.collision import Contact, Observer, Tracking, simulate_collision

ARM = planar_chain([PlanarLink("R", 1, sp.Rational(1, 2), 2, sp.Rational(1, 6)),
                    PlanarLink("R", 1, sp.Rational(1, 2), 1, sp.Rational(1, 12))],
                   gravity=(0, -sp.Rational(981, 100)))
K_O = 50.0
FORCE = np.array([3.0, -10.0])
T0, T1 = 0.1, 0.25


def jacobian_of(point):
    f = numeric_function(point_jacobian(ARM, point)[:2, :], [ARM.q])
    return lambda q: np.asarray(f(q), dtype=float)


def run(*, force=FORCE, point=None, model=None, T=0.35, dt=5e-4, law="computed-torque"):
    plant = compile_dynamics(ARM, backend="numpy")
    observer_model = plant if model is None else compile_dynamics(model, backend="numpy")
    trajectory = JointTrajectory.from_expressions(
        [0.3 + 0.4 * sp.sin(2 * TIME), 0.8 - 0.3 * sp.cos(3 * TIME)])
    contact = Contact(T0, T1, np.asarray(force, float),
                      jacobian_of(ARM.tip if point is None else point))
    tracking = Tracking(trajectory, law, 100 * np.eye(2), 20 * np.eye(2))
    return simulate_collision(plant, tracking, contact, Observer(K_O * np.eye(2),
                                                                 observer_model),
                              T=T, dt=dt), contact


@pytest.fixture(scope="module")
def tip_run():
    return run()


def test_residual_is_zero_without_contact_and_model_error(tip_run):
    result, _ = tip_run
    before = result.t < T0
    assert np.abs(result.residual[before]).max() < 1e-9
    quiet, _ = run(force=np.zeros(2), T=0.2)
    assert np.abs(quiet.residual).max() < 1e-9
    pd, _ = run(force=np.zeros(2), T=0.2, law="pd-gravity")  # the law does not matter
    assert np.abs(pd.residual).max() < 1e-9
    assert np.abs(pd.q - quiet.q).max() > 1e-4  # a different motion


def test_residual_is_the_first_order_lag_of_the_external_torque(tip_run):
    result, contact = tip_run
    t, r, tau = result.t, result.residual, result.tau_ext
    inside = (t >= T0) & (t < T1)
    # tau_ext = J_c^T F where the contact acts, zero elsewhere; J_c by central differences
    # of the tip position (an independent route to the Jacobian)
    tip = sp.lambdify([ARM.q], list(ARM.tip[:2, 0]), "numpy")
    step = 1e-6

    def fd_jacobian(q):
        return np.array([(np.array(tip(q + step * e)) - np.array(tip(q - step * e))) / (2 * step)
                         for e in np.eye(2)]).T

    expected = np.array([fd_jacobian(q).T @ FORCE for q in result.q])
    np.testing.assert_allclose(tau[inside], expected[inside], atol=1e-8)
    assert np.abs(tau[~inside]).max() == 0
    # the exact lag (integrated with the run) and the analytic step response
    assert np.abs(r - result.lag).max() < 1e-8
    k0 = np.flatnonzero(inside)[0]
    analytic = tau[k0] * (1 - np.exp(-K_O * (t[inside] - T0)))[:, None]
    drift = np.abs(tau[inside] - tau[k0]).max(axis=0)  # how far tau_ext moved from its step
    assert (np.abs(r[inside] - analytic) <= drift + 1e-8).all()
    # one time constant after the step: 1 - 1/e of the external torque
    k = np.argmin(np.abs(t - (T0 + 1 / K_O)))
    np.testing.assert_allclose(r[k], (1 - np.exp(-1)) * tau[k0], atol=drift.max() + 1e-8)


def test_joint_space_residual_agrees_also_with_a_wrong_model():
    model = mismatched_robot(ARM, [1.15, 0.85])
    result, _ = run(model=model, T=0.3)
    assert np.abs(result.residual).max() > 0.1  # the model error shows in the residual
    assert np.abs(result.residual - result.residual_joint_space).max() < 1e-7


def test_a_contact_on_link_one_is_isolated_at_link_one():
    point = ARM.points["joint2"] * sp.Rational(1, 2)  # mid-link 1
    result, _ = run(point=point, T=0.3)
    assert np.abs(result.residual[:, 1]).max() < 1e-9
    found = detect(result.t, result.residual, np.array([0.5, 0.5]), T0, T1, 6 / K_O)
    assert found.isolated_link == 1 and found.false_alarms == 0
    assert T0 <= found.detected_at < T0 + 0.02
