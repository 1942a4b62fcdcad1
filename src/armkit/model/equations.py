r"""The record of a robot's dynamic model: :class:`EquationsOfMotion`.

Built by :func:`armkit.model.dynamics.derive_dynamics`; conventions in ``docs/conventions.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import sympy as sp

from armkit.display import RichDisplay
from armkit.model.drive import DriveTrain
from armkit.model.kinematics import time_derivative
from armkit.model.robot import Robot
from armkit.symbolic.budgets import SYMBOLIC_SKEW_CHECK
from armkit.symbolic.types import IM


@dataclass(frozen=True)
class SkewCheck:
    """Whether ``Ṁ − 2S`` is skew-symmetric, and how that was checked.

    ``bool(check)`` is ``passed``; ``method`` is ``"symbolic"`` (``N + Nᵀ`` expands to zero)
    or ``"numeric (20 random states)"``.
    """

    passed: bool
    method: str

    def __bool__(self) -> bool:
        return self.passed


@dataclass(frozen=True, eq=False)
class EquationsOfMotion(RichDisplay):
    r"""The dynamic model of a robot, all SymPy (build with :func:`derive_dynamics`).

    Attributes
    ----------
    robot : Robot
    M : ImmutableMatrix, shape (n, n)
        Inertia matrix.
    c : ImmutableMatrix, shape (n, 1)
        Coriolis and centrifugal terms.
    g : ImmutableMatrix, shape (n, 1)
        Gravity terms.
    S : ImmutableMatrix, shape (n, n)
        Christoffel factorization, ``c = S dq``.
    christoffel : tuple of ImmutableMatrix
        ``C_k`` (n x n), with ``c_k = dq^T C_k dq``.
    kinetic, potential : sympy.Expr
        Energies T and U.
    torque : ImmutableMatrix, shape (n, 1), optional
        ``M ddq + c + g (+ friction)`` in a compact collected form when the route provides
        one (read it through :attr:`u`).
    friction : ImmutableMatrix, shape (n, 1), optional
        Joint friction :math:`F_v \dot q + F_s\,\mathrm{sgn}(\dot q)` of the drive train
        (``None``: no friction); part of :attr:`u`.
    rotor_inertia : ImmutableMatrix, shape (n, n), optional
        Reflected rotor inertia :math:`B_m = \mathrm{diag}(k_{r,i}^2 I_{m,i})`, already
        included in ``M`` (``None``: no rotors). See :mod:`armkit.model.drive`.
        ``M ddq + c + g`` in a compact collected form when the route provides one
        (read it through :attr:`u`).
    skew : SkewCheck, optional
        The skew-symmetry check when the route made it (read it through
        :attr:`skew_check`).
    series : ChainSeries, optional
        The model as Fourier sums (numeric chains, :mod:`armkit.model.series`): exact
        numeric evaluation without compiling the printed expressions.
    """

    robot: Robot
    M: IM
    c: IM
    g: IM
    S: IM
    christoffel: tuple[IM, ...]
    kinetic: sp.Expr
    potential: sp.Expr
    torque: IM | None = None
    friction: IM | None = None
    rotor_inertia: IM | None = None
    skew: SkewCheck | None = None
    series: Any = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.robot.n

    @cached_property
    def u(self) -> IM:
        """Return the joint torques ``M ddq + c + g (+ friction)`` (n x 1).

        Numeric DH chains give it collected by joint-angle sums (``torque``).
        """
        if self.torque is not None:
            return self.torque
        ddq = sp.Matrix(self.robot.ddq)
        u = sp.Matrix(self.M) * ddq + sp.Matrix(self.c) + sp.Matrix(self.g)
        return IM(u + sp.Matrix(self.friction) if self.friction is not None else u)

    @cached_property
    def M_dot(self) -> IM:
        """Time derivative of M along the motion."""
        return time_derivative(self.M, self.robot)

    @cached_property
    def skew_check(self) -> SkewCheck:
        """Whether ``Ṁ − 2S`` is skew-symmetric (a :class:`SkewCheck`).

        Symbolic (``N + Nᵀ`` expands to zero) when small enough, else numerically at
        20 seeded random states with random parameter values.
        """
        if self.skew is not None:
            return self.skew
        N = sp.Matrix(self.M_dot) - 2 * sp.Matrix(self.S)
        sym = N + N.T
        if SYMBOLIC_SKEW_CHECK.allows(sum(sp.count_ops(e) for e in sym)):
            return SkewCheck(all(sp.expand(e) == 0 for e in sym), "symbolic")
        import numpy as np

        rng = np.random.default_rng(0)
        symbols = sorted(sym.free_symbols, key=sp.default_sort_key)
        f = sp.lambdify(symbols, sym, modules="numpy", cse=True)
        ok = True
        for _ in range(20):
            values = rng.uniform(0.2, 1.5, len(symbols))
            ok &= bool(np.allclose(np.asarray(f(*values), dtype=float), 0.0, atol=1e-9))
        return SkewCheck(ok, "numeric (20 random states)")


def with_drive(eom: EquationsOfMotion, drive: DriveTrain | None) -> EquationsOfMotion:
    r"""Add a drive train to the rigid-body model ``eom``.

    :math:`M + B_m` with :math:`B_m = \mathrm{diag}(k_{r,i}^2 I_{m,i})` (constant, so
    :math:`c`, :math:`S`, the Christoffel symbols and :math:`g` are unchanged), the
    kinetic energy gains :math:`\tfrac12 \dot q^T B_m \dot q`, and the friction
    :math:`F_v \dot q + F_s\,\mathrm{sgn}(\dot q)` joins :math:`u` (see
    :mod:`armkit.model.drive` for the simplification this is).

    Examples
    --------
    >>> from armkit.model.drive import DriveTrain, JointDrive
    >>> from armkit.model.robot import planar_chain, PlanarLink
    >>> from armkit.model.dynamics import derive_dynamics
    >>> arm = planar_chain([PlanarLink("R", 1, sp.Rational(1, 2), 2, 0)])
    >>> drive = DriveTrain((JointDrive(sp.Rational(1, 100), 10, 3),))
    >>> eom = with_drive(derive_dynamics(arm), drive)
    >>> eom.M, eom.friction
    (Matrix([[3/2]]), Matrix([[3*dq1]]))
    """
    if drive is None:
        return eom
    robot = eom.robot
    B = drive.reflected_inertia if drive.has_rotors else None
    F = drive.friction(robot.dq) if drive.has_friction else None
    M, kinetic, torque = sp.Matrix(eom.M), eom.kinetic, eom.torque
    if B is not None:
        M = M + sp.Matrix(B)
        v = sp.Matrix(robot.dq)
        kinetic = kinetic + sp.Rational(1, 2) * (v.T * sp.Matrix(B) * v)[0, 0]
        if torque is not None:
            torque = IM(sp.Matrix(torque) + sp.Matrix(B) * sp.Matrix(robot.ddq))
    if F is not None and torque is not None:
        torque = IM(sp.Matrix(torque) + sp.Matrix(F))
    return replace(eom, M=IM(M), kinetic=kinetic, torque=torque, friction=F, rotor_inertia=B)
