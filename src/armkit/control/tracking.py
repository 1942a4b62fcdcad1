r"""Joint-space trajectory tracking laws over any robot model, symbolic and numeric.

With :math:`e = q_d - q`, :math:`\dot e = \dot q_d - \dot q` and the model
:math:`M(q)\ddot q + S(q,\dot q)\dot q + g(q) = u` (Christoffel factorization, so that
:math:`\dot M - 2S` is skew-symmetric):

=========================  ==================================================================
law (``key``)              torque
=========================  ==================================================================
feedback linearization     :math:`u = M(\ddot q_d + K_D\dot e + K_P e) + c + g`
(``"fbl"``)                (computed torque; Siciliano et al. Sec. 8.5.2)
Lyapunov-based, global     :math:`u = M\ddot q_d + S(q,\dot q)\dot q_d + g + K_D\dot e + K_P e`
(``"glb"``)                (Paden and Panja 1988; the seed's eq. (6))
Slotine--Li (``"slotine-li"``) :math:`u = M\ddot q_r + S\dot q_r + g + K_D s`, with
                           :math:`\dot q_r = \dot q_d + \Lambda e`, :math:`s = \dot e + \Lambda e`
PD + gravity               :math:`u = g + K_P e + K_D\dot e`
(``"pd-gravity"``)
=========================  ==================================================================

Gains are scalars (times the identity), diagonals or full matrices, numbers or symbols
(:func:`gain_matrix`). Every law gives its torque symbolically (:meth:`TrackingLaw.symbolic`,
in ``q, dq`` and the reference symbols ``qd1.., dqd1.., ddqd1..``) and numerically, batched
over leading axes, from any model offering ``M(q), c(q, dq), g(q), S(q, dq)``
(:meth:`TrackingLaw.compute_torque`).

Examples
--------
>>> import sympy as sp
>>> from armkit.model import planar_chain, PlanarLink, derive_dynamics
>>> eom = derive_dynamics(planar_chain([PlanarLink("R", 1, sp.Rational(1, 2), 2, 0)]))
>>> FeedbackLinearization(gain_matrix(4, 1), gain_matrix(2, 1)).symbolic(eom)
Matrix([[ddqd1/2 - dq1 + dqd1 - 2*q1 + 2*qd1]])
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any, Callable, ClassVar, Sequence

import numpy as np
import sympy as sp

from armkit.model.symbols import joint_symbols
from armkit.symbolic.types import IM

LAW_KEYS = ("fbl", "glb", "slotine-li", "pd-gravity")
"""The ``key`` of every law, in the order the reports list them."""


def gain_matrix(value: Any, n: int) -> IM:
    """Return an ``(n, n)`` gain: a scalar times the identity, a diagonal or a matrix.

    Examples
    --------
    >>> gain_matrix([1, 2], 2)
    Matrix([
    [1, 0],
    [0, 2]])
    """
    def entry(x: Any) -> sp.Expr:
        if isinstance(x, sp.Basic):
            return sp.Integer(int(x)) if x.is_Float and float(x).is_integer() else x
        if isinstance(x, (int, np.integer)):
            return sp.Integer(int(x))
        x = float(x)
        return sp.Integer(int(x)) if x.is_integer() else sp.Float(x)

    if isinstance(value, (sp.MatrixBase, np.ndarray)) or (
            isinstance(value, (list, tuple)) and value and isinstance(value[0], (list, tuple))):
        m = sp.Matrix(value).applyfunc(entry)
        if m.shape != (n, n):
            raise ValueError(f"expected a {n}x{n} gain matrix, got shape {m.shape}")
        return IM(m)
    if isinstance(value, (list, tuple)):
        if len(value) != n:
            raise ValueError(f"expected {n} diagonal gains, got {len(value)}")
        return IM(sp.diag(*[entry(v) for v in value]))
    return IM(entry(value) * sp.eye(n))


def reference_symbols(n: int) -> tuple[tuple[sp.Symbol, ...], ...]:
    """``(qd, dqd, ddqd)``: the symbols ``qd1..``, ``dqd1..``, ``ddqd1..`` of the reference."""
    return tuple(tuple(sp.Symbol(f"{p}{i}", real=True) for i in range(1, n + 1))
                 for p in ("qd", "dqd", "ddqd"))


def error_symbols(n: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """``(e, de)``: the symbols ``e1..`` and ``de1..`` of the tracking error and its rate."""
    e, de = (tuple(sp.Symbol(f"{p}{i}", real=True) for i in range(1, n + 1))
             for p in ("e", "de"))
    return e, de


def display_form(expr: sp.Basic) -> sp.Basic:
    r"""Rename reference and error symbols for printing (:math:`q_{d1}`, :math:`\dot e_1`)."""
    names = {"qd": "q_{{d{}}}", "dqd": r"\dot{{q}}_{{d{}}}", "ddqd": r"\ddot{{q}}_{{d{}}}",
             "e": "e_{{{}}}", "de": r"\dot{{e}}_{{{}}}"}
    mapping = {}
    for symbol in expr.free_symbols:
        for prefix, pattern in names.items():
            rest = symbol.name[len(prefix):]
            if symbol.name.startswith(prefix) and rest.isdigit():
                mapping[symbol] = sp.Symbol(pattern.format(rest), real=True)
    return expr.xreplace(mapping)


@dataclass(frozen=True)
class _Terms:
    """The model terms at one state and the reference, in one backend."""

    M: Any
    c: Any
    g: Any
    S: Any
    e: Any
    de: Any
    dqd: Any
    ddqd: Any
    mv: Callable[[Any, Any], Any]  # model matrix times vector
    kv: Callable[[Any, Any], Any]  # gain times vector
    f: Any = 0  # joint friction F_v dq + F_s sgn(dq) (compensated by the model-based laws)


@dataclass(frozen=True)
class TrackingLaw:
    """Base of the tracking laws: proportional and derivative gains.

    Parameters
    ----------
    Kp, Kd : ImmutableMatrix, shape (n, n)
        Gains (see :func:`gain_matrix`); numbers for :meth:`compute_torque`.
    """

    Kp: IM
    Kd: IM

    key: ClassVar[str] = ""
    label: ClassVar[str] = ""
    formula: ClassVar[str] = ""

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.Kp.rows

    def _torque(self, x: _Terms, gains: dict) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def _symbolic_gains(self) -> dict:
        return {"Kp": sp.Matrix(self.Kp), "Kd": sp.Matrix(self.Kd)}

    @cached_property
    def _numeric_gains(self) -> dict:
        gains = {}
        for name, value in self._symbolic_gains().items():
            if value.free_symbols:
                names = ", ".join(sorted(map(str, value.free_symbols)))
                raise ValueError(f"{self.label}: gain {name} needs numbers for {names}")
            gains[name] = np.array(value.evalf(), dtype=float)
        return gains

    def symbolic_errors(self, M, c, g, S, e, de, dqd, ddqd, friction=None) -> IM:
        """Return the torque from matrices ``M, c, g, S`` and columns ``e, de, dqd, ddqd``.

        ``friction`` (n x 1, optional): the joint friction of the model, added by the
        model-based laws (feedback linearization, Paden-Panja, Slotine-Li).
        """
        col = sp.Matrix
        f = col(friction) if friction is not None else sp.zeros(col(g).rows, 1)
        terms = _Terms(col(M), col(c), col(g), col(S), col(e), col(de), col(dqd), col(ddqd),
                       mv=lambda A, v: A * v, kv=lambda K, v: K * v, f=f)
        return IM(self._torque(terms, self._symbolic_gains()))

    def symbolic(self, eom) -> IM:
        """Return the torque as SymPy in ``q, dq`` and ``qd, dqd, ddqd`` for a model ``eom``.

        ``eom`` is an :class:`~armkit.model.dynamics.EquationsOfMotion` or any record with
        ``M, c, g, S`` in the joint symbols.
        """
        n = self.n
        q, dq, _ = joint_symbols(n)
        qd, dqd, ddqd = (sp.Matrix(s) for s in reference_symbols(n))
        e, de = qd - sp.Matrix(q), dqd - sp.Matrix(dq)
        return self.symbolic_errors(eom.M, eom.c, eom.g, eom.S, e, de, dqd, ddqd,
                                    getattr(eom, "friction", None))

    def compute_torque(self, dynamics, q: np.ndarray, dq: np.ndarray, qd: np.ndarray,
                       dqd: np.ndarray, ddqd: np.ndarray) -> np.ndarray:
        """Numeric torque [N m], shape ``batch + (n,)``.

        ``dynamics`` offers ``M(q)``, ``c(q, dq)``, ``g(q)``, ``S(q, dq)`` batched
        (:class:`~armkit.numeric.evaluate.NumericDynamics`): the *controller's* model,
        which may differ from the plant's.
        """
        gains = self._numeric_gains
        q, dq = np.asarray(q, float), np.asarray(dq, float)
        friction = getattr(dynamics, "friction_torque", None)
        terms = _Terms(dynamics.M(q), dynamics.c(q, dq), dynamics.g(q), dynamics.S(q, dq),
                       np.asarray(qd, float) - q, np.asarray(dqd, float) - dq,
                       np.asarray(dqd, float), np.asarray(ddqd, float),
                       mv=lambda A, v: np.einsum("...ij,...j->...i", A, v),
                       kv=lambda K, v: v @ K.T,
                       f=friction(dq) if friction is not None else np.zeros_like(dq))
        return self._torque(terms, gains)


@dataclass(frozen=True)
class FeedbackLinearization(TrackingLaw):
    r"""Feedback linearization (computed torque).

    The closed loop is :math:`\ddot e + K_D\dot e + K_P e = 0` when the model is exact.
    """

    key: ClassVar[str] = "fbl"
    label: ClassVar[str] = "FBL"
    formula: ClassVar[str] = (r"u_{FBL} = M(q)\left(\ddot q_d + K_D \dot e + K_P e\right) + "
                              r"c(q, \dot q) + g(q)")

    def _torque(self, x: _Terms, k: dict) -> Any:
        return (x.mv(x.M, x.ddqd + x.kv(k["Kd"], x.de) + x.kv(k["Kp"], x.e)) + x.c + x.g
                + x.f)


@dataclass(frozen=True)
class PadenPanja(TrackingLaw):
    r"""The Lyapunov-based globally convergent law (Paden and Panja, 1988).

    :math:`V = \tfrac12\dot e^T M\dot e + \tfrac12 e^T K_P e` has
    :math:`\dot V = -\dot e^T K_D \dot e \le 0` thanks to the skew-symmetry of
    :math:`\dot M - 2S`.
    """

    key: ClassVar[str] = "glb"
    label: ClassVar[str] = "GLB"
    formula: ClassVar[str] = (r"u_{GLB} = M(q)\ddot q_d + S(q, \dot q)\dot q_d + g(q) + "
                              r"K_D \dot e + K_P e")

    def _torque(self, x: _Terms, k: dict) -> Any:
        return (x.mv(x.M, x.ddqd) + x.mv(x.S, x.dqd) + x.g + x.f + x.kv(k["Kd"], x.de)
                + x.kv(k["Kp"], x.e))


@dataclass(frozen=True)
class SlotineLi(TrackingLaw):
    r"""Slotine--Li passivity-based law.

    ``Lambda`` defaults to :math:`K_D^{-1}K_P`, which makes its PD part
    :math:`K_D s = K_D\dot e + K_P e` equal to the other laws'.
    """

    Lambda: IM | None = None

    key: ClassVar[str] = "slotine-li"
    label: ClassVar[str] = "Slotine-Li"
    formula: ClassVar[str] = (r"u_{SL} = M(q)\ddot q_r + S(q, \dot q)\dot q_r + g(q) + K_D s,"
                              r"\quad \dot q_r = \dot q_d + \Lambda e,\ s = \dot e + \Lambda e")

    def _symbolic_gains(self) -> dict:
        gains = super()._symbolic_gains()
        gains["Lambda"] = (sp.Matrix(self.Lambda) if self.Lambda is not None
                           else gains["Kd"].inv() * gains["Kp"])
        return gains

    def _torque(self, x: _Terms, k: dict) -> Any:
        lam = k["Lambda"]
        dqr = x.dqd + x.kv(lam, x.e)
        ddqr = x.ddqd + x.kv(lam, x.de)
        s = x.de + x.kv(lam, x.e)
        return x.mv(x.M, ddqr) + x.mv(x.S, dqr) + x.g + x.f + x.kv(k["Kd"], s)


@dataclass(frozen=True)
class PDGravity(TrackingLaw):
    """PD on the tracking error plus gravity compensation.

    No feedforward: tracking is only approximate; exact for set-point regulation.
    """

    key: ClassVar[str] = "pd-gravity"
    label: ClassVar[str] = "PD+g"
    formula: ClassVar[str] = r"u_{PD+g} = g(q) + K_P e + K_D \dot e"

    def _torque(self, x: _Terms, k: dict) -> Any:
        return x.g + x.kv(k["Kp"], x.e) + x.kv(k["Kd"], x.de)


LAWS: dict[str, type[TrackingLaw]] = {cls.key: cls for cls in
                                      (FeedbackLinearization, PadenPanja, SlotineLi, PDGravity)}
"""Law classes by key."""


def make_law(key: str, Kp: Any, Kd: Any, n: int, **options: Any) -> TrackingLaw:
    """Build the law ``key`` (one of :data:`LAW_KEYS`) with gains in any accepted form."""
    if key not in LAWS:
        raise ValueError(f"unknown tracking law {key!r} (expected one of {', '.join(LAW_KEYS)})")
    return LAWS[key](gain_matrix(Kp, n), gain_matrix(Kd, n), **options)


def fbl_minus_glb(M, S, e: Sequence, de: Sequence, Kp: IM, Kd: IM) -> IM:
    r"""Return the torque difference of the two laws in general form.

    :math:`\Delta u = (M - I)(K_D\dot e + K_P e) - S(q, \dot q)\,\dot e`.

    It follows from :math:`c = S\dot q` and :math:`S\dot q - S\dot q_d = -S\dot e`; the
    identity is checked against the two laws in the tests.
    """
    e, de = sp.Matrix(e), sp.Matrix(de)
    M, S = sp.Matrix(M), sp.Matrix(S)
    return IM((M - sp.eye(M.rows)) * (sp.Matrix(Kd) * de + sp.Matrix(Kp) * e) - S * de)


def lyapunov_glb(M: np.ndarray, e: np.ndarray, de: np.ndarray, Kp: np.ndarray) -> np.ndarray:
    r""":math:`V = \tfrac12\dot e^T M(q)\dot e + \tfrac12 e^T K_P e`, batched (shape ``batch``)."""
    kinetic = np.einsum("...i,...ij,...j->...", de, M, de)
    return 0.5 * kinetic + 0.5 * np.einsum("...i,ij,...j->...", e, np.asarray(Kp, float), e)
