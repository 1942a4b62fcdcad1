"""Regulation laws: equilibria, the Lyapunov identity, the gain condition, simulation.

Every equilibrium solves its law's equation; each is confirmed from a nearby start.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.control.model_error import mismatched_robot
from armkit.control.regulation import LAWS, Regulation, exact_matrix
from armkit.model import PlanarLink, derive_dynamics, planar_chain
from armkit.numeric.evaluate import compile_dynamics
from armkit.numeric.roots import certified_norm_bound, certified_roots
from armkit.sim.regulation import closed_loop_rate, simulate_feedback

ARM = planar_chain([PlanarLink("R", 1, sp.Rational(1, 2), 2, sp.Rational(1, 6)),
                    PlanarLink("R", 1, sp.Rational(1, 2), 1, sp.Rational(1, 12))],
                   gravity=(0, -sp.Rational(981, 100)))
MODEL = mismatched_robot(ARM, [1.2, 0.8])
QD = sp.Matrix([sp.pi / 4, 0])
BOX = ([-6.5, -6.5], [7.5, 6.5])  # holds every equilibrium: |e| <= 24.5 N m / Kp_min + ...


def regulation(law, model, Kp=(10, 4), Kd=(6, 3)) -> Regulation:
    eom = derive_dynamics(ARM)
    return Regulation(eom, derive_dynamics(model) if model is not ARM else eom, law,
                      exact_matrix(np.diag(Kp)), exact_matrix(np.diag(Kd)), QD)


def law_gravity(law, q, qd, model_plant):
    if law == "pd":
        return np.zeros_like(q)
    return model_plant.g(q if law == "pd-gravity" else qd)


@pytest.mark.parametrize("model", [ARM, MODEL], ids=["exact", "mismatched"])
@pytest.mark.parametrize("law", LAWS)
def test_equilibria_solve_their_law_equation(law, model):
    reg = regulation(law, model)
    found = certified_roots(list(reg.equations), reg.q, *BOX)
    assert found.complete and len(found.roots) >= 1
    plant, model_plant = (compile_dynamics(r, backend="numpy") for r in (ARM, model))
    qd = np.array(QD, dtype=float).reshape(-1)
    Kp = np.diag([10.0, 4.0])
    for q in found.roots:
        # Kp (q_d - q) = g(q) - gamma(q), g and the model's from the compiled dynamics
        lhs = Kp @ (qd - q)
        rhs = plant.g(q) - law_gravity(law, q, qd, model_plant)
        assert np.abs(lhs - rhs).max() < 1e-10
    if law == "pd-gravity" and model is ARM:
        np.testing.assert_allclose(found.roots, [qd], atol=1e-14)


@pytest.mark.parametrize("law", LAWS)
def test_lyapunov_derivative_is_minus_the_damping(law):
    V_dot, rest = regulation(law, MODEL).lyapunov_derivative()
    dq1, dq2 = ARM.dq
    assert rest == 0
    assert sp.expand(V_dot + 6 * dq1**2 + 3 * dq2**2) == 0


def test_gains_above_alpha_give_one_equilibrium_and_below_several():
    for Kp, count in (((30, 30), 1), ((10, 4), 3)):
        reg = regulation("pd", ARM, Kp=Kp)
        bound = certified_norm_bound(reg.perturbation_jacobian, reg.q, [-np.pi] * 2,
                                     [np.pi] * 2)
        found = certified_roots(list(reg.equations), reg.q, *BOX)
        assert found.complete and len(found.roots) == count
        assert (min(Kp) > bound.upper) == (count == 1)
    # alpha = sup |dg/dq| = g0 (m1 d1 + m2 l1 + m2 d2) + ..., attained at q = (-pi/2, 0)
    assert 25.0 < bound.lower <= bound.upper < 26.0


@pytest.mark.slow
def test_each_equilibrium_is_confirmed_by_simulation_from_a_nearby_start():
    reg = regulation("pd", ARM)
    numeric = reg.numeric()
    found = certified_roots(list(reg.equations), reg.q, *BOX)
    plant = compile_dynamics(ARM, backend="numpy")
    stiffness = numeric.stiffness(found.roots)
    stable = np.linalg.eigvalsh(stiffness).min(axis=1) > 0
    assert stable.tolist() == [True, False, True]
    starts = []
    for q, H, ok in zip(found.roots, stiffness, stable, strict=True):
        direction = np.ones(2) if ok else np.linalg.eigh(H)[1][:, 0]
        starts.append(q + 0.03 * direction)
    starts_array = np.array(starts)
    # at rest at each equilibrium the robot does not accelerate
    rest = plant.forward(found.roots, 0 * found.roots, numeric.torque(found.roots,
                                                                      0 * found.roots))
    assert np.abs(rest).max() < 1e-10
    rate = closed_loop_rate(plant, numeric.Kp, numeric.Kd, starts_array)
    runs = simulate_feedback(plant, numeric.torque, starts_array, 0 * starts_array, T=8.0,
                             dt=0.01, rate=rate, record_every=100)
    final = runs.q[:, -1]
    for k, ok in enumerate(stable):
        distance = np.abs(final[k] - found.roots[k]).max()
        assert (distance < 1e-3) == bool(ok)


@pytest.mark.slow
def test_a_spatial_arm_dh_has_its_equilibria_certified_too():
    from armkit.model import DHLink, dh_chain

    links = [DHLink("R", a=0, alpha=sp.pi / 2, d=sp.Rational(1, 2), mass=5,
                    com=(0, -sp.Rational(1, 4), 0), inertia=sp.diag(0.1, 0.05, 0.1)),
             DHLink("R", a=sp.Rational(4, 5), mass=3, com=(-sp.Rational(2, 5), 0, 0),
                    inertia=sp.diag(0.02, 0.16, 0.16)),
             DHLink("R", a=sp.Rational(3, 5), mass=2, com=(-sp.Rational(3, 10), 0, 0),
                    inertia=sp.diag(0.01, 0.06, 0.06))]
    arm = dh_chain(links, gravity=(0, 0, -sp.Rational(981, 100)))
    model = mismatched_robot(arm, [0.9, 0.9, 0.9])
    eom = derive_dynamics(arm)
    Kp = np.diag([50.0, 80.0, 40.0])
    qd = sp.Matrix([sp.Rational(3, 10), sp.Rational(1, 2), -sp.Rational(4, 5)])
    reg = Regulation(eom, derive_dynamics(model), "pd-constant-gravity", exact_matrix(Kp),
                     exact_matrix(np.diag([10.0, 12.0, 6.0])), qd)
    found = certified_roots(list(reg.equations), reg.q, [-3.0] * 3, [3.0] * 3)
    assert found.complete and len(found.roots) == 1
    plant, model_plant = (compile_dynamics(r, backend="numpy") for r in (arm, model))
    q, target = found.roots[0], np.array(qd, dtype=float).reshape(-1)
    assert np.abs(Kp @ (target - q) - (plant.g(q) - model_plant.g(target))).max() < 1e-10
    bound = certified_norm_bound(reg.perturbation_jacobian, reg.q, [-np.pi] * 3, [np.pi] * 3)
    assert 40.0 > bound.upper >= bound.lower > 0  # Kp_min = 40 > alpha: unique, as found
