"""The fast derivation routes agree with the plain ones they replace.

* planar chains: the trigonometric-series route equals the generic Jacobian route
  (``M = sum m Jv^T Jv + ...``, Christoffel symbols by differentiation) exactly;
* the cheap factoring equals ``sympy.factor``;
* the Fourier route of numeric DH chains equals the generic symbolic route numerically.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.model import DHLink, PlanarLink, derive_dynamics, dh_chain, planar_chain
from armkit.model.compact import Fourier, from_sympy
from armkit.model.kinematics import point_jacobian
from armkit.model.series import numeric_chain_dynamics
from armkit.numeric.evaluate import numeric_function
from armkit.symbolic.factor import cheap_factor, factor_separable


def generic_dynamics(robot):
    """M from link Jacobians, Christoffel symbols by differentiation, no simplification."""
    n, q, dq = robot.n, robot.q, robot.dq
    M = sp.zeros(n, n)
    for body in robot.bodies:
        jv = sp.Matrix(point_jacobian(robot, body.com))
        jw = sp.Matrix(body.angular_jacobian)
        R = sp.Matrix(body.rotation)
        M += body.mass * jv.T * jv + jw.T * R * sp.Matrix(body.inertia) * R.T * jw
    c = sp.zeros(n, 1)
    for k in range(n):
        for i in range(n):
            for j in range(n):
                c[k] += sp.Rational(1, 2) * (M[k, j].diff(q[i]) + M[k, i].diff(q[j])
                                             - M[i, j].diff(q[k])) * dq[i] * dq[j]
    U = -sum(body.mass * (sp.Matrix(robot.gravity).T * sp.Matrix(body.com))[0, 0]
             for body in robot.bodies)
    return M, c, sp.Matrix([U.diff(x) for x in q])


@pytest.mark.parametrize("joints, angles", [("RR", (0, 0)),
                                            ("RPR", (0, -sp.pi / 2, sp.Rational(1, 3))),
                                            ("PRR", (sp.pi / 4, 0, sp.pi))])
def test_planar_series_route_equals_generic_route(joints, angles):
    links = [PlanarLink(kind, *sp.symbols(f"l{i} d{i} m{i} I{i}", positive=True), angle)
             for i, (kind, angle) in enumerate(zip(joints, angles, strict=True), start=1)]
    robot = planar_chain(links, gravity=(sp.Symbol("gx"), -sp.Symbol("g0")))
    eom = derive_dynamics.__wrapped__(robot)
    M, c, g = generic_dynamics(robot)
    for ours, theirs in ((eom.M, M), (eom.c, c), (eom.g, g)):
        difference = (sp.Matrix(ours) - theirs).applyfunc(
            lambda e: sp.expand(sp.expand_trig(e).rewrite(sp.exp)))
        assert difference == sp.zeros(*theirs.shape)
    # S dq reproduces c, and C_k are symmetric (Christoffel symbols of the first kind)
    assert (sp.Matrix(eom.S) * sp.Matrix(robot.dq) - sp.Matrix(eom.c)).applyfunc(
        sp.expand) == sp.zeros(robot.n, 1)
    assert all(C == C.T for C in eom.christoffel)


def test_cheap_factoring_equals_sympy_factor():
    rng = np.random.default_rng(5)
    a, b, c, x, y = symbols = sp.symbols("a b c x y")
    monomials = [a, b, c, x, y, a * b, x * y, a**2, b * x, sp.Integer(1)]
    for _ in range(120):
        terms = [int(rng.integers(-3, 4)) * monomials[rng.integers(10)] *
                 monomials[rng.integers(10)] for _ in range(rng.integers(1, 5))]
        factor = [sp.Integer(1), -x * a, sp.Integer(-2), a + b, x - y][rng.integers(5)]
        expr = sp.expand(sp.Add(*terms) * factor)
        if expr == 0:
            continue
        assert cheap_factor(expr) == sp.factor(expr), expr
        assert sp.expand(factor_separable(expr, {x, y}) - expr) == 0
    assert len(symbols) == 5


def test_fourier_arithmetic_and_conversion():
    q = sp.symbols("q1 q2 q3", real=True)
    expr = (sp.cos(q[0]) * sp.sin(q[1] + q[2]) - 0.5 * sp.cos(q[1] - sp.pi / 3) ** 2
            + 3 * sp.sin(2 * q[2]) * sp.cos(q[0] - q[2]))
    series = from_sympy(expr, q)
    f = sp.lambdify(q, expr, "numpy")
    rng = np.random.default_rng(8)
    points = rng.uniform(-3, 3, (20, 3))
    np.testing.assert_allclose(series(points), f(*points.T), atol=1e-12)
    back = sp.lambdify(q, series.to_sympy(q), "numpy")
    np.testing.assert_allclose(back(*points.T), f(*points.T), atol=1e-10)
    product = series * series.diff(1)
    h = 1e-6
    derivative = (f(*(points + [0, h, 0]).T) - f(*(points - [0, h, 0]).T)) / (2 * h)
    np.testing.assert_allclose(product(points), f(*points.T) * derivative, atol=1e-6)
    unit = Fourier.wave(3, 0) * Fourier.wave(3, 0) + \
        Fourier.wave(3, 0, sine=True) * Fourier.wave(3, 0, sine=True)
    assert float(unit.to_sympy(q)) == 1.0 and len(unit.a) == 1 and not unit.k.any()


@pytest.mark.slow
def test_fourier_route_equals_generic_route_for_a_spatial_chain():
    """A spatial 3R gives the same M, c, g by the generic and the Fourier route.

    The generic route takes symbolic parameters, the Fourier route the same numbers.
    """
    a2, d1, m2, m3 = sp.symbols("a2 d1 m2 m3", positive=True)
    values = {a2: 0.45, d1: 0.3, m2: 2.0, m3: 1.2}
    inertia = [sp.diag(0.02, 0.03, 0.04), sp.diag(0.05, 0.06, 0.07), sp.diag(0.01, 0.02, 0.025)]

    def rows(p):
        return [DHLink("R", 0, sp.pi / 2, p[d1], 0, 1.5, (0, -0.1, 0), inertia[0]),
                DHLink("R", p[a2], 0, 0, sp.pi / 6, p[m2], (-0.2, 0, 0.05), inertia[1]),
                DHLink("R", 0.3, -sp.pi / 2, 0.1, 0, p[m3], (0.05, 0.02, -0.1), inertia[2])]

    symbolic = dh_chain(rows({k: k for k in values}), gravity=(0, 0, -9.81), params=values)
    numeric = dh_chain(rows({k: sp.Float(v) for k, v in values.items()}), gravity=(0, 0, -9.81))
    generic = derive_dynamics(symbolic)
    fourier = derive_dynamics(numeric)
    assert not numeric.parameters and symbolic.parameters
    rng = np.random.default_rng(9)
    Q, V = rng.uniform(-3, 3, (10, 3)), rng.uniform(-2, 2, (10, 3))
    q, dq = symbolic.q, symbolic.dq
    for name, inputs in (("M", [Q]), ("c", [Q, V]), ("g", [Q])):
        groups = [q, dq][:len(inputs)]
        theirs = numeric_function(getattr(generic, name), groups, params=values)(*inputs)
        ours = numeric_function(getattr(fourier, name), groups)(*inputs)
        np.testing.assert_allclose(ours, theirs, atol=1e-10, err_msg=name)
    direct = numeric_chain_dynamics(symbolic)  # substitutes the robot's params itself
    assert direct.M == fourier.M
