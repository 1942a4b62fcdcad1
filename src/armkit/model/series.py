r"""Dynamics of spatial chains with numeric parameters as Fourier sums (the compact route).

Every quantity is a :class:`~armkit.model.compact.Fourier` sum built from the chain
description ``Robot.chain`` (:mod:`armkit.model.chain`), so revolute and prismatic joints,
DH rows and URDF joints take one route. Body ``i``'s Jacobian is written in frame ``i``:
walking back from joint ``i`` to 1 with
:math:`W \leftarrow W\,G_k^{-1} B_{k-1}^{-1}` (:math:`G_k = O_k\,\mathrm{Motion}_k`) gives
the axis :math:`z_k = R_W u_k` and the joint point :math:`o_k = p_W` in frame ``i``; then
:math:`J_{v,k} = z_k\times(c_i - o_k)`, :math:`J_{\omega,k} = z_k` (revolute) or
:math:`J_{v,k} = z_k`, :math:`J_{\omega,k} = 0` (prismatic), and
:math:`M \mathrel{+}= m_i J_v^T J_v + J_\omega^T I_i J_\omega`. The Christoffel symbols are
term-wise derivatives of M; :math:`g = \partial U/\partial q` from the COM heights in the
base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from armkit.errors import ModelError
from armkit.model.compact import Fourier, exact_float
from armkit.model.equations import EquationsOfMotion, SkewCheck
from armkit.model.symbols import as_expr

Mat = list[list[Fourier]]
Vec = list[Fourier]
Pose = tuple[Mat, Vec]

SKEW_STATES = 20
"""Seeded random states at which Ṁ − 2S is checked for skew symmetry."""
CLOSED_FORM_TERMS = 4000
"""Largest number of Fourier terms in the upper triangle of M for which the closed form
(M, the Christoffel symbols, c, S, g as SymPy) is derived; larger models (a 7-DOF arm
with offsets and full inertia tensors: tens of thousands of terms) are evaluated in
numbers only (:mod:`armkit.numeric.recursive`)."""


class ClosedFormTooLarge(ModelError):
    """The closed form of a numeric chain is over :data:`CLOSED_FORM_TERMS`."""

    def __init__(self, terms: int):
        super().__init__(f"the closed form of M has {terms} trigonometric terms (over the "
                         f"budget of {CLOSED_FORM_TERMS}): evaluated in numbers only")
        self.terms = terms


def _number(value, robot, what: str) -> float:
    number = robot.numeric(as_expr(value))
    try:
        return float(number)
    except TypeError:
        raise ModelError(f"{what} needs numeric values (got {number})") from None


def _array(matrix, robot, what: str) -> np.ndarray:
    m = sp.Matrix(matrix)
    return np.array([[_number(m[r, c], robot, what) for c in range(m.cols)]
                     for r in range(m.rows)])


def _const_pose(n: int, T: np.ndarray) -> Pose:
    R = [[Fourier.constant(n, T[r, c]) for c in range(3)] for r in range(3)]
    return R, [Fourier.constant(n, T[r, 3]) for r in range(3)]


def _motion(n: int, joint: int, kind: str, axis: np.ndarray, sign: float = 1.0) -> Pose:
    """Return the motion of ``joint`` (at ``sign * q``) as a pose of Fourier sums."""
    if kind == "P":
        step = Fourier.power(n, joint)
        identity = [[Fourier.constant(n, float(r == c)) for c in range(3)] for r in range(3)]
        return identity, [step.scale(sign * axis[r]) for r in range(3)]
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    K2 = K @ K
    cos, sin = Fourier.wave(n, joint), Fourier.wave(n, joint, sine=True)
    R = [[Fourier.constant(n, float(r == c) + K2[r, c]) + sin.scale(sign * K[r, c])
          + cos.scale(-K2[r, c]) for c in range(3)] for r in range(3)]
    return R, [Fourier.empty(n) for _ in range(3)]


def _dot(u: Vec, v: Vec) -> Fourier:
    out = u[0] * v[0]
    for x, y in zip(u[1:], v[1:], strict=True):
        out = out + x * y
    return out


def _cross(u: Vec, v: Vec) -> Vec:
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _matvec(A: Mat, v: Vec) -> Vec:
    return [_dot(row, v) for row in A]


def _compose(A: Pose, B: Pose) -> Pose:
    (RA, pA), (RB, pB) = A, B
    columns = [[RB[r][c] for r in range(3)] for c in range(3)]
    R = [[_dot(RA[r], columns[c]) for c in range(3)] for r in range(3)]
    moved = _matvec(RA, pB)
    return R, [moved[r] + pA[r] for r in range(3)]


def _inverse(A: Pose) -> Pose:
    R, p = A
    Rt = [[R[c][r] for c in range(3)] for r in range(3)]
    back = _matvec(Rt, p)
    return Rt, [x.scale(-1.0) for x in back]


@dataclass(frozen=True, eq=False)
class ChainSeries:
    """The dynamic model of a numeric chain as Fourier sums.

    Attributes
    ----------
    M : list of list of Fourier
        ``M[i][j]``, (n, n).
    christoffel : list of list of list of Fourier
        ``C[k][i][j]`` with ``c_k = dq^T C_k dq``.
    gravity : list of Fourier
        ``g[k]``.
    potential : Fourier
    """

    M: Mat
    christoffel: list[Mat]
    gravity: Vec
    potential: Fourier

    @property
    def terms(self) -> int:
        """Number of Fourier terms in the upper triangle of M."""
        return sum(len(self.M[i][j]) for i in range(self.n) for j in range(i, self.n))

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.M)

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """M at joint variables ``q``, shape ``batch + (n, n)``."""
        q = np.asarray(q, dtype=float)
        return np.stack([np.stack([e(q) for e in row], axis=-1) for row in self.M], axis=-2)

    def coriolis_matrix(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """S(q, dq) with ``S_kj = sum_i C_k[i][j] dq_i``, shape ``batch + (n, n)``."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        C = np.stack([np.stack([np.stack([e(q) for e in row], axis=-1) for row in Ck],
                               axis=-2) for Ck in self.christoffel], axis=-3)
        return np.einsum("...kij,...i->...kj", C, dq)

    def evaluate(self, q, dq, ddq) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return ``M, c, g, u`` at one state or a batch (last axis n)."""
        dq, ddq = np.asarray(dq, dtype=float), np.asarray(ddq, dtype=float)
        M = self.inertia(q)
        c = np.einsum("...kj,...j->...k", self.coriolis_matrix(q, dq), dq)
        g = np.stack([e(np.asarray(q, dtype=float)) for e in self.gravity], axis=-1)
        return M, c, g, np.einsum("...ij,...j->...i", M, ddq) + c + g

    def skew_check(self) -> SkewCheck:
        """Check ``Ṁ − 2S`` for skew symmetry at :data:`SKEW_STATES` seeded random states."""
        n = self.n
        rng = np.random.default_rng(0)
        q, dq = rng.uniform(-np.pi, np.pi, (SKEW_STATES, n)), rng.uniform(-2, 2, (SKEW_STATES, n))
        Mdot = sum((np.stack([np.stack([e.diff(k)(q) for e in row], axis=-1) for row in self.M],
                             axis=-2) * dq[:, k, None, None] for k in range(n)),
                   np.zeros((SKEW_STATES, n, n)))
        N = Mdot - 2 * self.coriolis_matrix(q, dq)
        scale = max(1.0, float(np.abs(Mdot).max()))
        passed = bool(np.abs(N + np.swapaxes(N, -1, -2)).max() <= 1e-9 * scale)
        return SkewCheck(passed, f"numeric ({SKEW_STATES} random states)")


def chain_inertia(robot) -> tuple[Mat, list[Pose]]:
    """Return M (Fourier sums) and the body frames ``T_0^i`` of a numeric chain.

    Raises
    ------
    ModelError
        Unless the robot has a chain description with numbers for every parameter.
    """
    if not robot.chain or len(robot.chain_bodies) != robot.n:
        raise ModelError("the compact route needs a chain description (DH or URDF)")
    n = robot.n
    joints = robot.chain
    axes = [_array(j.axis, robot, "the chain").ravel() for j in joints]
    moves = [_compose(_const_pose(n, _array(j.origin, robot, "the chain")),
                      _motion(n, i, j.joint, axes[i])) for i, j in enumerate(joints)]
    afters = [_array(j.after, robot, "the chain") for j in joints]
    back_moves = [_inverse(m) for m in moves]
    back_afters = [_const_pose(n, np.linalg.inv(a)) for a in afters]
    frames: list[Pose] = []
    pose = _const_pose(n, np.eye(4))
    for move, after in zip(moves, afters, strict=True):
        pose = _compose(_compose(pose, move), _const_pose(n, after))
        frames.append(pose)
    M = [[Fourier.empty(n) for _ in range(n)] for _ in range(n)]
    for i in range(n):
        body = robot.chain_bodies[i]
        mass = _number(body.mass, robot, "a mass")
        inertia = _array(body.inertia, robot, "an inertia")
        com = [Fourier.constant(n, x) for x in _array(body.com, robot, "a COM").ravel()]
        W = back_afters[i]
        linear: list[Vec] = [[] for _ in range(i + 1)]
        angular: list[Vec | None] = [None] * (i + 1)
        for k in range(i, -1, -1):
            R, o = W
            z = [_dot(R[r], [Fourier.constant(n, x) for x in axes[k]]) for r in range(3)]
            if joints[k].joint == "R":
                angular[k] = z
                linear[k] = _cross(z, [com[r] - o[r] for r in range(3)])
            else:
                linear[k] = z
            if k > 0:
                W = _compose(_compose(W, back_moves[k]), back_afters[k - 1])
        for a in range(i + 1):
            wa = angular[a]
            Iw = None if wa is None else [
                sum((wa[c].scale(inertia[r, c]) for c in range(3)), Fourier.empty(n))
                for r in range(3)]
            for b in range(a, i + 1):
                value = _dot(linear[a], linear[b]).scale(mass)
                wb = angular[b]
                if Iw is not None and wb is not None:
                    value = value + _dot(Iw, wb)
                M[a][b] = M[a][b] + value
    for a in range(n):
        for b in range(a):
            M[a][b] = M[b][a]
    return M, frames


def chain_series(robot, *, budget: int | None = None) -> ChainSeries:
    """Return the dynamic model of a numeric chain as :class:`ChainSeries`.

    Raises
    ------
    ClosedFormTooLarge
        When M has more than ``budget`` terms (checked before the Christoffel symbols).
    """
    n = robot.n
    M, frames = chain_inertia(robot)
    terms = sum(len(M[i][j]) for i in range(n) for j in range(i, n))
    if budget is not None and terms > budget:
        raise ClosedFormTooLarge(terms)
    derivative: dict = {}

    def dM(i: int, j: int, k: int) -> Fourier:
        key = (min(i, j), max(i, j), k)
        if key not in derivative:
            derivative[key] = M[i][j].diff(k)
        return derivative[key]

    christoffel = [[[(dM(k, j, i) + dM(k, i, j) - dM(i, j, k)).scale(0.5) for j in range(n)]
                    for i in range(n)] for k in range(n)]
    gravity = [_number(x, robot, "gravity") for x in robot.gravity]
    potential = Fourier.empty(n)
    for (R, p), body in zip(frames, robot.chain_bodies, strict=True):
        com = _array(body.com, robot, "a COM").ravel()
        mass = _number(body.mass, robot, "a mass")
        for r in range(3):
            if gravity[r]:
                height = p[r] + sum((R[r][c].scale(com[c]) for c in range(3)), Fourier.empty(n))
                potential = potential - height.scale(mass * gravity[r])
    return ChainSeries(M, christoffel, [potential.diff(k) for k in range(n)], potential)


def _by_angle(pairs, q) -> sp.Expr:
    """Collect ``sum_p series_p * outer_p * inner_p`` by trigonometric term, then by ``outer``.

    The result is ``sum_k cos(k.q) sum_o o (sum a inner) + sin(k.q) (...)``, so each angle
    (times its power of the prismatic variables) and each outer factor (a joint velocity)
    is written once per term.
    """
    groups: dict = {}
    for series, outer, inner in pairs:
        for k, a, b, p in zip(series.k, series.a, series.b, series.p, strict=True):
            key = (tuple(int(x) for x in k), tuple(int(x) for x in p))
            parts = groups.setdefault(key, ({}, {}))
            for index, value in ((0, a), (1, b)):
                if value:
                    parts[index].setdefault(outer, []).append(
                        exact_float(value) if inner == 1 else
                        sp.Mul(exact_float(value), inner, evaluate=False))
    terms = []
    for (key, powers), parts in groups.items():
        angle = sp.Add(*(ki * qi for ki, qi in zip(key, q, strict=True) if ki))
        poly = sp.Mul(*(qi ** pi for pi, qi in zip(powers, q, strict=True) if pi))
        waves = ((sp.cos(angle) if angle != 0 else sp.Integer(1)), sp.sin(angle))
        for wave, part in zip(waves, parts, strict=True):
            if part:  # built unevaluated: these products never simplify further
                inside = sp.Add(*(sp.Add(*inner, evaluate=False) if outer == 1 else
                                  sp.Mul(outer, sp.Add(*inner, evaluate=False),
                                         evaluate=False)
                                  for outer, inner in part.items()), evaluate=False)
                factor = poly * wave
                terms.append(inside if factor == 1 else sp.Mul(factor, inside, evaluate=False))
    return sp.Add(*terms, evaluate=False)


def numeric_chain_dynamics(robot) -> EquationsOfMotion:
    """M, c, S, g, u and the energies of a chain (DH or URDF) with numeric parameters.

    Returns an :class:`~armkit.model.equations.EquationsOfMotion` whose entries are
    Fourier sums with float64 coefficients (:func:`chain_series`), carrying the series
    (``series``) and the numeric skew check.

    Raises
    ------
    ClosedFormTooLarge
        When M has more than :data:`CLOSED_FORM_TERMS` terms.
    ModelError
        When the robot has no chain description or a parameter has no value.
    """
    n, q, dq = robot.n, robot.q, robot.dq
    series = chain_series(robot, budget=CLOSED_FORM_TERMS)
    M, christoffel_series = series.M, series.christoffel
    christoffel, c, S, rows = [], sp.zeros(n, 1), sp.zeros(n, n), []
    for k in range(n):
        Ck = christoffel_series[k]
        christoffel.append(sp.ImmutableMatrix(n, n, lambda i, j, Ck=Ck: Ck[i][j].to_sympy(q)))
        for j in range(n):
            S[k, j] = _by_angle([(Ck[i][j], dq[i], 1) for i in range(n)], q)
        quadratic = [(Ck[i][j].scale(2.0 if i != j else 1.0), dq[i], dq[j])
                     for i in range(n) for j in range(i, n)]
        c[k] = _by_angle(quadratic, q)
        rows.append(quadratic + [(M[k][j], robot.ddq[j], 1) for j in range(n)])
    Mx = sp.ImmutableMatrix(n, n, lambda i, j: M[i][j].to_sympy(q))
    g = sp.ImmutableMatrix([term.to_sympy(q) for term in series.gravity])
    u = sp.ImmutableMatrix([_by_angle(rows[k] + [(series.gravity[k], 1, 1)], q)
                            for k in range(n)])
    T = sp.Rational(1, 2) * (sp.Matrix(dq).T * Mx * sp.Matrix(dq))[0, 0]
    return EquationsOfMotion(robot=robot, M=Mx, c=sp.ImmutableMatrix(c), g=g,
                             S=sp.ImmutableMatrix(S), christoffel=tuple(christoffel),
                             kinetic=T, potential=series.potential.to_sympy(q), torque=u,
                             skew=series.skew_check(), series=series)


__all__ = ["CLOSED_FORM_TERMS", "ChainSeries", "ClosedFormTooLarge", "chain_inertia",
           "chain_series", "numeric_chain_dynamics"]
