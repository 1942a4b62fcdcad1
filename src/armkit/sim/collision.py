r"""A tracked motion with a contact force, watched by the momentum residual (one RK4 run).

The state integrated together by fixed-step RK4 is
:math:`(q, \dot q, I, r_J, r_\ell)`: the robot; the observer's integral
:math:`\dot I = u - \hat\beta(\tilde q, \dot{\tilde q}) + r` (:mod:`armkit.control.residual`,
measured states :math:`\tilde q = q + \nu` with sensor noise held over each ``dt``); a second,
joint-space residual :math:`\dot r_J = K_O(\hat M\ddot q + \hat n - u - r_J)` with the
simulator's exact :math:`\ddot q` (the cross-check); and the first-order lag of the true
external torque, :math:`\dot r_\ell = K_O(J_c^T F - r_\ell)`, the response the momentum residual
should reproduce. The controller tracks :math:`q_d(t)` by computed torque
:math:`u = \hat M(\ddot q_d + K_D\dot e + K_P e) + \hat n` or PD + gravity
:math:`u = K_P e + K_D \dot e + \hat g`, with the same model as the observer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Literal

import numpy as np

from armkit.control.residual import ObserverModel, momentum, nonlinear_terms
from armkit.control.trajectory import JointTrajectory
from armkit.numeric.arrays import frozen

ControlLaw = Literal["computed-torque", "pd-gravity"]


Plant = ObserverModel
"""The true robot: its accelerations are :math:`M^{-1}(u + \\tau_{ext} - n(q,\\dot q))` with
:math:`n = u(q,\\dot q,0)` from its inverse dynamics (friction included when it has some)."""


@dataclass(frozen=True)
class Contact:
    r"""A constant force ``force`` on a point over ``[t_start, t_end)``.

    ``jacobian(q)`` is the point's position Jacobian, shape ``(m, n)`` (m = len(force)).
    """

    t_start: float
    t_end: float
    force: np.ndarray
    jacobian: Callable[[np.ndarray], np.ndarray]

    def active(self, time: float) -> bool:
        """Whether the contact lasts at ``time`` [s] (``t_start <= time < t_end``)."""
        return self.t_start <= time < self.t_end

    def torque(self, on: bool, q: np.ndarray) -> np.ndarray:
        r"""Return :math:`J_c^T F` when ``on``, else 0 [N m]."""
        if not on:
            return np.zeros_like(q)
        return self.jacobian(q).T @ self.force


@dataclass(frozen=True)
class Observer:
    """The observer gain :math:`K_O` (n, n) [1/s] and the model it computes with."""

    gain: np.ndarray
    model: ObserverModel


@dataclass(frozen=True)
class CollisionRun:
    """Samples of one run (read-only), every ``record_every`` steps.

    Attributes
    ----------
    t : ndarray, shape (N,)
    q, dq, u, tau_ext, residual, residual_joint_space, lag : ndarray, shape (N, n)
        State, commanded torque, true external torque :math:`J_c^T F`, momentum residual,
        joint-space residual, first-order lag of the true external torque.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    u: np.ndarray
    tau_ext: np.ndarray
    residual: np.ndarray
    residual_joint_space: np.ndarray
    lag: np.ndarray


@dataclass(frozen=True)
class Tracking:
    """The executed motion: the trajectory, the law and its gains (n, n)."""

    trajectory: JointTrajectory
    law: ControlLaw
    Kp: np.ndarray
    Kd: np.ndarray

    def torque(self, model: ObserverModel, time: float, q: np.ndarray, dq: np.ndarray,
               M: np.ndarray, n: np.ndarray) -> np.ndarray:
        """Return the law's torque from the measured state [N m].

        ``M`` and ``n`` are the model's inertia and nonlinear terms at that state.
        """
        qd, dqd, ddqd = (np.asarray(a, float).reshape(-1) for a in self.trajectory.sample(time))
        feedback = self.Kp @ (qd - q) + self.Kd @ (dqd - dq)
        if self.law == "pd-gravity":
            return feedback + nonlinear_terms(model, q, np.zeros_like(dq))
        return M @ (ddqd + feedback) + n


