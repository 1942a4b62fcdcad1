r"""Numeric constrained dynamics.

The same quantities as :mod:`armkit.analysis.constrained.constraints`, evaluated with NumPy at given
states (batched where the compiled functions allow).

``E`` and ``F`` are obtained by inverting :math:`[A; D]` numerically and
:math:`\dot F = -[A; D]^{-1}\,[\dot A; \dot D]\,F`, so no large symbolic inverse is compiled.
Sign convention: :math:`M\ddot q + c + g = u + A^T\lambda`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.analysis.constrained.constraints import Completion
from armkit.errors import ModelError, SingularConfigurationError
from armkit.model.dynamics import EquationsOfMotion
from armkit.model.symbols import joint_symbols
from armkit.numeric.evaluate import numeric_function, substitute
from armkit.symbolic.derivative import time_derivative


def compiled(matrix: sp.MatrixBase | sp.Expr, groups: Sequence[Sequence[sp.Symbol]],
             params: Mapping[sp.Symbol, float] | None = None, what: str = "expression"
             ) -> Callable[..., np.ndarray]:
    """Compile like :func:`armkit.numeric.evaluate.numeric_function` (batched, checked).

    With a fast path for one state (1-D inputs), as simulations call it thousands of times.
    """
    batched = numeric_function(matrix, groups, params=params, what=what)
    m = sp.Matrix(substitute(sp.Matrix(matrix), params))
    flat = [s for group in groups for s in group]
    single = sp.lambdify(flat, m, modules="numpy", cse=True)

    def evaluate(*arrays: np.ndarray) -> np.ndarray:
        if all(np.ndim(a) == 1 for a in arrays):
            return np.array(single(*np.concatenate(arrays)), dtype=float).reshape(m.shape)
        return batched(*arrays)

    return evaluate


DET_TOL = 1e-9
"""Smallest |det [A; D]| (relative to the product of the row norms) treated as nonsingular."""


@dataclass(frozen=True)
class NumericConstraints:
    """Compiled ``h(q)``, ``A(q)``, ``Adot(q, dq)`` (and ``D``, ``Ddot`` when completed)."""

    n: int
    m: int
    h: Callable[[np.ndarray], np.ndarray]
    A: Callable[[np.ndarray], np.ndarray]
    A_dot: Callable[[np.ndarray, np.ndarray], np.ndarray]
    D: Callable[[np.ndarray], np.ndarray] | None = None
    D_dot: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None

    @staticmethod
    def from_symbolic(h: sp.MatrixBase, A: sp.MatrixBase, q: Sequence[sp.Symbol],
                      params: Mapping[sp.Symbol, float] | None = None,
                      D: sp.MatrixBase | None = None) -> "NumericConstraints":
        """Compile from SymPy ``h`` (m x 1), ``A`` and optionally ``D``."""
        dq = joint_symbols(len(q))[1]
        hf = compiled(sp.Matrix(h), [q], params, "h(q)")
        Af = compiled(sp.Matrix(A), [q], params, "A(q)")
        Adf = compiled(time_derivative(A, q, dq), [q, dq], params, "dA/dt")
        Df = Ddf = None
        if D is not None:
            Df = compiled(sp.Matrix(D), [q], params, "D(q)")
            Ddf = compiled(time_derivative(D, q, dq), [q, dq], params, "dD/dt")
        return NumericConstraints(len(q), sp.Matrix(h).rows, lambda x: hf(x)[..., 0], Af, Adf,
                                  Df, Ddf)

    @staticmethod
    def from_completion(completion: Completion,
                        params: Mapping[sp.Symbol, float] | None = None
                        ) -> "NumericConstraints":
        """Compile the constraints and completion ``D`` of a :class:`Completion`."""
        c = completion.constraints
        return NumericConstraints.from_symbolic(c.h, c.A, c.q, params, completion.D)

    def project(self, q_guess: np.ndarray, *, tol: float = 1e-12, max_iter: int = 100
                ) -> np.ndarray:
        """Return the configuration on :math:`h(q) = 0` nearest ``q_guess``.

        Gauss-Newton with minimum-norm steps.

        Raises
        ------
        SingularConfigurationError
            When the iteration does not reach ``|h| <= tol``.
        """
        q = np.array(q_guess, dtype=float)
        for _ in range(max_iter):
            r = self.h(q)
            if np.linalg.norm(r) <= tol:
                return q
            q = q - np.linalg.lstsq(self.A(q), r, rcond=None)[0]
        if np.linalg.norm(self.h(q)) <= 1e3 * tol:
            return q
        raise SingularConfigurationError(
            f"no configuration on h(q) = 0 found near {np.round(q_guess, 4).tolist()} "
            f"(|h| = {np.linalg.norm(self.h(q)):.3g} after {max_iter} steps)")

    def _completed(self) -> tuple[Callable[[np.ndarray], np.ndarray],
                                  Callable[[np.ndarray, np.ndarray], np.ndarray]]:
        if self.D is None or self.D_dot is None:
            raise ModelError("these constraints have no completion D (compile them with "
                             "NumericConstraints.from_completion)")
        return self.D, self.D_dot

    def completion(self, q: np.ndarray) -> np.ndarray:
        """:math:`D(q)`, shape ``batch + (n - m, n)``.

        Raises
        ------
        ModelError
            When the constraints were compiled without a completion D.
        """
        D, _ = self._completed()
        return D(q)

    def blocks(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """``(E, F, det)`` at ``q``.

        Raises
        ------
        SingularConfigurationError
            When [A; D] is singular at ``q``.
        ModelError
            When the constraints were compiled without a completion D.
        """
        D, _ = self._completed()
        square = np.vstack([self.A(q), D(q)])
        det = float(np.linalg.det(square))
        scale = float(np.prod(np.linalg.norm(square, axis=1)))
        if abs(det) <= DET_TOL * max(scale, 1e-300):
            raise SingularConfigurationError(
                f"[A; D] is singular at q = {np.round(q, 6).tolist()} (det = {det:.3g})")
        inverse = np.linalg.inv(square)
        return inverse[:, :self.m], inverse[:, self.m:], det

    def F_dot(self, q: np.ndarray, dq: np.ndarray, F: np.ndarray) -> np.ndarray:
        r""":math:`\dot F = -[A; D]^{-1}[\dot A; \dot D] F`."""
        D, D_dot = self._completed()
        square = np.vstack([self.A(q), D(q)])
        square_dot = np.vstack([self.A_dot(q, dq), D_dot(q, dq)])
        return -np.linalg.solve(square, square_dot @ F)


@dataclass(frozen=True)
class ConstrainedModel:
    """A numeric constrained robot: constraints plus ``M, c, g`` and the potential energy."""

    constraints: NumericConstraints
    M: Callable[[np.ndarray], np.ndarray]
    c: Callable[[np.ndarray, np.ndarray], np.ndarray]
    g: Callable[[np.ndarray], np.ndarray]
    potential: Callable[[np.ndarray], float]

    @staticmethod
    def build(completion: Completion, eom: EquationsOfMotion,
              params: Mapping[sp.Symbol, float] | None = None) -> "ConstrainedModel":
        r"""Compile from a completion and the robot's equations of motion.

        A drive train's joint friction joins ``c`` (a velocity term of the same place in
        :math:`F^T(u - c - g - M \dot F v)`); ``M`` already holds :math:`B_m`.
        """
        params = dict(eom.robot.params) if params is None else dict(params)
        q, dq = eom.robot.q, eom.robot.dq
        M = compiled(eom.M, [q], params, "M(q)")
        velocity = eom.c if eom.friction is None else sp.Matrix(eom.c) + sp.Matrix(eom.friction)
        c = compiled(velocity, [q, dq], params, "c(q, dq)")
        g = compiled(eom.g, [q], params, "g(q)")
        U = compiled(sp.Matrix([[eom.potential]]), [q], params, "U(q)")
        return ConstrainedModel(NumericConstraints.from_completion(completion, params), M,
                                lambda a, b: c(a, b)[..., 0], lambda a: g(a)[..., 0],
                                lambda a: float(U(a)[0, 0]))

    def energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        """Kinetic plus potential energy [J]."""
        return float(0.5 * dq @ self.M(q) @ dq + self.potential(q))

    def reduced_acceleration(self, q: np.ndarray, v: np.ndarray, u: np.ndarray
                             ) -> tuple[np.ndarray, np.ndarray]:
        r"""``(dv, lam)``: :math:`\dot v` of the reduced dynamics and the constraint force.

        .. math:: F^T M F\,\dot v = F^T(u - c - g - M\dot F v), \quad
                  \lambda = E^T(M(F\dot v + \dot F v) + c + g - u)
        """
        E, F, _ = self.constraints.blocks(q)
        dq = F @ v
        Fd = self.constraints.F_dot(q, dq, F)
        M = self.M(q)
        w = M @ (Fd @ v) + self.c(q, dq) + self.g(q) - u
        dv = np.linalg.solve(F.T @ M @ F, -F.T @ w)
        lam = E.T @ (M @ (F @ dv) + w)
        return dv, lam

    def multiplier_acceleration(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray, *,
                                alpha: float = 0.0, beta: float = 0.0
                                ) -> tuple[np.ndarray, np.ndarray]:
        r"""``(ddq, lam)`` of the full model with Lagrange multipliers (KKT system).

        .. math:: \begin{pmatrix} M & -A^T \\ A & 0 \end{pmatrix}
                  \begin{pmatrix} \ddot q \\ \lambda \end{pmatrix} =
                  \begin{pmatrix} u - c - g \\ -\dot A\dot q - 2\alpha A\dot q - \beta^2 h
                  \end{pmatrix}

        with Baumgarte stabilization :math:`\ddot h + 2\alpha\dot h + \beta^2 h = 0`.
        """
        cons = self.constraints
        n, m = cons.n, cons.m
        A = cons.A(q)
        kkt = np.zeros((n + m, n + m))
        kkt[:n, :n] = self.M(q)
        kkt[:n, n:] = -A.T
        kkt[n:, :n] = A
        rhs = np.concatenate([u - self.c(q, dq) - self.g(q),
                              -cons.A_dot(q, dq) @ dq - 2 * alpha * (A @ dq)
                              - beta ** 2 * cons.h(q)])
        sol = np.linalg.solve(kkt, rhs)
        return sol[:n], sol[n:]
