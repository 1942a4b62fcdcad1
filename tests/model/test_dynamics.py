"""Core dynamics: closed forms, identities, two derivation routes that must agree."""

import numpy as np
import pytest
import sympy as sp

from armkit.model import (
    PlanarBody,
    PlanarLink,
    derive_dynamics,
    joint_symbols,
    planar_bodies,
    planar_chain,
)
from armkit.model.dynamics import SkewCheck
from armkit.model.kinematics import task_jacobian, time_derivative
from armkit.numeric.evaluate import numeric_dynamics, numeric_function

l1, l2, d1, d2, m1, m2, I1, I2, g0 = sp.symbols("l1 l2 d1 d2 m1 m2 I1 I2 g0", positive=True)
q, dq, ddq = joint_symbols(3)


def two_r():
    return planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("R", l2, d2, m2, I2)],
                        gravity=(0, -g0))


def test_planar_2r_closed_form_textbook():
    eom = derive_dynamics(two_r())
    c2 = sp.cos(q[1])
    a1 = I1 + m1 * d1**2 + I2 + m2 * (l1**2 + d2**2)
    a2, a3 = m2 * l1 * d2, I2 + m2 * d2**2
    expected_M = sp.Matrix([[a1 + 2 * a2 * c2, a3 + a2 * c2], [a3 + a2 * c2, a3]])
    assert (sp.Matrix(eom.M) - expected_M).applyfunc(sp.expand) == sp.zeros(2, 2)
    expected_c = sp.Matrix([-a2 * sp.sin(q[1]) * (dq[1]**2 + 2 * dq[0] * dq[1]),
                            a2 * sp.sin(q[1]) * dq[0]**2])
    assert (sp.Matrix(eom.c) - expected_c).applyfunc(sp.expand) == sp.zeros(2, 1)
    c1, c12 = sp.cos(q[0]), sp.cos(q[0] + q[1])
    expected_g = sp.Matrix([g0 * (m1 * d1 + m2 * l1) * c1 + g0 * m2 * d2 * c12, g0 * m2 * d2 * c12])
    assert (sp.Matrix(eom.g) - expected_g).applyfunc(sp.expand) == sp.zeros(2, 1)
    # textbook-compact: grouped link by link as I_i + m_i (...), as in the textbook
    assert eom.M[0, 1] == I2 + d2 * m2 * (d2 + l1 * c2)
    assert eom.M[0, 0] == I1 + I2 + d1**2 * m1 + m2 * (d2**2 + 2 * d2 * l1 * c2 + l1**2)


@pytest.mark.parametrize("method", ["Kane", "Lagrange"])
def test_inertia_matrix_no_larger_than_sympy_mechanics_simplified(method):
    """ops(M) of the planar 2R is no larger than sympy.physics.mechanics + trigsimp.

    This is the compactness target of the speed work; both are counted on plain symbols.
    """
    from armkit.bench.dynamics import mechanics_anchor

    eom = derive_dynamics(planar_chain([PlanarLink("R", *sp.symbols(f"l{i} d{i} m{i} I{i}",
                                                                     positive=True))
                                        for i in (1, 2)]))
    ours = sp.count_ops(eom.M)
    _, theirs = mechanics_anchor(2, method)
    assert ours <= theirs == 29


def test_anchor_counts_dynamic_symbols_as_plain_symbols():
    import sympy.physics.mechanics as me

    from armkit.bench.dynamics import as_plain_symbols

    q1, q2 = me.dynamicsymbols("q1 q2")
    entry = m2 * (d2**2 + 2 * d2 * l1 * sp.cos(q2)) + sp.sin(q1 + q2)
    assert sp.count_ops(entry) == 13  # each q(t) counted as one more operation
    assert sp.count_ops(as_plain_symbols(entry)) == 10
    assert as_plain_symbols(entry).free_symbols == {m2, d2, l1, sp.Symbol("q1", real=True),
                                                    sp.Symbol("q2", real=True)}


def test_christoffel_factorization_reproduces_c_and_skew():
    eom = derive_dynamics(two_r())
    assert (sp.Matrix(eom.S) * sp.Matrix(dq[:2]) - sp.Matrix(eom.c)).applyfunc(sp.expand) == \
        sp.zeros(2, 1)
    N = sp.Matrix(time_derivative(eom.M, eom.robot)) - 2 * sp.Matrix(eom.S)
    assert (N + N.T).applyfunc(sp.expand) == sp.zeros(2, 2)
    assert eom.skew_check == SkewCheck(True, "symbolic") and bool(eom.skew_check)


