"""Small ``identification`` specs and one solved model shared by the tests of the kind."""

from __future__ import annotations

import pytest

ARM2 = """armkit = 1
kind = "identification"
title = "planar 2R"
positive = ["m1", "m2", "d1", "d2", "I1", "I2", "g0"]
[params]
l1 = 0.5
m1 = 5.0
m2 = 3.0
d1 = 0.25
d2 = 0.18
I1 = 0.12
I2 = 0.05
g0 = 9.81
[robot]
gravity = [0, "-g0"]
[[robot.planar]]
joint = "R"
length = "l1"
com = "d1"
mass = "m1"
inertia = "I1"
[[robot.planar]]
joint = "R"
length = 0.4
com = "d2"
mass = "m2"
inertia = "I2"
"""

EXCITATION = """[excitation]
qd = ["0.9*sin(1.3*t) + 0.3*sin(3.1*t)", "1.1*cos(0.9*t) - 0.4*sin(2.3*t)"]
T = 6.0
dt = 0.02
"""

NOISELESS = ARM2 + EXCITATION + """[noise]
torque_std = 0
"""

NOISY = ARM2 + EXCITATION + """[noise]
torque_std = [0.2, 0.1]
seed = 3
runs = 0
[validation]
qd = ["0.5*sin(2*t)", "0.7*cos(1.7*t)"]
T = 3.0
[reference]
rank = 4
[reference.coefficients]
a2 = "m2*l1*d2"
a5 = "g0*m2*d2"
"""


@pytest.fixture(scope="session")
def noiseless():
    """Return the noiseless 2R identification (inputs, result)."""
    from armkit.kinds.identification.compute import identify
    from armkit.kinds.identification.inputs import read
    from armkit.spec.document import parse_spec

    inputs = read(parse_spec(NOISELESS, "arm2.toml"))
    return inputs, identify(inputs)
