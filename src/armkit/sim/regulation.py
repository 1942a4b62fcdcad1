r"""Simulation of a state-feedback law :math:`u(q, \dot q)` on the true robot, from many starts.

Fixed-step RK4 of :math:`M(q)\ddot q + c + g (+\ \text{friction}) = u(q,\dot q)` through the
plant's forward dynamics (:class:`~armkit.numeric.evaluate.CompiledDynamics`), every start
one row of a batch. The step is split so that RK4 stays stable for the closed loop's fastest
rate (:func:`closed_loop_rate`). Used by the ``regulation`` kind to confirm each equilibrium.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from armkit.errors import SimulationDivergedError
from armkit.numeric.arrays import frozen
from armkit.sim.tracking import MAX_RK4_STEPS, gain_rate, rk4_work


class Plant(Protocol):
    """Batched ``M(q)`` and forward dynamics (a compiled dynamics object)."""

    def M(self, q: np.ndarray) -> np.ndarray:  # noqa: N802 - math symbol
        """Inertia matrix, ``batch + (n, n)``."""
        ...

    def forward(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Joint accelerations, ``batch + (n,)``."""
        ...


@dataclass(frozen=True)
class Runs:
    """Time histories of a batch of runs (read-only).

    Attributes
    ----------
    t : ndarray, shape (N,)
        [s]
    q, dq : ndarray, shape (B, N, n)
        [rad, rad/s]
    substeps : int
        RK4 steps per recorded step ``dt``.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    substeps: int


def closed_loop_rate(plant: Plant, Kp: np.ndarray, Kd: np.ndarray, qs: np.ndarray) -> float:
    r"""Return a bound on the closed loop's fastest rate [1/s] at the configurations ``qs``.

    The largest of :math:`|\lambda(M^{-1}K_D)|`, :math:`\sqrt{|\lambda(M^{-1}K_P)|}` and the
    gains' own rate (:func:`armkit.sim.tracking.gain_rate`).
    """
    Minv = np.linalg.inv(plant.M(np.asarray(qs, float)))
    rate = gain_rate(Kp, Kd)
    for K, root in ((Kd, False), (Kp, True)):
        lam = float(np.abs(np.linalg.eigvals(Minv @ K)).max())
        rate = max(rate, float(np.sqrt(lam)) if root else lam)
    return rate


def simulate_feedback(plant: Plant, torque: Callable[[np.ndarray, np.ndarray], np.ndarray],
                      q0: np.ndarray, dq0: np.ndarray, *, T: float, dt: float, rate: float,
                      record_every: int = 10) -> Runs:
    """Integrate every start ``(q0[b], dq0[b])`` over ``[0, T]`` [s] with step ``dt``.

    Parameters
    ----------
    plant : Plant
    torque : callable
        ``torque(q, dq) -> u``, batched ``(B, n)``.
    q0, dq0 : ndarray, shape (B, n)
    T, dt : float
        Duration and step [s].
    rate : float
        Fastest closed-loop rate [1/s] (:func:`closed_loop_rate`).
    record_every : int
        Record one state every this many steps (and the last).

    Raises
    ------
    SimulationDivergedError
        When RK4 would need more than ``MAX_RK4_STEPS`` steps.
    """
    substeps, total = rk4_work(rate, T, dt)
    if total > MAX_RK4_STEPS:
        raise SimulationDivergedError(f"the closed loop is too stiff for RK4: rate {rate:.3g} "
                                      f"1/s needs {total} steps (at most {MAX_RK4_STEPS})")
    h = dt / substeps
    x = np.concatenate([np.asarray(q0, float), np.asarray(dq0, float)], axis=1)
    n = x.shape[1] // 2

    def rhs(x: np.ndarray) -> np.ndarray:
        q, dq = x[:, :n], x[:, n:]
        return np.concatenate([dq, plant.forward(q, dq, torque(q, dq))], axis=1)

    times, states = [0.0], [x.copy()]
    with np.errstate(all="ignore"):
        for k in range(total):
            k1 = rhs(x)
            k2 = rhs(x + h / 2 * k1)
            k3 = rhs(x + h / 2 * k2)
            k4 = rhs(x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[~np.isfinite(x).all(axis=1)] = np.nan
            if (k + 1) % (record_every * substeps) == 0 or k + 1 == total:
                times.append((k + 1) * h)
                states.append(x.copy())
    X = np.stack(states, axis=1)
    return Runs(frozen(times), frozen(X[..., :n]), frozen(X[..., n:]), substeps)


__all__ = ["Plant", "Runs", "closed_loop_rate", "simulate_feedback"]