def test_lagrange_route_agrees_with_jacobian_route():
    """Independent route: Euler-Lagrange equations from the scalar Lagrangian."""
    robot = planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("P", d2, 0, m2, I2,
                                                                       -sp.pi / 2)],
                         gravity=(0, -g0))
    eom = derive_dynamics(robot)
    n = robot.n
    T, U = eom.kinetic, eom.potential
    L = T - U
    tau = []
    for i in range(n):
        dL = sp.diff(L, dq[i])
        ddt = sum(sp.diff(dL, q[j]) * dq[j] + sp.diff(dL, dq[j]) * ddq[j] for j in range(n))
        tau.append(sp.expand(ddt - sp.diff(L, q[i])))
    assert (sp.Matrix(tau) - sp.Matrix(eom.u)).applyfunc(sp.expand) == sp.zeros(n, 1)


def test_rp_planar_form_equals_bodies_form():
    c1, s1 = sp.cos(q[0]), sp.sin(q[0])
    chain = planar_chain([PlanarLink("R", l1, d1, m1, I1),
                          PlanarLink("P", d2, 0, m2, I2, -sp.pi / 2)], gravity=(0, -g0))
    bodies = planar_bodies(q[:2], [PlanarBody(m1, I1, (d1 * c1, d1 * s1), q[0]),
                                   PlanarBody(m2, I2, (l1 * c1 + q[1] * s1, l1 * s1 - q[1] * c1),
                                              q[0])],
                           (l1 * c1 + (q[1] + d2) * s1, l1 * s1 - (q[1] + d2) * c1),
                           gravity=(0, -g0))
    a, b = derive_dynamics(chain), derive_dynamics(bodies)
    for x, y in ((a.M, b.M), (a.c, b.c), (a.g, b.g)):
        assert (sp.Matrix(x) - sp.Matrix(y)).applyfunc(lambda e: sp.simplify(e)) == \
            sp.zeros(*x.shape)
    assert (sp.Matrix(chain.tip) - sp.Matrix(bodies.tip)).applyfunc(sp.expand) == \
        sp.zeros(3, 1)


def test_inertia_positive_definite_and_jacobian_finite_differences():
    rng = np.random.default_rng(3)
    values = {l1: 0.9, l2: 0.7, d1: 0.4, d2: 0.3, m1: 2.0, m2: 1.5, I1: 0.1, I2: 0.05, g0: 9.81}
    robot = planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("R", l2, d2, m2, I2),
                          PlanarLink("R", 0.5, 0.25, 1.0, 0.02)], gravity=(0, -g0),
                         params=values)
    eom = derive_dynamics(robot)
    M = numeric_function(eom.M, [robot.q], params=values)
    qs = rng.uniform(-np.pi, np.pi, (50, 3))
    eig = np.linalg.eigvalsh(M(qs))
    assert eig.min() > 0
    J = numeric_function(task_jacobian(robot), [robot.q], params=values)
    p = numeric_function(robot.tip[:2, 0], [robot.q], params=values)
    h = 1e-6
    for x in qs[:5]:
        fd = np.column_stack([(p(x + h * e) - p(x - h * e))[:, 0] / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(J(x), fd, atol=1e-7)


def test_energy_is_conserved_without_torque():
    from scipy.integrate import solve_ivp

    values = {l1: 1.0, l2: 1.0, d1: 0.5, d2: 0.5, m1: 1.0, m2: 1.0, I1: 0.08, I2: 0.08, g0: 9.81}
    robot = planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("R", l2, d2, m2, I2)],
                         gravity=(0, -g0), params=values)
    eom = derive_dynamics(robot)
    dyn = numeric_dynamics(eom)
    energy = numeric_function(sp.Matrix([eom.kinetic + eom.potential]), [robot.q, robot.dq],
                              params=values)

    def rhs(_, x):
        return np.concatenate([x[2:], dyn.forward(x[:2], x[2:], np.zeros(2))])

    sol = solve_ivp(rhs, (0, 2), [0.3, -0.2, 0.0, 0.0], rtol=1e-10, atol=1e-10)
    E = [energy(x[:2], x[2:])[0, 0] for x in sol.y.T]
    assert max(E) - min(E) < 1e-6 * max(1.0, abs(E[0]))


def test_negative_mass_rejected_massless_link_noted():
    from armkit.errors import PhysicalValueError

    with pytest.raises(PhysicalValueError, match="mass must be >= 0, got -1"):
        planar_chain([PlanarLink("R", 1, 0.5, -1.0, 0.1)])
    massless = planar_chain([PlanarLink("R", 1, 0.5, 0, sp.Rational(1, 10))])
    assert massless.notes == ("[[robot.planar]] row 1: the link is massless (mass = 0), "
                              "an idealization.",)
    assert derive_dynamics(massless).M == sp.Matrix([[sp.Rational(1, 10)]])
