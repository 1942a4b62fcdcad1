r"""Pinocchio's joint-torque regressor as an independent route for identification.

A spatial 2R with every inertial parameter symbolic (mass, COM 3-vector, full inertia
tensor per link) is built in armkit (standard DH) and by hand in Pinocchio. Pinocchio's
regressor :math:`Y_\pi(q, \dot q, \ddot q)` acts on the 10 standard parameters per body
:math:`\pi = (m, mc_x, mc_y, mc_z, I_{xx}, I_{xy}, I_{yy}, I_{xz}, I_{yz}, I_{zz})` (at the
joint frame's origin). Stacked at seeded random states:

* the torques agree, :math:`W_\pi \pi = W_K \beta` (armkit's regressor of the identifiable
  parameters, the kinematic ones known, and their values);
* a linear map :math:`A` with :math:`W_\pi = W_K A` exists (least-squares residual ~ 0) and
  :math:`W_\pi` has the rank armkit finds symbolically, so both regressors span the same
  torques; then :math:`\beta = A\pi` for the true parameters and
  :math:`Y_\pi \pi' = Y_K (A \pi')` for any other :math:`\pi'` (checked at random).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.model import DHLink, derive_dynamics, dh_chain
from armkit.model.coefficients import dynamic_coefficients
from armkit.model.identifiable import identifiable_parameters
from armkit.model.regressor import base_parameters, from_coefficients
from armkit.numeric.evaluate import numeric_function

pytestmark = pytest.mark.slow  # another library as the oracle, and a spatial derivation

pin = pytest.importorskip("pinocchio")

LENGTHS = {"d1": 0.35, "l1": 0.3, "l2": 0.45}
G0 = 9.81


def _tensor(rng: np.random.Generator) -> np.ndarray:
    """Return a full inertia tensor with principal moments that satisfy the triangle inequality."""
    moments = rng.uniform(0.05, 0.1, 3)
    Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    return Q @ np.diag(moments) @ Q.T


def _link(i: int, values: dict, rng: np.random.Generator, **dh) -> DHLink:
    m = sp.Symbol(f"m{i}", positive=True)
    com = sp.symbols(f"rx{i} ry{i} rz{i}", real=True)
    xx, yy, zz, xy, xz, yz = sp.symbols(f"Ixx{i} Iyy{i} Izz{i} Ixy{i} Ixz{i} Iyz{i}", real=True)
    tensor = _tensor(rng)
    values[m] = rng.uniform(1.0, 4.0)
    values.update(zip(com, rng.uniform(-0.2, 0.2, 3), strict=True))
    values.update({xx: tensor[0, 0], yy: tensor[1, 1], zz: tensor[2, 2], xy: tensor[0, 1],
                   xz: tensor[0, 2], yz: tensor[1, 2]})
    inertia = sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return DHLink("R", mass=m, com=com, inertia=inertia, **dh)


def _se3(alpha: float = 0.0, a: float = 0.0, d: float = 0.0):
    c, s = np.cos(alpha), np.sin(alpha)
    rx = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    return pin.SE3(np.eye(3), np.array([0.0, 0.0, d])) * pin.SE3(np.eye(3), np.array(
        [a, 0.0, 0.0])) * pin.SE3(rx, np.zeros(3))


@pytest.fixture(scope="module")
def arms():
    """Build the same arm in armkit (symbolic, with values) and in Pinocchio."""
    rng = np.random.default_rng(18)
    values: dict = {sp.Symbol("g0", positive=True): G0}
    lengths = {name: sp.Symbol(name, positive=True) for name in LENGTHS}
    values.update({lengths[k]: v for k, v in LENGTHS.items()})
    links = [_link(1, values, rng, d=lengths["d1"], a=lengths["l1"], alpha=sp.pi / 2),
             _link(2, values, rng, a=lengths["l2"])]
    arm = dh_chain(links, gravity=(0, 0, -sp.Symbol("g0", positive=True)), params=values)
    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -G0])
    placements = [_se3(np.pi / 2, LENGTHS["l1"], LENGTHS["d1"]), _se3(a=LENGTHS["l2"])]
    parent, joint_placement = 0, pin.SE3.Identity()
    for i, (link, fixed) in enumerate(zip(links, placements, strict=True)):
        parent = model.addJoint(parent, pin.JointModelRZ(), joint_placement, f"joint{i + 1}")
        com = np.array([float(sp.sympify(c).subs(values)) for c in link.com])
        tensor = np.array(sp.Matrix(link.inertia).subs(values), dtype=float)
        model.appendBodyToJoint(parent, pin.Inertia(float(values[link.mass]), com, tensor),
                                fixed)
        joint_placement = fixed
    return arm, model


@pytest.fixture(scope="module")
def stacked(arms):
    """Stack W_K (armkit) and W_pi (Pinocchio) at seeded random states; β and π."""
    arm, model = arms
    base = base_parameters(from_coefficients(dynamic_coefficients(derive_dynamics(arm))), arm)
    found = identifiable_parameters(base, arm)
    YB = numeric_function(found.regressor, [arm.q, arm.dq, arm.ddq], params=arm.params)
    data = model.createData()
    rng = np.random.default_rng(5)
    WB, Wpin = [], []
    for _ in range(40):
        q, v, a = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2)
        WB.append(YB(q, v, a))
        Wpin.append(np.array(pin.computeJointTorqueRegressor(model, data, q, v, a)))
    beta = np.array([float(d.subs(arm.params)) for d in found.definitions])
    pi = np.concatenate([model.inertias[j].toDynamicParameters() for j in (1, 2)])
    return found, np.vstack(WB), np.vstack(Wpin), beta, pi


def test_torques_agree_with_pinocchio(stacked):
    _, WB, Wpin, beta, pi = stacked
    np.testing.assert_allclose(WB @ beta, Wpin @ pi, rtol=1e-9, atol=1e-9)


def test_a_linear_map_takes_pinocchio_parameters_to_the_base_parameters(stacked):
    found, WB, Wpin, beta, pi = stacked
    assert found.base.rank > found.rank  # l1 m2 ry2 and g0 m2 ry2: one unknown, known weights
    assert np.linalg.matrix_rank(Wpin) == found.rank == np.linalg.matrix_rank(WB)
    A = np.linalg.lstsq(WB, Wpin, rcond=None)[0]
    np.testing.assert_allclose(WB @ A, Wpin, atol=1e-9 * np.abs(Wpin).max())
    np.testing.assert_allclose(A @ pi, beta, rtol=1e-9, atol=1e-10)
    other = np.random.default_rng(9).uniform(-1, 1, pi.size)  # any parameters, physical or not
    np.testing.assert_allclose(Wpin @ other, WB @ (A @ other), atol=1e-9)
