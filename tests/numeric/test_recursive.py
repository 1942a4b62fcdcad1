"""The recursive Newton–Euler route equals the closed form, DH chains with a prismatic joint.

A Stanford-like arm (standard DH, joint 3 prismatic, numbers only) takes the compact
closed form; RNEA from the same chain description is a second, independent route. The
closed form keeps full double precision: 4/15 stays the double 4/15.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.model import DHLink, derive_dynamics, dh_chain
from armkit.model.compact import Fourier
from armkit.numeric.recursive import RecursiveDynamics

HALF_PI = sp.pi / 2
# Stanford arm (the Toolbox's mdl_stanford), row 5's tensor made to satisfy the triangle
# inequality (this test is about the routes, not the published data)
ROWS = [("R", 0, -HALF_PI, 0.412, 0, 9.29, (0, 0.0175, -0.1105), (0.276, 0.255, 0.071)),
        ("R", 0, HALF_PI, 0.154, 0, 5.01, (0, -1.054, 0), (0.108, 0.018, 0.1)),
        ("P", 0.0203, 0, 0, -HALF_PI, 4.25, (0, 0, -6.447), (2.51, 2.51, 0.006)),
        ("R", 0, -HALF_PI, 0, 0, 1.08, (0, 0.092, -0.054), (0.002, 0.001, 0.001)),
        ("R", 0, HALF_PI, 0, 0, 0.63, (0, 0.566, 0.003), (0.003, 0.003, 0.0004)),
        ("R", 0, 0, 0.263, 0, 0.51, (0, 0, 1.554), (0.013, 0.013, 0.0003))]


def stanford():
    links = [DHLink(j, sp.Float(a), alpha, sp.Float(d), theta, sp.Float(m),
                    tuple(sp.Float(c) for c in com), sp.diag(*[sp.Float(x) for x in inertia]))
             for j, a, alpha, d, theta, m, com, inertia in ROWS]
    return dh_chain(links, gravity=(0, 0, -9.81), name="Stanford-like")


@pytest.mark.slow  # a 6-DOF closed form
def test_closed_form_equals_recursive_newton_euler_with_a_prismatic_joint():
    robot = stanford()
    eom = derive_dynamics(robot)
    assert robot.joint_types[2] == "P" and eom.series is not None and eom.skew_check
    rng = np.random.default_rng(21)
    Q, V, A = (rng.uniform(-2, 2, (20, 6)) for _ in range(3))
    Q[:, 2] = rng.uniform(0.1, 0.9, 20)
    M, c, g, u = eom.series.evaluate(Q, V, A)
    recursive = RecursiveDynamics.of(robot)
    for name, ours, theirs in (("M", M, recursive.M(Q)), ("c", c, recursive.c(Q, V)),
                               ("g", g, recursive.g(Q)), ("u", u, recursive.u(Q, V, A))):
        scale = np.abs(theirs).max()
        assert np.abs(ours - theirs).max() <= 1e-12 * scale, name
    # the printed closed form evaluates to the same numbers (full-precision coefficients)
    printed = sp.lambdify([robot.q], eom.M, "numpy")
    np.testing.assert_allclose(printed(Q[0]), M[0], rtol=0, atol=1e-12 * np.abs(M).max())


def test_coefficients_keep_full_double_precision():
    value = Fourier.constant(1, 4 / 15).to_sympy(sp.symbols("q1:2"))
    assert float(value) == 4 / 15 and str(value) == "0.26666666666666666"
    tiny = (Fourier.constant(2, 1.0) + Fourier.wave(2, 1).scale(1e-14)).to_sympy(
        sp.symbols("q1 q2"))
    assert len(tiny.args) == 2  # a real 1e-14 term is kept, not cut at 1e-11
