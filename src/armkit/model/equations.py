r"""The record of a robot's dynamic model: :class:`EquationsOfMotion`.

Built by :func:`armkit.model.dynamics.derive_dynamics`; conventions in ``docs/conventions.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import sympy as sp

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
class EquationsOfMotion:
    """The dynamic model of a robot, all SymPy (build with :func:`derive_dynamics`).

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
    skew: SkewCheck | None = None
    series: Any = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.robot.n

    @cached_property
    def u(self) -> IM:
        """Return the joint torques ``M ddq + c + g`` (n x 1).

        Numeric DH chains give it collected by joint-angle sums (``torque``).
        """
        if self.torque is not None:
            return self.torque
        ddq = sp.Matrix(self.robot.ddq)
        return IM(sp.Matrix(self.M) * ddq + sp.Matrix(self.c) + sp.Matrix(self.g))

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
