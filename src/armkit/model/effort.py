r"""A work estimate of the symbolic dynamics of a spatial chain, found without deriving it.

A DH chain with symbolic parameters is derived symbolically (:mod:`armkit.model.dynamics`):
the entries of :math:`M(q)` are sums over the bodies of products of Jacobian entries,
then differentiated into the Christoffel symbols, :math:`c` and :math:`S`. Their size
grows geometrically with the joints whose parameters are symbols (a symbolic twist
:math:`\alpha_i` doubles the terms of every rotation entry after it), so twelve fully
symbolic joints, inside the joint limit, would run for days.

The estimate counts terms instead of forming them. Each link transform
:math:`A_i = R_z(q_i) \cdot A_i^{\text{const}}` (revolute) or :math:`T_z(q_i) \cdot
A_i^{\text{const}}` (prismatic) gets a 4 x 4 matrix of term counts (the number of terms
of each expanded entry: 0 for an exact 0, 1 for a number or a product); the counts of a
product are bounded by the product of the count matrices, so the frames' counts cost
4 x 4 integer products and no algebra. With :math:`t_{b,r}` the terms of row :math:`r`
of body :math:`b`'s centre of mass, the work is

.. math::

    W = \frac{n (n + 1)}{2}\, n \sum_b \sum_r t_{b,r}^2,

the terms of the :math:`n(n+1)/2` entries of :math:`M` (each a sum of products of two
COM derivatives) times the :math:`n` derivatives each one gets, doubled for every joint
whose constant transform has a sine or cosine of a symbol (a symbolic twist or offset:
simplifying :math:`\sin^2 + \cos^2` of it costs that much more, as measured). It bounds
the true sizes (terms that merge are counted twice); the limit is calibrated against
measured solve times in ``docs/hostile-input.md``.
"""

from __future__ import annotations

from typing import Sequence

import sympy as sp

from armkit.model.robot import DHLink, Robot, dh_transform

SYMBOLIC_DYNAMICS_WORK = 1e5
"""Largest work estimate that ``read`` accepts: a few minutes of solving at the measured
1.2-2.2 ms of CPU per unit (docs/hostile-input.md: 5 joints with symbolic a, d and masses,
9.5e4, were solved in 208 s of CPU). Three fully symbolic revolute joints (a, d, alpha,
mass) are 5.7e4, four 1.9e6; twelve are 6e16."""

_ROTATE_Z = ((1, 1, 0, 0), (1, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))
_SLIDE_Z = ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 1), (0, 0, 0, 1))


def _terms(value: sp.Expr) -> int:
    """Return the number of terms of ``value`` expanded (not across trigonometric sums)."""
    value = sp.sympify(value)
    if value == 0:
        return 0
    return len(sp.Add.make_args(sp.expand(value, trig=False)))


def _product(a: list[list[int]], b: list[list[int]] | tuple) -> list[list[int]]:
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


Factor = tuple[str, sp.MatrixBase, sp.MatrixBase, sp.MatrixBase, sp.Expr, sp.MatrixBase]
"""One joint: ``(joint, origin, after, com, mass, inertia)`` (the chain's own-frame data)."""


def _symbolic(factor: Factor) -> bool:
    """Whether a joint's constant data (no joint variable in them) hold a symbol."""
    _, origin, after, com, mass, inertia = factor
    return bool(sp.sympify(mass).free_symbols) or any(
        sp.Matrix(item).free_symbols for item in (origin, after, com, inertia))


def _work(factors: Sequence[Factor]) -> float:
    n = len(factors)
    counts = [[int(i == j) for j in range(4)] for i in range(4)]
    squares = 0
    for joint, origin, after, com, mass, _ in factors:
        motion = _ROTATE_Z if joint == "R" else _SLIDE_Z
        origin_terms = [[_terms(e) for e in row] for row in sp.Matrix(origin).tolist()]
        after_terms = [[_terms(e) for e in row] for row in sp.Matrix(after).tolist()]
        counts = _product(_product(_product(counts, origin_terms), motion), after_terms)
        com_terms = [_terms(e) for e in sp.Matrix(com)] + [1]
        mass_terms = max(1, _terms(mass))
        for r in range(3):
            row = sum(counts[r][k] * com_terms[k] for k in range(4)) * mass_terms
            squares += row * row
    return float(n * (n + 1) // 2 * n * squares * 2 ** sum(map(_symbolic_angle, factors)))


def _symbolic_angle(factor: Factor) -> bool:
    """Whether a joint's constant transform has a sine or cosine of a symbol (a twist)."""
    return any(f.args[0].free_symbols for item in factor[1:3]
               for f in sp.Matrix(item).atoms(sp.sin, sp.cos))


def symbolic_joints(factors: Sequence[Factor]) -> int:
    """Return how many joints have a symbol in their data (geometry, mass or inertia)."""
    return sum(_symbolic(f) for f in factors)


def dh_factors(links: Sequence[DHLink]) -> list[Factor]:
    """Return the factors of standard DH rows (before the chain is built)."""
    return [(link.joint, sp.eye(4), dh_transform(link.a, link.alpha, link.d, link.theta),
             sp.Matrix(link.com), link.mass, sp.Matrix(link.inertia)) for link in links]


def chain_factors(robot: Robot) -> list[Factor]:
    """Return the factors of a built spatial chain (DH or URDF)."""
    return [(joint.joint, joint.origin, joint.after, body.com, body.mass, body.inertia)
            for joint, body in zip(robot.chain, robot.chain_bodies, strict=True)]


def chain_work(factors: Sequence[Factor], gravity: Sequence = (), tool: Sequence = ()
               ) -> float:
    """Return the work estimate ``W`` of a chain's symbolic dynamics (0: not symbolic)."""
    held = any(sp.sympify(value).free_symbols for value in (*gravity, *tool))
    if not factors or not (held or symbolic_joints(factors)):
        return 0.0
    return _work(factors)


def symbolic_dynamics_work(robot: Robot) -> float:
    """Return the work estimate ``W`` of deriving ``robot``'s dynamics symbolically.

    0 for robots that are not derived term by term: planar chains (trigonometric
    series), numeric spatial chains (Fourier sums), bodies models (no chain).

    Examples
    --------
    >>> from armkit.model.robot import DHLink, dh_chain
    >>> a, d, al = sp.symbols("a d al", positive=True)
    >>> arm = dh_chain([DHLink("R", a=a, d=d, alpha=al, mass=1), DHLink("R", a=a, mass=1)])
    >>> symbolic_dynamics_work(arm)
    300.0
    """
    if not robot.chain or robot.form == "planar":
        return 0.0
    return chain_work(chain_factors(robot), tuple(robot.gravity), tuple(robot.tool[:3, 3]))


__all__ = ["SYMBOLIC_DYNAMICS_WORK", "chain_factors", "chain_work", "dh_factors",
           "symbolic_dynamics_work", "symbolic_joints"]
