r"""Joint-space regulation to a constant goal :math:`q_d`: PD laws, equilibria, Lyapunov.

The robot :math:`M(q)\ddot q + c(q,\dot q) + g(q) = u` under

* ``"pd"``: :math:`u = K_P e - K_D\dot q`,
* ``"pd-gravity"``: :math:`u = K_P e - K_D\dot q + \hat g(q)`,
* ``"pd-constant-gravity"``: :math:`u = K_P e - K_D\dot q + \hat g(q_d)`,

with :math:`e = q_d - q` and :math:`\hat g` the controller's model of the gravity (exact or
from :func:`armkit.control.model_error.mismatched_robot`). Writing the law's compensation as
:math:`\hat\gamma(q)` (0, :math:`\hat g(q)` or :math:`\hat g(q_d)`), the closed-loop
equilibria solve :math:`K_P(q_d - q) = g(q) - \hat\gamma(q)`, and

.. math:: V = \tfrac12\dot q^T M(q)\dot q + W(q) - W(\bar q), \qquad
          W(q) = \tfrac12 e^T K_P e + U(q) - \hat\Gamma(q),

with :math:`\nabla\hat\Gamma = \hat\gamma` (:math:`\hat\Gamma = 0`, :math:`\hat U(q)`,
:math:`\hat g(q_d)^T q`), gives :math:`\dot V = -\dot q^T K_D \dot q` by the skew symmetry of
:math:`\dot M - 2S` (Siciliano et al., Sec. 8.5.2; De Luca's Robotics 2 slides, "Regulation").
:math:`\nabla^2 W = K_P + \partial(g - \hat\gamma)/\partial q`: an equilibrium is stable where
it is positive definite, and the equilibrium is unique when
:math:`\lambda_{\min}(K_P) > \alpha \ge \sup_q \|\partial(g - \hat\gamma)/\partial q\|`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal, Sequence

import numpy as np
import sympy as sp

from armkit.model.equations import EquationsOfMotion
from armkit.model.symbols import as_expr
from armkit.numeric.compile import substitute
from armkit.numeric.evaluate import numeric_function
from armkit.symbolic.types import IM

Law = Literal["pd", "pd-gravity", "pd-constant-gravity"]
LAWS: tuple[Law, ...] = ("pd", "pd-gravity", "pd-constant-gravity")
LAW_LABELS = {"pd": "PD", "pd-gravity": "PD + gravity compensation",
              "pd-constant-gravity": "PD + constant gravity compensation at the goal"}


def exact_matrix(values) -> IM:
    """Return a numeric array as an exact SymPy matrix (decimals become rationals)."""
    array = np.atleast_1d(np.asarray(values, dtype=float))
    shape = array.shape if array.ndim == 2 else (array.shape[0], 1)
    return IM(*shape, [sp.nsimplify(float(x), rational=True) for x in array.reshape(-1)])


@dataclass(frozen=True, eq=False)
class Regulation:
    r"""One regulation problem: the true robot, the controller's model, the law and gains.

    Attributes
    ----------
    eom : EquationsOfMotion
        The true robot (numeric parameter values in ``eom.robot.params``).
    model : EquationsOfMotion
        The controller's model (``eom`` itself when exact).
    law : {"pd", "pd-gravity", "pd-constant-gravity"}
    Kp, Kd : ImmutableMatrix, shape (n, n)
        [N m/rad], [N m s/rad].
    qd : ImmutableMatrix, shape (n, 1)
        The goal [rad or m].
    """

    eom: EquationsOfMotion
    model: EquationsOfMotion
    law: Law
    Kp: IM
    Kd: IM
    qd: IM

    @property
    def q(self) -> tuple[sp.Symbol, ...]:
        """The joint variables."""
        return self.eom.robot.q

    def _numeric(self, value):
        return substitute(value, dict(self.eom.robot.params))

    def _model_numeric(self, value):
        return substitute(value, dict(self.model.robot.params))

    @cached_property
    def error(self) -> sp.Matrix:
        """:math:`e = q_d - q`."""
        return sp.Matrix(self.qd) - sp.Matrix(self.q)

    @cached_property
    def gravity(self) -> sp.Matrix:
        """The true :math:`g(q)`, numbers substituted."""
        return sp.Matrix(self._numeric(self.eom.g))

    @cached_property
    def compensation(self) -> sp.Matrix:
        r"""The law's gravity term :math:`\hat\gamma(q)`, numbers substituted."""
        n = len(self.q)
        if self.law == "pd":
            return sp.zeros(n, 1)
        g_hat = sp.Matrix(self._model_numeric(self.model.g))
        if self.law == "pd-gravity":
            return g_hat
        return g_hat.subs(dict(zip(self.q, self.qd, strict=True)))

    @cached_property
    def compensation_potential(self) -> sp.Expr:
        r""":math:`\hat\Gamma(q)` with :math:`\nabla\hat\Gamma = \hat\gamma`."""
        if self.law == "pd":
            return sp.Integer(0)
        if self.law == "pd-gravity":
            return as_expr(self._model_numeric(self.model.potential))
        return (self.compensation.T * sp.Matrix(self.q))[0, 0]

    @cached_property
    def equations(self) -> sp.Matrix:
        r"""The equilibrium equations :math:`K_P(q_d - q) - g(q) + \hat\gamma(q) = 0`."""
        return sp.Matrix(self.Kp) * self.error - self.gravity + self.compensation

    @cached_property
    def perturbation_jacobian(self) -> sp.Matrix:
        r""":math:`\partial(g - \hat\gamma)/\partial q` (symmetric), numbers substituted."""
        return (self.gravity - self.compensation).jacobian(sp.Matrix(self.q))

    @cached_property
    def potential(self) -> sp.Expr:
        r""":math:`W(q) = \tfrac12 e^T K_P e + U(q) - \hat\Gamma(q)`, numbers substituted."""
        e = self.error
        U = as_expr(self._numeric(self.eom.potential))
        return sp.Rational(1, 2) * (e.T * sp.Matrix(self.Kp) * e)[0, 0] + U \
            - self.compensation_potential

    def lyapunov(self, equilibrium: Sequence[float] | None = None) -> sp.Expr:
        r"""Return :math:`V = \tfrac12\dot q^T M\dot q + W(q) - W(\bar q)` (symbolic).

        Without ``equilibrium`` the constant :math:`W(\bar q)` is left out.
        """
        dq = sp.Matrix(self.eom.robot.dq)
        M = sp.Matrix(self._numeric(self.eom.M))
        V = sp.Rational(1, 2) * (dq.T * M * dq)[0, 0] + self.potential
        if equilibrium is not None:
            at = dict(zip(self.q, (sp.Float(float(x), 17) for x in equilibrium), strict=True))
            V -= sp.Float(float(self.potential.subs(at)), 17)
        return V

    def lyapunov_derivative(self) -> tuple[sp.Expr, sp.Expr]:
        r"""Return :math:`\dot V` along the closed loop, and :math:`\dot V + \dot q^T K_D\dot q`.

        :math:`\dot V = \dot q^T(u - S\dot q - g) + \tfrac12\dot q^T\dot M\dot q +
        \nabla W^T\dot q` (:math:`M\ddot q` replaced by the dynamics, no inverse needed),
        expanded; the second value is zero when the textbook identity holds.
        """
        dq = sp.Matrix(self.eom.robot.dq)
        S = sp.Matrix(self._numeric(self.eom.S))
        M_dot = sp.Matrix(self._numeric(self.eom.M_dot))
        u = sp.Matrix(self.Kp) * self.error - sp.Matrix(self.Kd) * dq + self.compensation
        grad = sp.Matrix([sp.diff(self.potential, qi) for qi in self.q])
        V_dot = ((dq.T * (u - S * dq - self.gravity))[0, 0]
                 + sp.Rational(1, 2) * (dq.T * M_dot * dq)[0, 0] + (grad.T * dq)[0, 0])
        damping = (dq.T * sp.Matrix(self.Kd) * dq)[0, 0]
        return sp.expand(-damping), sp.expand(V_dot + damping)

    def numeric(self) -> "NumericRegulation":
        """Compile the law's torque, the equations and their Jacobians (NumPy, batched)."""
        q, dq = self.q, self.eom.robot.dq
        return NumericRegulation(
            compensation=numeric_function(self.compensation, [q], what="compensation"),
            equations=numeric_function(self.equations, [q], what="equilibrium equations"),
            hessian=numeric_function(sp.Matrix(self.Kp) + self.perturbation_jacobian, [q],
                                     what="Hessian of W"),
            Kp=np.array(self.Kp, dtype=float), Kd=np.array(self.Kd, dtype=float),
            qd=np.array(self.qd, dtype=float).reshape(-1), dq=dq)


