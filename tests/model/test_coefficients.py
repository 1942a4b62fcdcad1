"""Dynamic coefficients found by armkit itself (never typed in)."""

import numpy as np
import pytest
import sympy as sp

from armkit.model import PlanarLink, derive_dynamics, planar_chain
from armkit.model.coefficients import dynamic_coefficients

l1, l2, l3, d1, d2, d3, m1, m2, m3, I1, I2, I3, g0 = sp.symbols(
    "l1 l2 l3 d1 d2 d3 m1 m2 m3 I1 I2 I3 g0", positive=True)


def test_planar_2r_slides_form():
    arm = planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("R", l2, d2, m2, I2)],
                       gravity=(0, -g0))
    k = dynamic_coefficients(derive_dynamics(arm))
    a1, a2, a3, a4, a5 = k.symbols
    q1, q2 = arm.q
    c1, c2, c12 = sp.cos(q1), sp.cos(q2), sp.cos(q1 + q2)
    assert sp.Matrix(k.M) == sp.Matrix([[a1 + 2 * a2 * c2, a3 + a2 * c2], [a3 + a2 * c2, a3]])
    assert sp.Matrix(k.g) == sp.Matrix([a4 * c1 + a5 * c12, a5 * c12])
    expected = [I1 + m1 * d1**2 + I2 + m2 * (l1**2 + d2**2), m2 * l1 * d2, I2 + m2 * d2**2,
                g0 * (m1 * d1 + m2 * l1), g0 * m2 * d2]
    for got, want in zip(k.definitions, expected, strict=True):
        assert sp.expand(got - want) == 0


@pytest.mark.slow
def test_regressor_reproduces_torque_3r():
    arm = planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("R", l2, d2, m2, I2),
                        PlanarLink("R", l3, d3, m3, I3)], gravity=(0, -g0))
    eom = derive_dynamics(arm)
    k = dynamic_coefficients(eom)
    a = sp.Matrix(k.definitions)
    rng = np.random.default_rng(7)
    symbols = sorted(eom.u.free_symbols, key=lambda s: s.name)
    for _ in range(5):
        values = dict(zip(symbols, rng.uniform(0.2, 1.5, len(symbols)), strict=True))
        direct = np.array(eom.u.subs(values), dtype=float)
        via_y = np.array((k.regressor * a).subs(values), dtype=float)
        np.testing.assert_allclose(direct, via_y, rtol=1e-10)
    # the coefficients are linearly independent polynomials of the parameters
    params = sorted(set().union(*[d.free_symbols for d in k.definitions]), key=lambda s: s.name)
    polys = [sp.Poly(d, *params).as_dict() for d in k.definitions]
    monomials = sorted({m for p in polys for m in p})
    matrix = sp.Matrix([[p.get(m, 0) for m in monomials] for p in polys])
    assert matrix.rank() == len(k.symbols) == 9


def test_integer_multiples_are_absorbed_the_textbook_way():
    """Uniform rods (I = m l²/12) on a 2-link DH arm: M = [[a1 + 2 a2 c2, a3 + a2 c2], ...]."""
    import numpy as np

    from armkit.model import DHLink, dh_chain
    from armkit.model.dynamics import derive_dynamics

    l1, l2, m1, m2, g0 = sp.symbols("l1 l2 m1 m2 g0", positive=True)
    rods = [DHLink("R", a=length, mass=m, com=(-length / 2, 0, 0),
                   inertia=sp.diag(0, m * length**2 / 12, m * length**2 / 12))
            for length, m in ((l1, m1), (l2, m2))]
    eom = derive_dynamics(dh_chain(rods, gravity=(0, -g0, 0)))
    k = dynamic_coefficients(eom)
    a1, a2, a3 = k.symbols[:3]
    q2 = eom.robot.q[1]
    assert sp.simplify(k.M - sp.Matrix([[a1 + 2 * a2 * sp.cos(q2), a3 + a2 * sp.cos(q2)],
                                        [a3 + a2 * sp.cos(q2), a3]])) == sp.zeros(2, 2)
    assert sp.simplify(k.definitions[1] - l1 * l2 * m2 / 2) == 0
    # the model in the coefficients is the model: u = Y a at random states and parameters
    rng = np.random.default_rng(3)
    robot = eom.robot
    u = sp.Matrix(eom.M) * sp.Matrix(robot.ddq) + sp.Matrix(eom.c) + sp.Matrix(eom.g)
    Ya = sp.Matrix(k.regressor) * sp.Matrix(k.definitions)
    for _ in range(5):
        values = dict(zip((*robot.q, *robot.dq, *robot.ddq, l1, l2, m1, m2, g0),
                          rng.uniform(0.3, 2.0, 11), strict=True))
        assert np.allclose(np.array(u.subs(values), float), np.array(Ya.subs(values), float),
                           rtol=1e-12, atol=1e-12)
