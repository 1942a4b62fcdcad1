"""Drive train and friction: reflected rotor inertia and F_v dq + F_s sgn(dq) in the model."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.errors import PhysicalValueError
from armkit.model import PlanarLink, derive_dynamics, planar_chain
from armkit.model.drive import DriveTrain, JointDrive, check_drive
from armkit.numeric.evaluate import numeric_dynamics
from armkit.spec import robot_from_spec
from armkit.spec.document import parse_spec

I_m, k_r, F_v, F_s = sp.symbols("I_m k_r F_v F_s", positive=True)


def arm_2r(drive: DriveTrain | None):
    from dataclasses import replace

    links = [PlanarLink("R", 1, sp.Rational(1, 2), 2, sp.Rational(1, 6)),
             PlanarLink("R", 1, sp.Rational(1, 2), 1, sp.Rational(1, 12))]
    return replace(planar_chain(links, gravity=(0, -9.81)), drive=drive)


def test_reflected_inertia_adds_to_the_diagonal_only():
    rigid = derive_dynamics(arm_2r(None))
    driven = derive_dynamics(arm_2r(DriveTrain((JointDrive(I_m, k_r), JointDrive()))))
    assert sp.simplify(driven.M - rigid.M - sp.diag(k_r**2 * I_m, 0)) == sp.zeros(2, 2)
    # a constant B_m leaves the Christoffel symbols, c, S and g unchanged
    assert driven.c == rigid.c and driven.S == rigid.S and driven.g == rigid.g
    assert driven.friction is None and driven.skew_check.passed
    dq1 = driven.robot.dq[0]
    assert sp.expand(driven.kinetic - rigid.kinetic - k_r**2 * I_m * dq1**2 / 2) == 0


def test_friction_joins_u_in_textbook_form():
    eom = derive_dynamics(arm_2r(DriveTrain((JointDrive(viscous=F_v, coulomb=F_s),
                                             JointDrive()))))
    dq1, dq2 = eom.robot.dq
    assert eom.friction == sp.Matrix([F_v * dq1 + F_s * sp.sign(dq1), 0])
    expected = sp.Matrix(eom.M) * sp.Matrix(eom.robot.ddq) + eom.c + eom.g + eom.friction
    assert sp.expand(eom.u - expected) == sp.zeros(2, 1)


def test_asymmetric_coulomb_matches_the_toolbox_convention():
    # the Toolbox's own test: B = 3, G = 2, Tc = [2, -1] on the motor side give -16, -28
    # at qd = 1, 2 (its friction() is the negative of the torque); joint side G^2 B, |G| Tc
    drive = DriveTrain((JointDrive(viscous=12, coulomb=4, coulomb_negative=-2),))
    dq = sp.Symbol("dq1", real=True)
    f = sp.lambdify(dq, drive.friction((dq,))[0, 0])
    assert [f(1.0), f(2.0), f(-1.0), f(0.0)] == [16.0, 28.0, -14.0, 0.0]


def test_negative_values_are_refused():
    with pytest.raises(PhysicalValueError, match="motor_inertia must be >= 0, got -1"):
        check_drive(JointDrive(motor_inertia=sp.Integer(-1)), {}, "row 1")
    with pytest.raises(PhysicalValueError, match=r"coulomb \(for dq < 0\) must be <= 0"):
        check_drive(JointDrive(coulomb=sp.Integer(1), coulomb_negative=sp.Integer(1)), {},
                    "row 1")


def test_spec_keys_on_joint_rows():
    text = ('armkit = 1\nkind = "dynamics"\n[[robot.planar]]\njoint = "R"\nlength = 1\n'
            'mass = 1\nmotor_inertia = 0.01\ngear_ratio = -10\nviscous = 0.5\n'
            'coulomb = [0.3, -0.2]\n[[robot.planar]]\njoint = "P"\nmass = 1\n')
    robot = robot_from_spec(parse_spec(text, "drive.toml"))
    first, second = robot.drive.joints
    assert first.reflected == 1 and first.coulomb_negative == sp.Rational(-1, 5)
    assert second == JointDrive()


def test_friction_dissipates_energy_in_simulation():
    """Unforced motion from rest at an angle: the total energy only decreases with friction."""
    robot = arm_2r(DriveTrain((JointDrive(sp.Rational(1, 100), 5, sp.Rational(1, 2),
                                          sp.Rational(1, 10)),
                               JointDrive(viscous=sp.Rational(1, 5)))))
    eom = derive_dynamics(robot)
    plant = numeric_dynamics(eom)
    energy = sp.lambdify([robot.q, robot.dq], eom.kinetic + eom.potential)
    x = np.array([0.6, -0.4, 0.0, 0.0])
    dt, energies = 2e-3, []
    for _ in range(400):
        def f(s):
            return np.concatenate([s[2:], plant.forward(s[:2], s[2:], np.zeros(2))])
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        energies.append(energy(x[:2], x[2:]))
    assert np.all(np.diff(energies) < 1e-9) and energies[0] - energies[-1] > 1e-2
