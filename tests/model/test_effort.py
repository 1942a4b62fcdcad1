"""The work estimate of symbolic chain dynamics (armkit.model.effort)."""

import sympy as sp

from armkit.model.effort import (
    SYMBOLIC_DYNAMICS_WORK,
    chain_work,
    dh_factors,
    symbolic_dynamics_work,
    symbolic_joints,
)
from armkit.model.robot import DHLink, PlanarLink, dh_chain, planar_chain


def _links(n: int, twist: bool) -> list[DHLink]:
    """N revolute rows with symbolic a, d, mass and (``twist``) alpha."""
    rows = []
    for i in range(1, n + 1):
        a, d, m, al = sp.symbols(f"a{i} d{i} m{i} al{i}", positive=True)
        rows.append(DHLink("R", a=a, d=d, alpha=al if twist else sp.pi / 2, mass=m,
                           inertia=sp.eye(3) / 10))
    return rows


def test_the_rows_and_the_built_chain_give_the_same_estimate():
    """The estimate read from the rows (check) is the one of the built chain."""
    for n, twist in ((1, True), (2, True), (3, False)):
        links = _links(n, twist)
        assert chain_work(dh_factors(links), (0, 0, -9.81)) == symbolic_dynamics_work(
            dh_chain(links, gravity=(0, 0, -9.81))) > 0
        assert symbolic_joints(dh_factors(links)) == n


def test_the_estimate_grows_with_symbolic_joints_and_twists():
    """Each symbolic joint multiplies the work; a symbolic twist more than a number."""
    plain = [chain_work(dh_factors(_links(n, False))) for n in range(1, 7)]
    twisted = [chain_work(dh_factors(_links(n, True))) for n in range(1, 5)]
    assert all(b > 3 * a for a, b in zip(plain[1:], plain[2:], strict=False))
    assert all(t > p for t, p in zip(twisted[1:], plain[1:4], strict=True))
    # the calibrated cases: 3 twisted joints and 5 untwisted ones pass, 4 twisted do not
    assert twisted[2] <= SYMBOLIC_DYNAMICS_WORK < twisted[3]
    assert plain[4] <= SYMBOLIC_DYNAMICS_WORK < plain[5]
    assert chain_work(dh_factors(_links(12, True))) > 1e15


def test_numeric_and_planar_chains_cost_nothing():
    """Numbers only (Fourier sums) and planar chains (series) are not derived term-wise."""
    numeric = [DHLink("R", a=0.3, d=0.1, alpha=sp.pi / 2, mass=1, inertia=sp.eye(3))] * 4
    assert chain_work(dh_factors(numeric)) == 0
    l1 = sp.Symbol("l1", positive=True)
    arm = planar_chain([PlanarLink("R", l1, l1 / 2, 1, 1)] * 3)
    assert symbolic_dynamics_work(arm) == 0
