r"""Lagrangian dynamics :math:`M(q)\ddot q + c(q,\dot q) + g(q) = u`.

Siciliano et al., Sec. 7.2; De Luca's Robotics 2 slides, "Dynamic model".

* :math:`M(q) = \sum_i m_i J_{v,i}^T J_{v,i} + J_{\omega,i}^T R_i I_i R_i^T J_{\omega,i}` from
  the link Jacobians (not by differentiating a giant Lagrangian);
* :math:`c_k = \dot q^T C_k \dot q` with the Christoffel symbols
  :math:`c_{kij} = \tfrac12(\partial_{q_i} M_{kj} + \partial_{q_j} M_{ki} - \partial_{q_k} M_{ij})`;
* :math:`S_{kj} = \sum_i c_{kij}\dot q_i`, so that :math:`\dot M - 2S` is skew-symmetric;
* :math:`g = \partial U/\partial q`, :math:`U = -\sum_i m_i\,g_0^T p_{c,i}`.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Sequence

import sympy as sp

from armkit.errors import ModelError
from armkit.model.equations import EquationsOfMotion, SkewCheck, with_drive
from armkit.model.kinematics import point_jacobian
from armkit.model.phasor import Phasors, TrigSeries
from armkit.model.robot import Robot
from armkit.model.series import numeric_chain_dynamics
from armkit.symbolic.budgets import PLANAR_BODIES_TIDY, SPATIAL_CHAIN_TIDY
from armkit.symbolic.tidy import tidy, tidy_matrix
from armkit.symbolic.trig import collect_trig, trig_form
from armkit.symbolic.types import IM


def _inertia_matrix(robot: Robot) -> sp.Matrix:
    n = robot.n
    M = sp.zeros(n, n)
    phasor_form = all(b.com_phasors is not None for b in robot.bodies)
    for body in robot.bodies:
        jw = sp.Matrix(body.angular_jacobian)
        rotated = sp.Matrix(body.rotation) * sp.Matrix(body.inertia) * sp.Matrix(body.rotation).T
        if robot.planar:
            M += body.inertia[2, 2] * jw[2, :].T * jw[2, :]
        else:
            M += jw.T * rotated * jw
        if phasor_form and body.com_phasors is not None:
            columns = [body.com_phasors.diff(qi) for qi in robot.q]
            for i in range(n):
                for j in range(i, n):
                    value = body.mass * columns[i].dot(columns[j])
                    M[i, j] += value
                    if i != j:
                        M[j, i] += value
        else:
            jv = sp.Matrix(point_jacobian(robot, body.com))
            M += body.mass * jv.T * jv
    return M


def _finish(expr: sp.Expr, form: str) -> sp.Expr:
    if form == "planar":
        return collect_trig(expr)
    if form == "bodies":
        return tidy(expr, PLANAR_BODIES_TIDY)
    if form == "dh-symbolic":
        return tidy(expr, SPATIAL_CHAIN_TIDY)
    return expr


def derive_rigid_dynamics(robot: Robot) -> EquationsOfMotion:
    """Derive M, c, S, g and the energies of ``robot``'s links (no drive train).

    Planar chains come out in textbook-compact form by construction (trigonometric
    series, :class:`~armkit.model.phasor.TrigSeries`), each entry of M either collected
    by trigonometric terms or grouped link by link as ``I_i + m_i (...)``, whichever has
    fewer operations; planar bodies are tidied with
    bounded simplification; spatial chains (DH rows or URDF, revolute and prismatic) given
    with numbers only come out as Fourier sums collected by joint-angle sums
    (:mod:`armkit.model.series`); DH chains with symbolic parameters are tidied within
    :data:`~armkit.symbolic.budgets.SPATIAL_CHAIN_TIDY` (zero entries 0, :math:`s^2 + c^2`
    folded, rational content taken out).

    Raises
    ------
    ModelError
        When the robot has no inertial data.

    Examples
    --------
    >>> from armkit.model.robot import planar_chain, PlanarLink
    >>> l1, d1, d2, m1, m2, I1, I2 = sp.symbols("l1 d1 d2 m1 m2 I1 I2", positive=True)
    >>> arm = planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("R", 1, d2, m2, I2)])
    >>> derive_dynamics(arm).M[0, 1]
    I2 + d2*m2*(d2 + l1*cos(q2))
    """
    if not robot.inertial:
        raise ModelError("the robot has no inertial data: give mass (and com, inertia) for "
                        "every link or body to derive its dynamics")
    if robot.form == "planar" and all(b.com_phasors is not None for b in robot.bodies):
        return _planar_dynamics(robot)
    if robot.chain and robot.chain_bodies and not robot.parameters:
        return numeric_chain_dynamics(robot)  # numbers only: compact Fourier form
    n = robot.n
    form = "dh-symbolic" if robot.form == "dh" and robot.parameters else robot.form
    M = _inertia_matrix(robot)
    M = sp.Matrix(n, n, lambda i, j: _finish(M[i, j], form) if i <= j else 0)
    for i in range(n):
        for j in range(i):
            M[i, j] = M[j, i]
    q, dq = robot.q, robot.dq
    christoffel, c, S = _velocity_terms(M, q, dq, form)
    U = _potential_energy(robot, form)
    g = sp.Matrix([_finish(sp.diff(U, qi), form) for qi in q])
    T = sp.Rational(1, 2) * (sp.Matrix(dq).T * M * sp.Matrix(dq))[0, 0]
    return EquationsOfMotion(robot=robot, M=IM(M), c=IM(c), g=IM(g), S=IM(S),
                             christoffel=tuple(christoffel), kinetic=T, potential=U)


def _velocity_terms(M: sp.Matrix, q: Sequence[sp.Symbol], dq: Sequence[sp.Symbol],
                    form: str) -> tuple[list[IM], sp.Matrix, sp.Matrix]:
    """Return the Christoffel matrices :math:`C_k`, c (n, 1) and S (n, n) from M (n, n)."""
    n = len(q)
    dM = [[[sp.diff(M[i, j], q[k]) for k in range(n)] for j in range(n)] for i in range(n)]
    christoffel = []
    c = sp.zeros(n, 1)
    S = sp.zeros(n, n)
    for k in range(n):
        Ck = sp.zeros(n, n)
        for i in range(n):
            for j in range(n):
                Ck[i, j] = sp.Rational(1, 2) * (dM[k][j][i] + dM[k][i][j] - dM[i][j][k])
        if form not in ("dh", "dh-symbolic", "urdf"):  # DH: C_k from the tidied M; c, S tidied
            Ck = sp.Matrix(tidy_matrix(Ck, PLANAR_BODIES_TIDY)) if form == "bodies" else \
                Ck.applyfunc(collect_trig)
        christoffel.append(IM(Ck))
        for j in range(n):
            S[k, j] = _finish(sum((Ck[i, j] * dq[i] for i in range(n)), sp.Integer(0)), form)
        c[k] = _finish((sp.Matrix(dq).T * Ck * sp.Matrix(dq))[0, 0], form)
    return christoffel, c, S


def _potential_energy(robot: Robot, form: str) -> sp.Expr:
    r"""Return :math:`U = -\sum_i m_i\,g_0^T p_{c,i}` [J], finished for ``form``."""
    gravity = sp.Matrix(robot.gravity)
    U = sp.Integer(0)
    for body in robot.bodies:
        if body.com_phasors is not None:
            U -= body.mass * body.com_phasors.project(gravity[0], gravity[1])
        else:
            U -= body.mass * (gravity.T * sp.Matrix(body.com))[0, 0]
    return _finish(U, form)


def _smaller(collected: sp.Expr, grouped: sp.Expr) -> sp.Expr:
    """Return the entry of M with fewer operations.

    Either collected by trigonometric terms, or grouped link by link as ``I_i + m_i (...)``
    (the textbook's per-link form).
    """
    return grouped if sp.count_ops(grouped) < sp.count_ops(collected) else collected


def _content_factored(collected: dict) -> sp.Expr:
    """Return ``trig_form(collected)`` with the monomial common to every term taken out.

    E.g. ``d2*(d2 + l1*cos(q2))`` for ``{1: d2**2, cos(q2): d2*l1}`` (cheaper than
    ``sympy.factor_terms`` on the sum).
    """
    terms = [t for v in collected.values() for t in sp.Add.make_args(v) if t != 0]
    if not terms:
        return sp.Integer(0)
    common = _symbol_powers(terms[0])
    for term in terms[1:]:
        if not common:
            break
        powers = _symbol_powers(term)
        common = {b: min(e, powers[b]) for b, e in common.items() if b in powers}
    if not common:
        return trig_form(collected)
    monomial = sp.Mul(*(b**e for b, e in common.items()))
    reduced = {k: sp.Add(*(t / monomial for t in sp.Add.make_args(v)))
               for k, v in collected.items()}
    return monomial * trig_form(reduced)


def _symbol_powers(term: sp.Expr) -> dict[sp.Basic, sp.Basic]:
    """Return ``{symbol: positive integer power}`` of a monomial."""
    return {b: e for b, e in term.as_powers_dict().items()
            if b.is_Symbol and e.is_Integer and e > 0}


def _com_phasors(robot: Robot) -> list[Phasors]:
    """Return the COM phasor sum of every body (the trigonometric-series route needs them)."""
    found = [b.com_phasors for b in robot.bodies if b.com_phasors is not None]
    if len(found) != len(robot.bodies):
        raise ModelError("the trigonometric-series route needs the COM of every body as a "
                         "phasor sum (planar chains only)")
    return found


def _planar_dynamics(robot: Robot) -> EquationsOfMotion:
    """Derive a planar chain in trigonometric-series form (:class:`TrigSeries`).

    M from phasor dot products, the Christoffel symbols from term-wise derivatives, c, S
    and g collected by construction; only small coefficients are ever factored (memoized).
    """
    n, q, dq = robot.n, robot.q, robot.dq
    phasors = _com_phasors(robot)
    series, grouped = _planar_mass_series(robot, phasors)

    def entry(i: int, j: int) -> TrigSeries:
        return series[min(i, j), max(i, j)]

    M = sp.Matrix(n, n, lambda i, j: _smaller(trig_form(entry(i, j).collected()),
                                              grouped[i, j]) if i <= j else 0)
    for i in range(n):
        for j in range(i):
            M[i, j] = M[j, i]
    christoffel, c, S = _planar_velocity_terms(series, q, dq)
    potential = _planar_potential(robot, phasors)
    U = trig_form(potential.collected())
    g = sp.Matrix([trig_form(potential.diff(qi).collected()) for qi in q])
    T = sp.Rational(1, 2) * (sp.Matrix(dq).T * M * sp.Matrix(dq))[0, 0]
    return EquationsOfMotion(robot=robot, M=IM(M), c=IM(c), g=IM(g), S=IM(S),
                             christoffel=tuple(christoffel), kinetic=T, potential=U)


def _planar_mass_series(robot: Robot, phasors: list[Phasors]
                        ) -> tuple[dict[tuple[int, int], TrigSeries],
                                   dict[tuple[int, int], sp.Expr]]:
    """Return the upper triangle of M as trigonometric series, and grouped link by link.

    Both are keyed ``(i, j)`` with ``i <= j``; the grouped form is ``I_i + m_i (...)``.
    """
    n, q = robot.n, robot.q
    columns = [[com.diff(qi) for qi in q] for com in phasors]
    series: dict = {}
    grouped: dict = {}
    for i in range(n):
        for j in range(i, n):
            total = TrigSeries({})
            terms = []
            for body, cols in zip(robot.bodies, columns, strict=True):
                rate = body.angular_jacobian[2, i] * body.angular_jacobian[2, j]
                if rate != 0:
                    total = total + TrigSeries.constant(body.inertia[2, 2] * rate)
                    terms.append(body.inertia[2, 2] * rate)
                dot = TrigSeries.dot(cols[i], cols[j])
                total = total + dot.scale(body.mass)
                terms.append(body.mass * _content_factored(dot.collected()))
            series[i, j] = total
            grouped[i, j] = sp.Add(*terms)
    return series, grouped


def _planar_velocity_terms(series: dict[tuple[int, int], TrigSeries], q: Sequence[sp.Symbol],
                           dq: Sequence[sp.Symbol]) -> tuple[list[IM], sp.Matrix, sp.Matrix]:
    """Return the Christoffel matrices, c (n, 1) and S (n, n) from the series of M.

    The derivatives of M are taken term-wise on the series, each once (memoized).
    """
    n = len(q)
    split = frozenset(dq)

    def entry(i: int, j: int) -> TrigSeries:
        return series[min(i, j), max(i, j)]

    derivative: dict = {}

    def dM(i: int, j: int, k: int) -> TrigSeries:
        key = (min(i, j), max(i, j), k)
        if key not in derivative:
            derivative[key] = entry(i, j).diff(q[k])
        return derivative[key]

    christoffel, c, S = [], sp.zeros(n, 1), sp.zeros(n, n)
    half = sp.Rational(1, 2)
    for k in range(n):
        Ck = [[(dM(k, j, i) + dM(k, i, j) - dM(i, j, k)).scale(half) for j in range(n)]
              for i in range(n)]
        christoffel.append(IM(n, n, lambda i, j, Ck=Ck: trig_form(Ck[i][j].collected())))
        ck = TrigSeries({})
        for j in range(n):
            column = TrigSeries({})
            for i in range(n):
                column = column + Ck[i][j].scale(dq[i])
            S[k, j] = trig_form(column.collected(), split)
            ck = ck + column.scale(dq[j])
        c[k] = trig_form(ck.collected(), split)
    return christoffel, c, S


def _planar_potential(robot: Robot, phasors: list[Phasors]) -> TrigSeries:
    r"""Return :math:`U = -\sum_i m_i\,g_0^T p_{c,i}` [J] as a trigonometric series."""
    gravity = sp.Matrix(robot.gravity)
    potential = TrigSeries({})
    for body, com in zip(robot.bodies, phasors, strict=True):
        projected = TrigSeries.dot(com, Phasors.constant(gravity[0], gravity[1]))
        potential = potential - projected.scale(body.mass)
    return potential


@lru_cache(maxsize=64)
def derive_dynamics(robot: Robot) -> EquationsOfMotion:
    r"""Derive M, c, S, g, the energies and the friction of ``robot`` (cached per model).

    The links' model of :func:`derive_rigid_dynamics`, with the drive train of
    ``robot.drive`` added (:func:`armkit.model.equations.with_drive`: :math:`M + B_m`, the
    friction :math:`F_v \dot q + F_s\,\mathrm{sgn}(\dot q)` in :math:`u`).

    Raises
    ------
    ModelError
        When the robot has no inertial data.
    """
    return with_drive(derive_rigid_dynamics(robot), robot.drive)


__all__ = ["EquationsOfMotion", "SkewCheck", "derive_dynamics", "derive_rigid_dynamics"]
