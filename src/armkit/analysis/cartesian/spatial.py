r"""Spatial arms: the 6 × n geometric task, the numeric route, and named singularities.

**Numeric route.** When the symbolic :math:`M(q)` and :math:`J(q)` of a spatial arm exceed
:data:`armkit.symbolic.budgets.CARTESIAN_SYMBOLIC_INVERSION` (the Puma 560: tens of thousands
of operations), :math:`\Lambda = (J M^{-1} J^T)^{-1}` is not inverted symbolically: the
links' inertia matrix is summed in numbers at the configuration,

.. math::

    M(q^*) = \sum_i m_i J_{v,i}^T J_{v,i} + J_{\omega,i}^T R_i I_i R_i^T J_{\omega,i}
             \;(+\,B_m),

with the COM Jacobians differentiated symbolically and evaluated at :math:`q^*` (no
simplification, no derivation of the whole model), and :math:`\Lambda` follows by a linear
solve (:mod:`armkit.analysis.cartesian.numeric`).

**Singularities by decoupling** (Siciliano et al., Sec. 3.3; De Luca's Robotics 1 slides,
"kinematic singularities"). When the axes of the last three joints of a six-joint arm meet
in one point, the wrist centre :math:`p_W`, the Jacobian at :math:`p_W` is block lower
triangular, and moving the reference point does not change :math:`\det J`, so

.. math::

    \det J = \det J_{11}\,\det J_{22}, \qquad
    J_{11} = \frac{\partial p_W}{\partial (q_1, q_2, q_3)}, \quad
    J_{22} = (z_3\; z_4\; z_5).

Each determinant is a polynomial in :math:`c_i = \cos q_i`, :math:`s_i = \sin q_i` (and the
prismatic :math:`q_i`), factored exactly; a factor of :math:`\det J_{22}` is a *wrist*
singularity, a factor of :math:`\det J_{11}` in the third joint alone an *elbow*
singularity (arm stretched out or folded back), one in the second joint too a *shoulder*
singularity (wrist centre over the axis of the first joint). For the position task at the
wrist centre (no tool offset), :math:`J = (J_{11}\; 0)` and only the arm's factors remain.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal, Sequence

import numpy as np
import sympy as sp

from armkit.model.kinematics import point_jacobian
from armkit.model.robot import Robot
from armkit.symbolic.budgets import CARTESIAN_TIDY, SINGULAR_FACTOR_TIDY
from armkit.symbolic.tidy import tidy
from armkit.symbolic.types import IM

WRIST_TOL = 1e-9
"""Distance [m] below which the last three joint axes are taken to meet in one point."""

Role = Literal["wrist", "elbow", "shoulder", "arm"]


@dataclass(frozen=True)
class NamedFactor:
    """One factor of a decoupled Jacobian determinant.

    Attributes
    ----------
    expr : sympy.Expr
        The factor (trigonometric form), zero on the singular set.
    role : {"wrist", "elbow", "shoulder", "arm"}
    description : str
        The singularity's name and meaning, e.g. ``"wrist singularity (axes of joints 4
        and 6 aligned)"``.
    """

    expr: sp.Expr
    role: Role
    description: str


@dataclass(frozen=True)
class Decoupling:
    r"""The decoupled determinant of a spatial arm with a spherical wrist.

    Attributes
    ----------
    det_arm, det_wrist : sympy.Expr
        :math:`\det J_{11}` and :math:`\det J_{22}` (factored form).
    factors : tuple of NamedFactor
    tip_at_wrist : bool
        Whether the tip is the wrist centre (then the position task is the arm's).
    """

    det_arm: sp.Expr
    det_wrist: sp.Expr
    factors: tuple[NamedFactor, ...]
    tip_at_wrist: bool


def _numeric(matrix: sp.MatrixBase, robot: Robot, q: Sequence[float] | np.ndarray) -> np.ndarray:
    values = {**dict(robot.params), **{s: sp.Float(v, 17) for s, v in zip(robot.q, q,
                                                                       strict=True)}}
    return np.array(sp.Matrix(matrix).xreplace(values).evalf(17), dtype=float)


def inertia_at(robot: Robot, q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Return the joint-space inertia :math:`M(q^*)` (with :math:`B_m`) in numbers, (n, n).

    The plain sum over the bodies, each COM Jacobian differentiated symbolically and
    evaluated at ``q`` (no simplification).
    """
    M = np.zeros((robot.n, robot.n))
    for mass, inertia, Jv, Jw, R in _body_pieces(robot):
        Jv_, Jw_, R_ = (_numeric(x, robot, q) for x in (Jv, Jw, R))
        M += mass * Jv_.T @ Jv_ + Jw_.T @ R_ @ inertia @ R_.T @ Jw_
    if robot.drive is not None:
        M += _numeric(robot.drive.reflected_inertia, robot, q)
    return 0.5 * (M + M.T)


@lru_cache(maxsize=8)
def _body_pieces(robot: Robot) -> tuple[tuple[float, np.ndarray, IM, IM, IM], ...]:
    """Per body: mass, inertia (numbers), COM Jacobian, angular Jacobian, rotation (q)."""
    zero = [0.0] * robot.n
    return tuple((float(_numeric(sp.Matrix([body.mass]), robot, zero)[0, 0]),
                  _numeric(body.inertia, robot, zero),
                  IM(sp.Matrix(point_jacobian(robot, body.com)).subs(dict(robot.params))),
                  body.angular_jacobian, body.rotation) for body in robot.bodies)


def spherical_wrist(robot: Robot, seed: int = 0) -> bool:
    """Whether the axes of joints 4, 5, 6 of a six-joint chain meet in one point (revolute).

    Checked at three seeded random configurations with the numeric parameters.
    """
    if robot.n != 6 or len(robot.frames) != 7 or robot.joint_types[3:] != ("R", "R", "R"):
        return False
    if (set().union(*(sp.Matrix(f).free_symbols for f in robot.frames))
            - set(robot.q) - set(robot.params)):
        return False
    rng = np.random.default_rng(seed)
    for _ in range(3):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        frames = [_numeric(robot.frames[j], robot, q) for j in (3, 4, 5)]
        centre = frames[1][:3, 3]
        for frame in frames:
            if np.linalg.norm(np.cross(frame[:3, 2], centre - frame[:3, 3])) > WRIST_TOL:
                return False
    return True


def _polynomial(expr: sp.Expr, robot: Robot) -> tuple[sp.Expr, dict]:
    """Return ``expr`` as a polynomial in ``c_i, s_i`` (revolute) and ``q_i`` (prismatic)."""
    names: dict = {}
    for i, (qi, kind) in enumerate(zip(robot.q, robot.joint_types, strict=True), start=1):
        if kind == "R":
            names[sp.cos(qi)] = sp.Symbol(f"c{i}", real=True)
            names[sp.sin(qi)] = sp.Symbol(f"s{i}", real=True)
    expanded = sp.expand(sp.expand_trig(sp.expand(expr)))
    return expanded.xreplace(names), {v: k for k, v in names.items()}


def _factors(det: sp.Expr, robot: Robot) -> tuple[sp.Expr, list[tuple[sp.Expr, int]]]:
    """Factor ``det`` exactly; drop factors that are constant on the circle (c² + s²)."""
    poly, back = _polynomial(det, robot)
    constant, found = sp.factor_list(poly)
    rng = np.random.default_rng(1)
    kept = []
    for factor, power in found:
        trig = factor.xreplace(back)
        values = [complex(trig.subs(dict(zip(robot.q, rng.uniform(-3, 3, robot.n),
                                              strict=True))).evalf()).real for _ in range(3)]
        if np.ptp(values) < 1e-12 * max(1.0, abs(values[0])):
            constant *= sp.nsimplify(values[0], rational=True) ** power if values[0] else 0
            continue
        if SINGULAR_FACTOR_TIDY.allows(sp.count_ops(trig)):
            trig = tidy(trig, CARTESIAN_TIDY)
        kept.append((trig, int(power)))
    return constant, kept


def _role(factor: sp.Expr, robot: Robot, wrist: bool) -> NamedFactor:
    """Name a factor by the joints it involves (see the module docstring)."""
    if wrist:
        return NamedFactor(factor, "wrist", "wrist singularity (the axes of joints 4 and 6 "
                           "aligned: the wrist loses a rotation)")
    joints = {i for i, qi in enumerate(robot.q, start=1) if factor.has(qi)}
    if joints == {3}:
        kind: Role = "elbow" if robot.joint_types[2] == "R" else "arm"
        text = ("elbow singularity (the arm stretched out or folded back)" if kind == "elbow"
                else "arm singularity (the prismatic joint 3 at zero reach)")
        return NamedFactor(factor, kind, text)
    if 2 in joints:
        return NamedFactor(factor, "shoulder", "shoulder singularity (the wrist centre on "
                           "the axis of joint 1, up to the shoulder offset)")
    return NamedFactor(factor, "arm", "arm singularity (the wrist centre cannot move in one "
                       "direction)")


def harmonic_solution(factor: sp.Expr, robot: Robot) -> str:
    r"""Solve a factor :math:`A\sin q_k + B\cos q_k = 0` for one of its revolute joints.

    The joints are tried from the last; returns ``"q2 = atan2(-B, A) + k*pi"`` (``A``, ``B``
    in the other joints), or ``""`` when the factor has that form in none of them.
    """
    joints = [i for i, (qi, kind) in enumerate(zip(robot.q, robot.joint_types, strict=True))
              if kind == "R" and factor.has(qi)]
    poly, back = _polynomial(factor, robot)
    for k in reversed(joints):
        c, s = sp.Symbol(f"c{k + 1}", real=True), sp.Symbol(f"s{k + 1}", real=True)
        try:
            P = sp.Poly(poly, s, c)
        except sp.PolynomialError:
            continue
        if P.total_degree() != 1 or P.coeff_monomial(1) != 0:
            continue
        A = tidy(P.coeff_monomial(s).xreplace(back), CARTESIAN_TIDY)
        B = tidy(P.coeff_monomial(c).xreplace(back), CARTESIAN_TIDY)
        qk = robot.q[k]
        others = [sp.sstr(q) for q in robot.q if q != qk and not (A.has(q) or B.has(q))]
        free = f" (any {', '.join(others)})" if others else ""
        angle = sp.atan2(-B, A)
        base = "k*pi" if angle == 0 else f"{sp.sstr(angle)} + k*pi"
        return f"{qk} = {base}{free}"
    return ""


def decoupling(robot: Robot) -> Decoupling | None:
    r"""Return the decoupled, factored :math:`\det J` of a six-joint arm with a spherical wrist.

    ``None`` when the last three axes do not meet in one point.
    """
    if not spherical_wrist(robot):
        return None
    q = robot.q
    centre = sp.Matrix(robot.frames[4][:3, 3])
    J11 = sp.Matrix(point_jacobian(robot, centre))[:, :3].subs(q[0], 0)
    J22 = sp.Matrix.hstack(*(sp.Matrix(robot.frames[j][:3, 2]) for j in (3, 4, 5))).subs(q[0], 0)
    k_arm, arm = _factors(J11.det(method="berkowitz"), robot)
    k_wrist, wrist = _factors(J22.det(method="berkowitz"), robot)
    factors = (*(_role(f, robot, False) for f, _ in arm),
               *(_role(f, robot, True) for f, _ in wrist))
    rng = np.random.default_rng(2)
    tip_at_wrist = all(np.linalg.norm(_numeric(sp.Matrix(robot.tip) - centre, robot, x))
                       < WRIST_TOL for x in rng.uniform(-np.pi, np.pi, (3, robot.n)))
    return Decoupling(k_arm * sp.Mul(*(f**k for f, k in arm)),
                      k_wrist * sp.Mul(*(f**k for f, k in wrist)), factors, tip_at_wrist)


__all__ = ["Decoupling", "NamedFactor", "decoupling", "harmonic_solution", "inertia_at",
           "spherical_wrist"]