def simulate_collision(plant: Plant, tracking: Tracking, contact: Contact, observer: Observer,
                       *, T: float, dt: float, substeps: int = 1, record_every: int = 10,
                       q_noise: float = 0.0, dq_noise: float = 0.0,
                       rng: np.random.Generator | None = None) -> CollisionRun:
    """Run the tracked motion from the trajectory's start ``(q_d(0), dq_d(0))``.

    Contact times should be multiples of ``dt / substeps`` (the force switches between
    RK4 steps).

    Parameters
    ----------
    plant : Plant
        The true robot.
    tracking : Tracking
    contact : Contact
    observer : Observer
    T, dt : float
        Duration and the sampling step [s] (noise is drawn once per ``dt``).
    substeps : int
        RK4 steps per ``dt``.
    record_every : int
        Record every this many ``dt``.
    q_noise, dq_noise : float
        Standard deviations of the measurement noise [rad, rad/s].
    rng : numpy.random.Generator, optional
        Needed when there is noise.
    """
    n = len(observer.gain)
    qd0, dqd0, _ = (np.asarray(a, float).reshape(-1) for a in tracking.trajectory.sample(0.0))
    steps = int(round(T / dt))
    noise = np.zeros((steps + 1, 2, n))
    if q_noise > 0 or dq_noise > 0:
        generator = rng if rng is not None else np.random.default_rng(0)
        noise = generator.normal(size=(steps + 1, 2, n)) * np.array([q_noise, dq_noise])[:, None]
    model, K = observer.model, observer.gain
    p0 = momentum(model, qd0 + noise[0, 0], dqd0 + noise[0, 1])

    noisy = bool(np.any(noise))
    same = plant is model

    def rhs(time: float, x: np.ndarray, nu: np.ndarray, on: bool
            ) -> tuple[np.ndarray, np.ndarray]:
        q, dq, integral, r_joint, lag = np.split(x, 5)
        mq, mdq = q + nu[0], dq + nu[1]
        M_m, n_m, S_m = model.M(mq), nonlinear_terms(model, mq, mdq), model.S(mq, mdq)
        M_q, n_q = (M_m, n_m) if not noisy else (model.M(q), nonlinear_terms(model, q, dq))
        M_p, n_p = (M_q, n_q) if same else (plant.M(q), nonlinear_terms(plant, q, dq))
        u = tracking.torque(model, time, mq, mdq, M_m, n_m)
        tau = contact.torque(on, q)
        ddq = np.linalg.solve(M_p, u + tau - n_p)
        r = K @ (M_m @ mdq - p0 - integral)
        beta_m = n_m - (S_m + S_m.T) @ mdq
        joint_space = M_q @ ddq + n_q - u
        rates = np.concatenate([dq, ddq, u - beta_m + r, K @ (joint_space - r_joint),
                                K @ (tau - lag)])
        return rates, np.concatenate([u, tau, r])

    x = np.concatenate([qd0, dqd0, np.zeros(3 * n)])
    h = dt / substeps
    records = []
    for k in range(steps + 1):
        time = k * dt
        nu = noise[k]
        if k % record_every == 0 or k == steps:
            _, extra = rhs(time, x, nu, contact.active(time))
            records.append((time, x.copy(), extra))
        if k == steps:
            break
        for s in range(substeps):
            ts = time + s * h
            on = contact.active(ts + h / 2)  # the force is constant over each whole step
            k1, _ = rhs(ts, x, nu, on)
            k2, _ = rhs(ts + h / 2, x + h / 2 * k1, nu, on)
            k3, _ = rhs(ts + h / 2, x + h / 2 * k2, nu, on)
            k4, _ = rhs(ts + h, x + h * k3, nu, on)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    t = np.array([r[0] for r in records])
    X = np.array([r[1] for r in records])
    E = np.array([r[2] for r in records])
    return CollisionRun(t=frozen(t), q=frozen(X[:, :n]), dq=frozen(X[:, n:2 * n]),
                        u=frozen(E[:, :n]), tau_ext=frozen(E[:, n:2 * n]),
                        residual=frozen(E[:, 2 * n:]),
                        residual_joint_space=frozen(X[:, 3 * n:4 * n]),
                        lag=frozen(X[:, 4 * n:]))


__all__ = ["CollisionRun", "Contact", "ControlLaw", "Observer", "Plant", "Tracking",
           "simulate_collision"]
