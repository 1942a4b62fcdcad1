"""Base parameters of u = Y θ: exact relations, friction columns, the numeric route."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.model import DHLink, PlanarLink, derive_dynamics, dh_chain, planar_chain
from armkit.model.coefficients import dynamic_coefficients
from armkit.model.regressor import (
    base_parameters,
    friction_parameters,
    from_coefficients,
    joined,
    linear_columns,
)


def _stacked(matrix: sp.MatrixBase, robot, rng: np.random.Generator, samples: int = 30):
    f = sp.lambdify([robot.q, robot.dq, robot.ddq], sp.Matrix(matrix).subs(dict(robot.params)))
    n = robot.n
    return np.vstack([np.array(f(*rng.uniform(-2.5, 2.5, (3, n))), dtype=float)
                      for _ in range(samples)])


@pytest.fixture(scope="module")
def spatial():
    """Return a spatial 2R (alpha1 = pi/2) with diagonal inertias, its coefficients and base."""
    m1, m2, r1, r2, l1, g0 = sp.symbols("m1 m2 r1 r2 l1 g0", positive=True)
    I1 = sp.symbols("Ixx1 Iyy1 Izz1", positive=True)
    I2 = sp.symbols("Ixx2 Iyy2 Izz2", positive=True)
    arm = dh_chain([DHLink("R", alpha=sp.pi / 2, d=l1, mass=m1, com=(0, r1, 0),
                           inertia=sp.diag(*I1)),
                    DHLink("R", a=sp.Rational(1, 2), mass=m2, com=(r2, 0, 0),
                           inertia=sp.diag(*I2))], gravity=(0, 0, -g0))
    coefficients = dynamic_coefficients(derive_dynamics(arm))
    return arm, coefficients, base_parameters(from_coefficients(coefficients), arm)


@pytest.mark.slow  # the spatial derivation takes a few seconds
def test_spatial_relations_are_exact_and_the_base_regressor_has_full_rank(spatial):
    arm, coefficients, base = spatial
    assert base.method == "symbolic"
    assert 0 < base.rank <= len(coefficients.symbols)  # the tidied chain may leave none dependent
    Y = sp.Matrix(coefficients.regressor)
    rng = np.random.default_rng(7)
    W = _stacked(Y, arm, rng)
    assert np.linalg.matrix_rank(W) == base.rank  # the numeric rank agrees
    WB, WD = W[:, list(base.independent)], W[:, list(base.dependent)]
    K = np.array(base.K, dtype=float)
    np.testing.assert_allclose(WB @ K, WD, atol=1e-10)
    assert np.linalg.matrix_rank(WB) == base.rank


@pytest.mark.slow
def test_base_parameters_reproduce_the_torque_for_any_parameter_values(spatial):
    arm, coefficients, base = spatial
    rng = np.random.default_rng(3)
    symbols = sorted(set().union(*(d.free_symbols for d in coefficients.definitions)),
                     key=str)
    values = dict(zip(symbols, rng.uniform(0.2, 1.5, len(symbols)), strict=True))
    a = np.array([float(d.subs(values)) for d in coefficients.definitions])
    beta = np.array([float(d.subs(values)) for d in base.definitions])
    W = _stacked(coefficients.regressor, arm, np.random.default_rng(4))
    WB = _stacked(base.regressor, arm, np.random.default_rng(4))
    np.testing.assert_allclose(WB @ beta, W @ a, rtol=1e-10, atol=1e-10)
    combos = np.array([float(c.subs(dict(zip(coefficients.symbols, a, strict=True))))
                       for c in base.combinations])
    np.testing.assert_allclose(combos, beta, rtol=1e-10)


def test_planar_offsets_in_floating_point_take_the_numeric_route():
    l1, d1, d2, m1, m2, g0 = sp.symbols("l1 d1 d2 m1 m2 g0", positive=True)
    arm = planar_chain([PlanarLink("R", l1, d1, m1, 0),
                        PlanarLink("R", 1, d2, m2, 0, sp.Float(0.3))], gravity=(0, -g0))
    coefficients = dynamic_coefficients(derive_dynamics(arm))
    base = base_parameters(from_coefficients(coefficients), arm)
    assert base.method == "numeric"
    W = _stacked(coefficients.regressor, arm, np.random.default_rng(1))
    assert base.rank == np.linalg.matrix_rank(W)
    WB = _stacked(base.regressor, arm, np.random.default_rng(1))
    K = np.array(base.K, dtype=float)
    np.testing.assert_allclose(WB @ K, W[:, list(base.dependent)], atol=1e-9)


def test_friction_becomes_columns_and_joins_the_coefficients():
    arm = planar_chain([PlanarLink("R", 1, sp.Symbol("d1"), sp.Symbol("m1"), 0),
                        PlanarLink("R", 1, sp.Symbol("d2"), sp.Symbol("m2"), 0)])
    dq1, dq2 = arm.dq
    fs = sp.Symbol("fs")
    torque = sp.Matrix([2 * dq1 + fs * sp.sign(dq1), sp.Rational(1, 2) * sp.sign(dq2)
                        + sp.Rational(1, 10) * sp.Abs(sp.sign(dq2))])
    part = friction_parameters(torque, arm)
    assert [str(s) for s in part.symbols] == ["Fv1", "Fs1", "Fs2", "Fo2"]
    assert part.definitions == (2, fs, sp.Rational(1, 2), sp.Rational(1, 10))
    rebuilt = sp.Matrix(part.regressor) * sp.Matrix(part.definitions)
    assert sp.expand(rebuilt - torque) == sp.zeros(2, 1)
    whole = joined(from_coefficients(dynamic_coefficients(derive_dynamics(arm))), part)
    base = base_parameters(whole, arm)
    assert base.rank == whole.count and base.symbols[-4:] == part.symbols


def test_non_linear_terms_are_refused():
    arm = planar_chain([PlanarLink("R", 1, 1, 1, 0)])
    (dq1,) = arm.dq
    with pytest.raises(ValueError, match="Fv\\*dq"):
        friction_parameters(sp.Matrix([dq1**3]), arm)
    fv = sp.Symbol("fv")
    with pytest.raises(ValueError, match="linear"):
        linear_columns(sp.Matrix([fv**2 * dq1]), [fv])
    part = linear_columns(sp.Matrix([fv * dq1]), [fv])
    with pytest.raises(ValueError, match="share"):
        joined(part, part)


def test_prismatic_joints_and_known_gravity():
    """Planar RP: q2 enters polynomially; with g0 known, g0 m2 is a multiple of m2."""
    from armkit.model.identifiable import identifiable_parameters

    d1, d2, m1, m2, I1, I2, g0 = sp.symbols("d1 d2 m1 m2 I1 I2 g0", positive=True)
    arm = planar_chain([PlanarLink("R", 0, d1, m1, I1), PlanarLink("P", 0, d2, m2, I2)],
                       gravity=(0, -g0))
    coefficients = dynamic_coefficients(derive_dynamics(arm))
    base = base_parameters(from_coefficients(coefficients), arm)
    assert base.method == "symbolic" and base.rank == len(coefficients.symbols)
    found = identifiable_parameters(base, arm)
    assert found.known == (g0,)
    (dropped, relation), = found.relations()
    a_m2 = next(a for a, d in zip(coefficients.symbols, coefficients.definitions, strict=True)
                if d == m2)
    assert base.definitions[base.symbols.index(dropped)] == g0 * m2
    assert sp.simplify(relation - g0 * a_m2) == 0
