"""The ``spatial-chain`` tidy: symbolic DH chains come out as a textbook prints them."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import sympy as sp

from armkit.model import derive_dynamics
from armkit.model.robot import DHLink, dh_chain
from armkit.symbolic.budgets import SPATIAL_CHAIN_TIDY
from armkit.symbolic.tidy import tidy

q1, q2 = sp.symbols("q1 q2")
l1, l2, m1, m2, a1 = sp.symbols("l1 l2 m1 m2 a1", positive=True)


def test_pythagoras_folds_and_integer_multiples_are_absorbed():
    s1, c1, c2 = sp.sin(q1), sp.cos(q1), sp.cos(q2)
    assert tidy(l2**2 * m2 * s1**2 * c2**2 / 4 + l2**2 * m2 * c1**2 * c2**2 / 4,
                SPATIAL_CHAIN_TIDY) == l2**2 * m2 * c2**2 / 4
    assert tidy(a1 * s1**4 / 12 + a1 * s1**2 * c1**2 / 6 + a1 * c1**4 / 12,
                SPATIAL_CHAIN_TIDY) == a1 / 12
    assert tidy((s1 + c1) ** 2 - 1 - 2 * s1 * c1, SPATIAL_CHAIN_TIDY) == 0


def test_over_budget_input_is_only_expanded():
    small_budget = replace(SPATIAL_CHAIN_TIDY, max_ops=10)
    big = sp.expand((sp.sin(q1) + m2) * (sp.cos(q1) + l2) * (sp.sin(q1) + sp.cos(q1)))
    assert sp.count_ops(big) > small_budget.max_ops
    assert tidy(big, small_budget) == big


def test_a_spatial_2_link_arm_has_its_textbook_inertia_matrix():
    """A vertical revolute joint carrying a uniform rod of length l2 on a horizontal axis.

    By hand: M11 = m2 (l2/2)^2 c2^2 + (m2 l2^2 / 12) c2^2 = m2 l2^2 c2^2 / 3 (the rod's
    inertia about the vertical axis), M22 = m2 l2^2 / 3 (about its end), M12 = 0.
    """
    rod = sp.diag(0, m2 * l2**2 / 12, m2 * l2**2 / 12)
    arm = dh_chain([DHLink("R", 0, sp.pi / 2, l1, 0, m1, (0, -l1 / 2, 0), sp.zeros(3, 3)),
                    DHLink("R", l2, 0, 0, 0, m2, (-l2 / 2, 0, 0), rod)])
    M = sp.Matrix(derive_dynamics(arm).M)
    c2 = sp.cos(arm.q[1])
    assert M[0, 1] == 0 and M[1, 0] == 0  # identically zero: printed as 0
    assert sp.expand(M[0, 0] - m2 * l2**2 * c2**2 / 3) == 0
    assert sp.expand(M[1, 1] - m2 * l2**2 / 3) == 0
    assert sp.count_ops(M[0, 0]) <= sp.count_ops(m2 * l2**2 * c2**2 / 3)


@pytest.mark.slow
def test_a_spatial_3_link_arm_is_compact_and_unchanged_in_value():
    """The tidied M, c, g of a 3R anthropomorphic arm equal the Fourier route's numbers."""
    a2, a3, d1, m3 = sp.symbols("a2 a3 d1 m3", positive=True)
    values = {a2: 0.4, a3: 0.3, d1: 0.5, m3: 1.5}

    def rows(p):
        return [DHLink("R", 0, sp.pi / 2, p[d1], 0, 2.0, (0, -p[d1] / 2, 0),
                       sp.diag(0.02, 0.01, 0.02)),
                DHLink("R", p[a2], 0, 0, 0, 1.0, (-p[a2] / 2, 0, 0), sp.diag(0, 0.01, 0.01)),
                DHLink("R", p[a3], 0, 0, 0, p[m3], (-p[a3] / 2, 0, 0),
                       sp.diag(0, 0.01, 0.01))]

    robot = dh_chain(rows({k: k for k in values}), gravity=(0, 0, -9.81), params=values)
    tidied = derive_dynamics(robot)
    numeric = derive_dynamics(dh_chain(rows({k: sp.Float(v) for k, v in values.items()}),
                                       gravity=(0, 0, -9.81)))
    M = sp.Matrix(tidied.M)
    assert M[0, 1] == 0 and M[0, 2] == 0  # the base axis decouples: zero entries are 0
    assert sum(sp.count_ops(e) for e in tidied.c) < 600
    rng = np.random.default_rng(3)
    for _ in range(3):
        point = dict(zip(robot.q, rng.uniform(-np.pi, np.pi, 3), strict=True))
        point.update(dict(zip(robot.dq, rng.uniform(-1, 1, 3), strict=True)))
        for ours, theirs in ((tidied.M, numeric.M), (tidied.c, numeric.c),
                             (tidied.g, numeric.g)):
            a = np.array(sp.Matrix(ours).subs(values).subs(point).evalf(), dtype=float)
            b = np.array(sp.Matrix(theirs).subs(point).evalf(), dtype=float)
            np.testing.assert_allclose(a, b, atol=1e-9)
