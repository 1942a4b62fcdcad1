r"""The operational-space inertia of URDF robots against Pinocchio loading the same file.

armkit's Cartesian-inertia route (``cartesian_inertia(robot, task)``, compiled by
``CartesianFunctions``, evaluated by ``evaluate``) is compared at 20 seeded random
configurations with Pinocchio's :math:`\Lambda = (J M^{-1} J^T)^{-1}`, where M is
``pin.crba`` and J the tip frame's Jacobian in ``LOCAL_WORLD_ALIGNED`` (linear, then angular
velocity: armkit's 6-D ``pose`` task; its first three rows: the ``position`` task), and
so are M, J and the mobility matrix J M⁻¹ Jᵀ on the way. The double pendulum has two
joints, so neither task has a Λ: armkit refuses both, and Pinocchio's J M⁻¹ Jᵀ is checked
to have rank 2 at most at the same configurations. The
Panda's J̇ (not compared in ``test_urdf_pinocchio.py``) is compared here as well.
"""

from __future__ import annotations

import numpy as np
import pytest

from armkit.analysis.cartesian.inertia import cartesian_inertia
from armkit.analysis.cartesian.numeric import CartesianFunctions, evaluate
from armkit.model.kinematics import geometric_jacobian, time_derivative
from armkit.model.urdf import read_urdf, urdf_robot
from armkit.numeric.evaluate import numeric_function

pytestmark = pytest.mark.slow  # another library as the oracle

pin = pytest.importorskip("pinocchio")

from tests.reference.test_urdf_pinocchio import CASES, _robots_dir  # noqa: E402

STATES = 20
RTOL = 1e-12
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
ROWS = {"position": slice(0, 3), "pose": slice(0, 6)}


def _load(name: str):
    relative, tip = CASES[name]
    path = _robots_dir() / relative
    chain = read_urdf(path, tip=tip)
    model = pin.buildModelFromUrdf(str(path))
    locked = [model.getJointId(joint) for joint in chain.locked]
    if locked:
        model = pin.buildReducedModel(model, locked, pin.neutral(model))
    return urdf_robot(chain), model, model.getFrameId(chain.tip)


def _relative(ours: np.ndarray, theirs: np.ndarray) -> float:
    return float(np.abs(ours - theirs).max() / max(1.0, np.abs(theirs).max()))


@pytest.mark.parametrize("task", ["position", "pose"])
@pytest.mark.parametrize("name", list(CASES))
def test_operational_space_inertia_agrees_with_pinocchio(name, task):
    robot, model, frame = _load(name)
    data = model.createData()
    if robot.n < ROWS[task].stop:  # the pendulum: refused, and rightly (rank 2 at most)
        with pytest.raises(ValueError, match="singular everywhere"):
            cartesian_inertia(robot, task)
        for q in np.random.default_rng(20).uniform(-np.pi, np.pi, (STATES, robot.n)):
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            J = pin.getFrameJacobian(model, data, frame, LWA)[ROWS[task]]
            mobility = J @ np.linalg.solve(pin.crba(model, data, q), J.T)
            assert np.linalg.matrix_rank(mobility) <= robot.n
        return
    functions = CartesianFunctions.compile(cartesian_inertia(robot, task))
    rng = np.random.default_rng(20)
    compared = 0
    for q in rng.uniform(-np.pi, np.pi, (STATES, robot.n)):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = pin.getFrameJacobian(model, data, frame, LWA)[ROWS[task]]
        mobility = J @ np.linalg.solve(M, J.T)
        value = evaluate(functions, q)
        assert _relative(value.M, M) <= RTOL, "M"
        assert _relative(value.J, J) <= RTOL, "J"
        assert _relative(value.mobility, mobility) <= RTOL, "J M^-1 J^T"
        assert not value.singular  # random configurations are regular
        Lambda = np.linalg.inv(mobility)
        # Lambda's own conditioning limits the agreement (both sides invert the same G)
        scale = np.linalg.cond(mobility)
        assert _relative(value.Mp, Lambda) <= RTOL * max(1.0, scale), "Lambda"
        compared += 1
    assert compared == STATES


def test_panda_jacobian_derivative_agrees_with_pinocchio():
    robot, model, frame = _load("panda")
    data = model.createData()
    rng = np.random.default_rng(21)
    Q = rng.uniform(-np.pi, np.pi, (STATES, robot.n))
    V = rng.uniform(-2, 2, (STATES, robot.n))
    J = geometric_jacobian(robot)
    ours = numeric_function(time_derivative(J, robot), [robot.q, robot.dq])(Q, V)
    for k, (q, v) in enumerate(zip(Q, V, strict=True)):
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pin.updateFramePlacements(model, data)
        theirs = pin.getFrameJacobianTimeVariation(model, data, frame, LWA)
        assert _relative(ours[k], theirs) <= RTOL, f"Jdot at state {k}"
