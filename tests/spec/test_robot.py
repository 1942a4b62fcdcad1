"""Robots built from specs, and the physical checks on their data."""

import pytest
import sympy as sp

from armkit.errors import ModelError, PhysicalValueError, SpecError
from armkit.model import derive_dynamics
from armkit.spec import robot_from_spec
from armkit.spec.document import parse_spec

HEAD = 'armkit = 1\nkind = "dynamics"\n'


def spec(text):
    return parse_spec(HEAD + text, "test.toml")


def test_planar_spec_with_params():
    s = spec('positive = ["l1"]\n[params]\nm = 2.0\n[[robot.planar]]\njoint = "R"\n'
             'length = "l1"\ncom = "l1/2"\nmass = "m"\ninertia = "m*l1^2/12"\n')
    robot = robot_from_spec(s)
    M = derive_dynamics(robot).M
    l1 = s.symbols["l1"]
    assert sp.simplify(M[0, 0] - s.symbols["m"] * l1**2 / 3) == 0
    assert robot.params == {s.symbols["m"]: 2.0}


def test_dh_spec_and_inertia_forms():
    s = spec('[robot]\ntool = [0.1, 0, 0]\n[[robot.dh]]\njoint = "R"\na = 0.5\nalpha = "pi/2"\n'
             'mass = 1\ncom = [-0.25, 0, 0]\ninertia = [0.01, 0.02, 0.02]\n'
             '[[robot.dh]]\njoint = "P"\nmass = 1\ninertia = [0.01, 0.01, 0.01, 0, 0, 0]\n')
    robot = robot_from_spec(s)
    assert robot.joint_types == ("R", "P")
    assert robot.bodies[0].inertia == sp.diag(sp.Rational(1, 100), sp.Rational(1, 50),
                                              sp.Rational(1, 50))


def test_two_forms_rejected_with_line():
    s = spec('[[robot.planar]]\njoint = "R"\n[[robot.dh]]\njoint = "R"\n')
    with pytest.raises(SpecError, match="exactly one of"):
        robot_from_spec(s)


def test_negative_mass_located():
    s = spec('[[robot.planar]]\njoint = "R"\nlength = 1\nmass = -2\n')
    with pytest.raises(PhysicalValueError, match=r"mass must be >= 0") as info:
        robot_from_spec(s)
    assert info.value.line == 6  # the line of the mass key itself


def test_negative_mass_through_params():
    s = spec('[params]\nm = -1.0\n[[robot.planar]]\njoint = "R"\nlength = 1\nmass = "m"\n')
    with pytest.raises(PhysicalValueError, match="mass must be >= 0, got -1"):
        robot_from_spec(s)


def test_non_psd_and_triangle_inequality():
    bad = spec('[[robot.dh]]\njoint = "R"\nmass = 1\ninertia = [1, -0.5, 1]\n')
    with pytest.raises(PhysicalValueError, match="positive semidefinite"):
        robot_from_spec(bad)
    triangle = spec('[[robot.dh]]\njoint = "R"\nmass = 1\ninertia = [0.1, 0.1, 1.0]\n')
    notes = robot_from_spec(triangle).notes
    assert len(notes) == 1 and notes[0].startswith(
        "[[robot.dh]] row 1: the principal moments 0.1, 0.1, 1 kg m² break the triangle "
        "inequality (0.1 + 0.1 < 1")


def test_exact_zero_inertia_never_refused_through_rounding():
    # 1e-300 * 1e-300 underflows; a product of rotations gives -1.2e-122 for an exact zero
    s = spec('[[robot.planar]]\njoint = "R"\nlength = 1\nmass = 0\n'
             'inertia = "0.35 * cos(pi/2)^2 - 1.21e-122"\n')
    robot = robot_from_spec(s)
    assert robot.notes[0].endswith("massless (mass = 0), an idealization.")


def test_negative_length_rejected():
    s = spec('[[robot.planar]]\njoint = "R"\nlength = -1\nmass = 1\n')
    with pytest.raises(PhysicalValueError, match="length must be >= 0"):
        robot_from_spec(s)


def test_bodies_form_needs_ordered_coordinates():
    s = spec('[robot]\nq = ["a", "b"]\ntip = [0, 0]\n[[robot.bodies]]\nmass = 1\n'
             'com = [0, 0]\n')
    with pytest.raises(SpecError, match=r"q must name the coordinates in order"):
        robot_from_spec(s)


def test_kinematic_only_robot_has_no_dynamics():
    s = spec('[[robot.planar]]\njoint = "R"\nlength = 1\n')
    robot = robot_from_spec(s)
    assert not robot.inertial
    with pytest.raises(ModelError, match="no inertial data"):
        derive_dynamics(robot)
