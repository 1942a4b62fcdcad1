"""The Robotics Toolbox's Puma 560 and Stanford arm, as published, with motors and friction.

armkit's built-ins ``robots/puma560-dynamics`` and ``robots/stanford-dynamics`` carry the
Toolbox's link data, rotor inertias Jm, gear ratios G and motor friction B, Tc (referred to
the joint: G² B and |G| Tc). They are compared with

* the values the Toolbox's own tests assert at ``qn`` (tests/test_DHRobot.py of
  robotics-toolbox-python: ``test_inertia``, ``test_inertia_x``, ``test_rne``; 4 decimals);
* the Toolbox itself (``inertia``, ``rne``, ``friction``, ``inertia_x``) at random states;
* Pinocchio with ``armature = G² Jm`` for M.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.analysis.cartesian.inertia import cartesian_inertia
from armkit.analysis.cartesian.numeric import CartesianFunctions, evaluate
from armkit.analysis.cartesian.spatial import inertia_at
from armkit.spec import robot_from_spec
from armkit.spec.builtin import resolve_builtin
from armkit.spec.document import load_spec

pytestmark = pytest.mark.slow  # another library as the oracle

rtb = pytest.importorskip("roboticstoolbox")
pin = pytest.importorskip("pinocchio")

RTOL = 1e-12
QN = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
STATES = 20


def builtin_robot(name: str):
    (path,) = resolve_builtin(f"robots/{name}")
    return robot_from_spec(load_spec(path))


@pytest.fixture(scope="module")
def puma():
    return builtin_robot("puma560-dynamics"), rtb.models.DH.Puma560()


@pytest.fixture(scope="module")
def stanford():
    return builtin_robot("stanford-dynamics"), rtb.models.DH.Stanford()


def relative(a, b) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(b).max())


def random_q(toolbox, rng, count=STATES):
    low, high = toolbox.qlim
    return rng.uniform(low, high, (count, toolbox.n))


def pinocchio_model(toolbox):
    """Build the same DH chain in Pinocchio, rotor inertias as armature (G² Jm)."""
    def rx(angle):
        c, s = np.cos(angle), np.sin(angle)
        return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])

    def rz(angle):
        c, s = np.cos(angle), np.sin(angle)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])

    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    parent, placement = 0, pin.SE3.Identity()
    for i, link in enumerate(toolbox.links):
        joint = pin.JointModelPZ() if link.isprismatic else pin.JointModelRZ()
        parent = model.addJoint(parent, joint, placement, f"joint{i + 1}")
        fixed = (pin.SE3(rz(link.theta if link.isprismatic else 0.0),
                         np.array([0.0, 0.0, 0.0 if link.isprismatic else link.d]))
                 * pin.SE3(rx(link.alpha), np.array([link.a, 0.0, 0.0])))
        model.appendBodyToJoint(parent, pin.Inertia(link.m, np.array(link.r),
                                                    np.asarray(link.I)), fixed)
        placement = fixed
    model.armature = np.array([link.G**2 * link.Jm for link in toolbox.links])
    return model


# ------------------------------------------------------------------------------------------
# M with the reflected rotor inertias (numbers summed link by link: exact, fast)
# ------------------------------------------------------------------------------------------
def test_puma_inertia_matches_the_toolbox_test_values_at_qn(puma):
    robot, _ = puma
    # robotics-toolbox-python tests/test_DHRobot.py::test_inertia (4 decimals)
    stated = np.array([[3.6594, -0.4044, 0.1006, -0.0025, 0.0000, -0.0000],
                       [-0.4044, 4.4137, 0.3509, 0.0000, 0.0024, 0.0000],
                       [0.1006, 0.3509, 0.9378, 0.0000, 0.0015, 0.0000],
                       [-0.0025, 0.0000, 0.0000, 0.1925, 0.0000, 0.0000],
                       [0.0000, 0.0024, 0.0015, 0.0000, 0.1713, 0.0000],
                       [-0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.1941]])
    np.testing.assert_allclose(inertia_at(robot, QN), stated, atol=5e-5)


@pytest.mark.parametrize("arm", ["puma", "stanford"])
def test_inertia_matches_the_toolbox_and_pinocchio_with_armature(arm, request):
    robot, toolbox = request.getfixturevalue(arm)
    model = pinocchio_model(toolbox)
    data = model.createData()
    for q in random_q(toolbox, np.random.default_rng(3), 6):
        M = inertia_at(robot, q)
        assert relative(M, toolbox.inertia(q)) < RTOL
        Mp = pin.crba(model, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert relative(M, Mp) < RTOL


def test_friction_matches_the_toolbox(puma):
    robot, toolbox = puma
    dq = np.random.default_rng(4).uniform(-2, 2, (STATES, 6))
    dq[0] = [0.0, 1.0, -1.0, 0.0, 2.0, -2.0]  # Coulomb friction is zero at rest
    f = sp.lambdify([robot.dq], robot.drive.friction(robot.dq), "numpy")
    for v in dq:
        # the Toolbox returns the friction acting on the joint (the negative of the torque)
        assert relative(np.asarray(f(v), dtype=float)[:, 0], -toolbox.friction(v)) < RTOL


# ------------------------------------------------------------------------------------------
# the operational-space inertia, 6 x 6 (geometric Jacobian) and 3 x 3
# ------------------------------------------------------------------------------------------
def test_puma_inertia_x_matches_the_toolbox(puma):
    robot, toolbox = puma
    functions = CartesianFunctions.compile(cartesian_inertia(robot, "pose"))
    # robotics-toolbox-python tests/test_DHRobot.py::test_inertia_x (4 decimals)
    stated = np.array([[17.2954, -2.7542, -9.6233, -0.0000, 0.2795, 0.0000],
                       [-2.7542, 12.1909, 1.2459, -0.3254, -0.0703, -0.9652],
                       [-9.6233, 1.2459, 13.3348, -0.0000, 0.2767, -0.0000],
                       [-0.0000, -0.3254, -0.0000, 0.1941, 0.0000, 0.1941],
                       [0.2795, -0.0703, 0.2767, 0.0000, 0.1713, 0.0000],
                       [0.0000, -0.9652, -0.0000, 0.1941, 0.0000, 0.5791]])
    np.testing.assert_allclose(evaluate(functions, QN).Mp, stated, atol=5e-5)
    for q in random_q(toolbox, np.random.default_rng(5), 4):
        # conditioning of (J M^-1 J^T)^-1 costs digits: both routes solve the same system
        assert relative(evaluate(functions, q).Mp, toolbox.inertia_x(q, representation=None)
                        ) < 1e-9


def test_puma_singular_set_is_named(puma):
    robot, _ = puma
    ci = cartesian_inertia(robot, "pose")
    roles = sorted(f.role for f in ci.decoupling.factors)
    assert roles == ["elbow", "shoulder", "wrist"]
    # the factored det J agrees with det J of the Toolbox's geometric Jacobian
    f = sp.lambdify([robot.q], ci.detJ)
    toolbox = rtb.models.DH.Puma560()
    for q in random_q(toolbox, np.random.default_rng(6), 5):
        assert abs(f(q) - np.linalg.det(toolbox.jacob0(q))) < 1e-12 * max(1.0, abs(f(q)))


# ------------------------------------------------------------------------------------------
# the whole inverse dynamics u = (M + B_m) ddq + c + g + friction (the derived model)
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def puma_u(puma):
    from armkit.model import derive_dynamics
    from armkit.numeric.evaluate import numeric_function

    robot, _ = puma
    eom = derive_dynamics(robot)
    return numeric_function(eom.u, [robot.q, robot.dq, robot.ddq], what="u")


def test_puma_rne_matches_the_toolbox_test_values_at_qn(puma_u):
    z, o = np.zeros(6), np.ones(6)
    # robotics-toolbox-python tests/test_DHRobot.py::test_rne (tr0..tr3, 4 decimals)
    stated = {(0, 0): [-0.0000, 31.6399, 6.0351, 0.0000, 0.0283, 0],
              (0, 1): [3.35311, 36.0025, 7.42596, 0.190043, 0.203441, 0.194133],
              (1, 1): [32.4952, 60.867, 17.7436, 1.45452, 1.29911, 0.713781],
              (1, 0): [29.1421, 56.5044, 16.3528, 1.26448, 1.12392, 0.519648]}
    for (v, a), tau in stated.items():
        u = puma_u(QN, o if v else z, o if a else z)[:, 0]
        np.testing.assert_allclose(u, tau, atol=5e-5)


def test_puma_rne_matches_the_toolbox_at_random_states(puma, puma_u):
    _, toolbox = puma
    rng = np.random.default_rng(7)
    for q in random_q(toolbox, rng, 6):
        dq, ddq = rng.uniform(-2, 2, (2, 6))
        # the compact route rounds its coefficients to 12 significant digits
        assert relative(puma_u(q, dq, ddq)[:, 0], toolbox.rne(q, dq, ddq)) < 1e-11


def test_stanford_inertia_x_and_singular_set(stanford):
    robot, toolbox = stanford
    ci = cartesian_inertia(robot, "pose")
    assert sorted(f.role for f in ci.decoupling.factors) == ["arm", "shoulder", "wrist"]
    functions = CartesianFunctions.compile(ci)
    f = sp.lambdify([robot.q], ci.detJ)
    for q in random_q(toolbox, np.random.default_rng(8), 3):
        assert relative(evaluate(functions, q).Mp, toolbox.inertia_x(q, representation=None)
                        ) < 1e-9
        assert abs(f(q) - np.linalg.det(toolbox.jacob0(q))) < 1e-12 * max(1.0, abs(f(q)))


def test_puma_closed_form_singularities_make_the_toolbox_jacobian_singular(puma):
    from armkit.analysis.cartesian.conditions import singular_set

    robot, toolbox = puma
    found = {s.name.split()[0]: s for s in singular_set(cartesian_inertia(robot, "pose"))}
    assert set(found) == {"elbow", "shoulder", "wrist"}
    q = np.array([0.2, 0.4, 0.3, 0.1, 0.7, 0.5])
    scale = abs(np.linalg.det(toolbox.jacob0(q)))
    for name, joint in (("elbow", 2), ("shoulder", 1), ("wrist", 4)):
        (solution,) = found[name].solutions
        text = solution.split(" = ")[1].split(" (any")[0]
        rhs = sp.sympify(text.replace(" + k*pi", "").replace("k*pi", "0"))
        at = q.copy()
        values = {sp.Symbol(s.name): v for s, v in zip(robot.q, q, strict=True)}
        at[joint] = float(rhs.subs(values))
        assert abs(np.linalg.det(toolbox.jacob0(at))) < 1e-12 * scale, name
