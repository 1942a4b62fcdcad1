r"""Collision detection with the momentum-based residual (De Luca & Mattone, ICRA 2005).

With the generalized momentum :math:`p = M(q)\dot q`, the dynamics give
:math:`\dot p = u + S^T(q,\dot q)\dot q - g(q) (- \tau_f) + \tau_{ext}` (since
:math:`\dot M = S + S^T`). The residual

.. math:: r(t) = K_O\Big(p(t) - \int_0^t \big(u - \beta(q,\dot q) + r\big)\,ds - p(0)\Big),
          \qquad \beta = g - S^T\dot q\ (+\ \tau_f),

obeys :math:`\dot r = K_O(\tau_{ext} - r)`: each component is a first-order filter of the
external joint torque :math:`\tau_{ext} = J_c^T F`, decoupled, with time constant
:math:`1/K_O`. Here :math:`\beta` is computed from any model's compiled dynamics as
:math:`\beta = n(q,\dot q) - (S + S^T)\dot q` with :math:`n = u(q,\dot q,0)` (the inverse
dynamics at zero acceleration: :math:`c + g` and friction when the model has it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


class ObserverModel(Protocol):
    """The compiled model the observer computes with (:class:`CompiledDynamics`)."""

    def M(self, q: np.ndarray) -> np.ndarray:  # noqa: N802 - math symbol
        """Inertia matrix, ``batch + (n, n)``."""
        ...

    def S(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:  # noqa: N802
        """Christoffel factorization, ``batch + (n, n)``."""
        ...

    def u(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Inverse dynamics, ``batch + (n,)``."""
        ...


def momentum(model: ObserverModel, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    r"""Return :math:`p = M(q)\dot q` [N m s]."""
    return np.einsum("...ij,...j->...i", model.M(q), dq)


def nonlinear_terms(model: ObserverModel, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    r"""Return :math:`n(q,\dot q) = u(q, \dot q, 0)` [N m]: c + g (+ friction)."""
    return model.u(q, dq, np.zeros_like(dq))


def beta(model: ObserverModel, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    r"""Return :math:`\beta = n(q,\dot q) - (S + S^T)\dot q = g - S^T\dot q\,(+\tau_f)` [N m]."""
    S = model.S(q, dq)
    return nonlinear_terms(model, q, dq) - np.einsum("...ij,...j->...i",
                                                     S + np.swapaxes(S, -1, -2), dq)


def residual(gain: np.ndarray, p: np.ndarray, p0: np.ndarray,
             integral: np.ndarray) -> np.ndarray:
    r"""Return :math:`r = K_O(p - p_0 - \int(u - \beta + r))` [N m]."""
    return np.einsum("ij,...j->...i", gain, p - p0 - integral)


@dataclass(frozen=True)
class Detection:
    """What the residual says about a contact.

    Attributes
    ----------
    detected_at : float or None
        First time [s] at or after the contact start with some ``|r_i| > threshold_i``.
    isolated_link : int or None
        1-based: the last joint whose residual exceeded its threshold during the contact
        (the contact is on that link or beyond none: the joints after the link in contact
        feel no torque).
    false_alarms : int
        Alarms (rising edges of ``any |r_i| > threshold_i``) outside the contact window and
        its decay ``t_end + settle``.
    alarm_time_outside : float
        Time [s] in alarm outside that window.
    """

    detected_at: float | None
    isolated_link: int | None
    false_alarms: int
    alarm_time_outside: float


def detect(t: np.ndarray, r: np.ndarray, threshold: np.ndarray, t_start: float, t_end: float,
           settle: float) -> Detection:
    """Return the detection time, isolation and false alarms of a residual history ``r`` (N, n).

    Examples
    --------
    >>> t = np.linspace(0, 1, 101)
    >>> r = np.zeros((101, 2)); r[50:70, 0] = 2.0
    >>> d = detect(t, r, np.array([1.0, 1.0]), 0.5, 0.7, 0.05)
    >>> d.detected_at, d.isolated_link, d.false_alarms
    (0.5, 1, 0)
    """
    above = np.abs(r) > threshold
    alarm = above.any(axis=1)
    during = (t >= t_start) & (t <= t_end)
    outside = ~((t >= t_start) & (t <= t_end + settle))
    hits = np.flatnonzero(alarm & (t >= t_start))
    detected = float(t[hits[0]]) if len(hits) and t[hits[0]] <= t_end + settle else None
    joints = np.flatnonzero((above & during[:, None]).any(axis=0))
    isolated = int(joints.max()) + 1 if len(joints) else None
    rising = alarm & ~np.concatenate([[False], alarm[:-1]])
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return Detection(detected, isolated, int((rising & outside).sum()),
                     float((alarm & outside).sum() * dt))


def force_estimate(Jc: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, int]:
    r"""Return :math:`\hat F = (J_c^T)^\# r` and the rank of :math:`J_c` (m, n).

    Only the components of F in the range of :math:`J_c` are observable from the joints.
    """
    return np.linalg.pinv(Jc.T) @ r, int(np.linalg.matrix_rank(Jc, tol=1e-9))


__all__ = ["Detection", "ObserverModel", "beta", "detect", "force_estimate", "momentum",
           "nonlinear_terms", "residual"]