@dataclass(frozen=True)
class NumericRegulation:
    """Numeric functions of a :class:`Regulation` (batched over leading axes)."""

    compensation: object
    equations: object
    hessian: object
    Kp: np.ndarray
    Kd: np.ndarray
    qd: np.ndarray
    dq: tuple

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        r"""Return the law's torque :math:`K_P(q_d - q) - K_D\dot q + \hat\gamma(q)` [N m]."""
        comp = np.asarray(self.compensation(q))[..., 0]  # type: ignore[operator]
        return (np.einsum("ij,...j->...i", self.Kp, self.qd - q)
                - np.einsum("ij,...j->...i", self.Kd, dq) + comp)

    def residual(self, q: np.ndarray) -> np.ndarray:
        """Return the equilibrium equations at ``q`` (zero at an equilibrium) [N m]."""
        return np.asarray(self.equations(q))[..., 0]  # type: ignore[operator]

    def stiffness(self, q: np.ndarray) -> np.ndarray:
        r""":math:`\nabla^2 W(q)`, shape ``batch + (n, n)``."""
        H = np.asarray(self.hessian(q))  # type: ignore[operator]
        return 0.5 * (H + np.swapaxes(H, -1, -2))


__all__ = ["LAWS", "LAW_LABELS", "Law", "NumericRegulation", "Regulation", "exact_matrix"]
