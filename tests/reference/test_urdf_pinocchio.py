"""URDF robots against Pinocchio loading the same file.

armkit reads the URDF with yourdfpy and folds fixed joints itself; Pinocchio parses it
with its own reader. Both are compared at 20 seeded random states: M, c, the Coriolis
matrix (c = C q̇), g, u (inverse dynamics), the tip Jacobian J (LOCAL_WORLD_ALIGNED:
linear velocity of the tip, angular velocity, base axes) and J̇ (UR5 and pendulum),
relative error <= 1e-12.
The UR5 and the double pendulum take the closed form (Fourier sums); the Panda, whose
closed form is over budget, the recursive Newton–Euler route, which the UR5 also takes as
a second route.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from armkit.model.dynamics import derive_dynamics
from armkit.model.kinematics import geometric_jacobian, time_derivative
from armkit.model.series import ClosedFormTooLarge
from armkit.model.urdf import read_urdf, urdf_robot
from armkit.numeric.evaluate import numeric_function
from armkit.numeric.recursive import RecursiveDynamics

pytestmark = pytest.mark.slow  # another library as the oracle

pin = pytest.importorskip("pinocchio")

STATES = 20
RTOL = 1e-12
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _robots_dir() -> Path:
    """Return the robots folder of the example-robot-data package (a data-only wheel)."""
    from importlib import metadata

    try:
        found = metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots")
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed")
    return Path(str(found))


CASES = {"ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
         "pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", None),
         "panda": ("panda_description/urdf/panda.urdf", "panda_hand")}


@dataclass
class Loaded:
    name: str
    chain: object
    robot: object
    model: object
    tip: int


@pytest.fixture(scope="module", params=list(CASES))
def loaded(request) -> Loaded:
    relative, tip = CASES[request.param]
    path = _robots_dir() / relative
    chain = read_urdf(path, tip=tip)
    robot = urdf_robot(chain)
    model = pin.buildModelFromUrdf(str(path))
    locked = [model.getJointId(name) for name in chain.locked]
    if locked:
        model = pin.buildReducedModel(model, locked, pin.neutral(model))
    return Loaded(request.param, chain, robot, model, model.getFrameId(chain.tip))


def _states(n: int):
    rng = np.random.default_rng(15)
    return (rng.uniform(-np.pi, np.pi, (STATES, n)), rng.uniform(-2, 2, (STATES, n)),
            rng.uniform(-3, 3, (STATES, n)))


def _close(ours, theirs, what):
    scale = max(1.0, float(np.abs(theirs).max()))
    error = float(np.abs(np.asarray(ours) - theirs).max()) / scale
    assert error <= RTOL, f"{what}: relative error {error:.3g}"


def _pinocchio(case: Loaded, Q, V, A):
    model = case.model
    data = model.createData()
    out: dict[str, list] = {k: [] for k in ("M", "c", "C", "g", "u", "J", "Jdot")}
    for q, v, a in zip(Q, V, A, strict=True):
        M = pin.crba(model, data, q)
        out["M"].append(np.triu(M) + np.triu(M, 1).T)
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        out["g"].append(g)
        out["c"].append(pin.nonLinearEffects(model, data, q, v) - g)
        out["C"].append(pin.computeCoriolisMatrix(model, data, q, v).copy())
        out["u"].append(pin.rnea(model, data, q, v, a).copy())
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        out["J"].append(pin.getFrameJacobian(model, data, case.tip, LWA).copy())
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        out["Jdot"].append(pin.getFrameJacobianTimeVariation(model, data, case.tip, LWA).copy())
    return {k: np.array(v) for k, v in out.items()}


def test_dynamics_agree_with_pinocchio(loaded):
    robot = loaded.robot
    Q, V, A = _states(robot.n)
    theirs = _pinocchio(loaded, Q, V, A)
    for backend in ("auto", "numpy"):  # the compiled kernels and the NumPy routine
        recursive = RecursiveDynamics.of(robot, backend=backend)
        assert recursive.compiled == (backend == "auto")
        _close(recursive.M(Q), theirs["M"], f"M (recursive, {backend})")
        _close(recursive.c(Q, V), theirs["c"], f"c (recursive, {backend})")
        _close(recursive.g(Q), theirs["g"], f"g (recursive, {backend})")
        _close(recursive.u(Q, V, A), theirs["u"], f"u (recursive, {backend})")
    try:
        eom = derive_dynamics(robot)
    except ClosedFormTooLarge:
        assert loaded.name == "panda"  # only the 7-DOF arm is over the budget
        return
    series = eom.series
    M, c, g, u = series.evaluate(Q, V, A)
    for name, value in (("M", M), ("c", c), ("g", g), ("u", u)):
        _close(value, theirs[name], f"{name} (closed form)")
    S = series.coriolis_matrix(Q, V)
    _close(np.einsum("bij,bj->bi", S, V), theirs["c"], "S dq")
    _close(S, theirs["C"], "Coriolis matrix")
    assert eom.skew_check


def test_jacobians_agree_with_pinocchio(loaded):
    robot = loaded.robot
    Q, V, _ = _states(robot.n)
    theirs = _pinocchio(loaded, Q, V, V)
    _close(RecursiveDynamics.of(robot).jacobian(Q), theirs["J"], "J (numeric)")
    J = geometric_jacobian(robot)
    _close(numeric_function(J, [robot.q])(Q), theirs["J"], "J")
    if loaded.name == "panda":  # J-dot of the 7-DOF arm: compiling it costs ~10 s
        return
    ours_Jdot = numeric_function(time_derivative(J, robot), [robot.q, robot.dq])(Q, V)
    _close(ours_Jdot, theirs["Jdot"], "Jdot")


def test_folding_is_independent_of_the_tip_link():
    """The UR5 up to tool0 (folding ee_link, tool0) has the dynamics up to wrist_3_link."""
    path = _robots_dir() / CASES["ur5"][0]
    short = urdf_robot(read_urdf(path, tip="wrist_3_link"))
    long = urdf_robot(read_urdf(path, tip="tool0"))
    Q, V, A = _states(6)
    _close(RecursiveDynamics.of(long).u(Q, V, A), RecursiveDynamics.of(short).u(Q, V, A),
           "u")
