r"""Simulation of joint-space tracking laws: true plant, exact or perturbed controller model.

The plant integrates :math:`M(q)\ddot q + c(q,\dot q) + g(q) = u` with the robot's true
parameters (fixed-step RK4; by default the torque is re-evaluated at every stage, i.e. a
continuous control law; ``sampled=True`` holds it over each step). Each controller uses its
own model (:mod:`armkit.control.parametric`): the model rewritten in the dynamic
coefficients :math:`a_i` (:mod:`armkit.model.coefficients`) evaluated at the true values or
at perturbed ones (e.g. every :math:`a_i` off by ±20 %). All runs are integrated together
as one batch, so the compiled model functions are called once per stage for every law and
model. With a drive train (``docs/drive-train.md``) the plant integrates
:math:`(M + B_m)\ddot q + c + g + F_v\dot q + F_s\,\mathrm{sgn}(\dot q) = u`, Coulomb friction
exactly (:math:`\mathrm{sgn}(0) = 0`, no stiction, no smoothing: a fixed step chatters at
most one step around a velocity reversal), and the model-based laws compensate the plant's
friction at the measured velocity (their perturbed models change the link coefficients
only). See ``docs/tracking-control.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, Protocol, Sequence

import numpy as np

from armkit.control.parametric import BoundModel, ParametricModel
from armkit.control.tracking import TrackingLaw, lyapunov_glb
from armkit.control.trajectory import JointTrajectory
from armkit.errors import SimulationDivergedError


class Plant(Protocol):
    """The true robot of a simulation: batched ``M(q)`` and forward dynamics.

    :class:`~armkit.numeric.evaluate.NumericDynamics` and
    :class:`~armkit.numeric.evaluate.CompiledDynamics` are plants.
    """

    def M(self, q: np.ndarray) -> np.ndarray:  # noqa: N802 - math symbol
        """Inertia matrix, ``batch + (n, n)``."""
        ...

    def forward(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Joint accelerations ``M^-1 (u - c - g)``, ``batch + (n,)``."""
        ...


class Progress(Protocol):
    """Anything with ``advance(n)`` (a progress bar)."""

    def advance(self, n: int = 1) -> None:
        """Record ``n`` more units done."""
        ...


@dataclass(frozen=True)
class _Snapshot:
    """Model terms already evaluated at the current state (shared by every law)."""

    M_: np.ndarray
    c_: np.ndarray
    g_: np.ndarray
    S_: np.ndarray
    f_: np.ndarray | None = None

    def friction_torque(self, dq):  # noqa: D102
        return np.zeros_like(dq) if self.f_ is None else self.f_

    def M(self, q):  # noqa: N802, D102
        return self.M_

    def c(self, q, dq):  # noqa: D102
        return self.c_

    def g(self, q):  # noqa: D102
        return self.g_

    def S(self, q, dq):  # noqa: N802, D102
        return self.S_


@dataclass(frozen=True)
class TrackingCase:
    """One run: a law and the parameter values of the model its controller uses."""

    law: TrackingLaw
    model: str  # "true" or "perturbed"
    values: np.ndarray


@dataclass(frozen=True, eq=False)
class TrackingRun:
    r"""The time history of one case (arrays are read-only).

    Attributes
    ----------
    t : ndarray, shape (N,)
        [s]
    q, dq, e, de, u : ndarray, shape (N, n)
        State, tracking error ``qd - q`` and its rate, torque [N m].
    V : ndarray, shape (N,)
        :math:`\tfrac12\dot e^T M\dot e + \tfrac12 e^T K_P e` with the true M.
    diverged_at : float or None
        First time the state stopped being finite.
    """

    law: str
    label: str
    model: str
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    e: np.ndarray
    de: np.ndarray
    u: np.ndarray
    V: np.ndarray
    diverged_at: float | None = None
    summary: dict = field(default_factory=dict)


def _summary(t: np.ndarray, e: np.ndarray, u: np.ndarray, diverged_at: float | None) -> dict:
    en = np.linalg.norm(e, axis=-1)
    un = np.linalg.norm(u, axis=-1)
    ok = np.isfinite(en) & np.isfinite(un)
    half = ok & (t >= t[-1] / 2)
    return {
        "error_rms": float(np.sqrt(np.mean(en[ok] ** 2))) if ok.any() else float("nan"),
        "error_max_second_half": float(en[half].max()) if half.any() else float("nan"),
        "error_final": float(en[-1]),
        "torque_max": float(un[ok].max()) if ok.any() else float("nan"),
        "torque_rms": float(np.sqrt(np.mean(un[ok] ** 2))) if ok.any() else float("nan"),
        "diverged": diverged_at is not None,
        "diverged_at": diverged_at,
    }


RK4_SAFETY = 1.0
"""Largest ``h * rate`` accepted for RK4 (its stability limit on a real pole is 2.78)."""
MAX_RK4_STEPS = 2_000_000
"""Most RK4 steps of one tracking simulation, substeps included (``T/dt`` times the
substeps per step): the same bound as ``T/dt`` itself, so stiff gains cannot make the
work unbounded (ex5 with ``K_P = 1e12`` would need about 6e7)."""


def gain_rate(Kp, Kd) -> float:
    r"""Return the part of :func:`fastest_rate` that the gains alone give [1/s].

    That is :math:`\max(|\lambda(K_D)|, \sqrt{|\lambda(K_P)|})` (a lower bound on it, known
    without the model).

    >>> gain_rate(100 * np.eye(2), 20 * np.eye(2))
    20.0
    """
    rate = 0.0
    for K, root in ((Kd, False), (Kp, True)):
        lam = float(np.abs(np.linalg.eigvals(np.asarray(K, dtype=float))).max())
        rate = max(rate, float(np.sqrt(lam)) if root else lam)
    return rate


def rk4_work(rate: float, T: float, dt: float) -> tuple[int, int]:
    """Return ``(substeps per step, total RK4 steps)`` for a closed loop of rate ``rate``.

    The loop, as fast as ``rate`` [1/s], is simulated over ``T`` with step ``dt`` [s].

    >>> rk4_work(1e6, 4.0, 1e-3)
    (1000, 4000000)
    """
    substeps = max(1, int(np.ceil(dt * rate / RK4_SAFETY)))
    return substeps, max(1, int(round(T / dt))) * substeps


def fastest_rate(plant: Plant, laws: Sequence[TrackingLaw], trajectory: JointTrajectory, T: float,
                 q0: np.ndarray) -> float:
    r"""Return a bound on the fastest closed-loop rate [1/s].

    The bound is the largest of
    :math:`|\lambda(M^{-1}K_D)|`, :math:`\sqrt{|\lambda(M^{-1}K_P)|}`, :math:`|\lambda(K_D)|`,
    :math:`\sqrt{|\lambda(K_P)|}` with the true M along :math:`q_d(t)` and at ``q0``.

    A light arm with stiff gains (M/K_D of a few milliseconds) makes the closed loop stiff;
    :func:`simulate_tracking` splits its step so that RK4 stays stable.
    """
    qs = np.concatenate([trajectory.sample(np.linspace(0.0, T, 25))[0],
                         np.asarray(q0, float)[None]])
    Minv = np.linalg.inv(plant.M(qs))
    rate = 0.0
    for law in laws:
        Kp, Kd = (np.array(K.evalf(), dtype=float) for K in (law.Kp, law.Kd))
        rate = max(rate, gain_rate(Kp, Kd))
        for K, root in ((Kd, False), (Kp, True)):
            lam = np.abs(np.linalg.eigvals(Minv @ K)).max()
            rate = max(rate, float(np.sqrt(lam) if root else lam))
    return rate


def simulate_tracking(plant: Plant, controller: ParametricModel, cases: Sequence[TrackingCase],
                      trajectory: JointTrajectory, q0: np.ndarray, dq0: np.ndarray, *, T: float,
                      dt: float, record_every: int = 1, sampled: bool = False,
                      progress: Progress | None = None) -> list[TrackingRun]:
    """Integrate every case from ``(q0, dq0)`` over ``[0, T]`` with step ``dt`` [s].

    The step is split into ``ceil(dt * rate / RK4_SAFETY)`` RK4 substeps, with ``rate``
    from :func:`fastest_rate` (stored as ``summary["substeps"]``). With ``sampled`` the
    controller runs every ``dt`` and its torque is held (zero-order hold) over the step;
    otherwise it is re-evaluated at every RK4 stage (a continuous control law).

    Parameters
    ----------
    plant : Plant
        The true robot (``M, forward``), e.g. ``numeric_dynamics(eom)``.
    controller : ParametricModel
        The controller's model family; each case gives its parameter values.
    cases : sequence of TrackingCase
        The runs, integrated together as one batch.
    trajectory : JointTrajectory
        The desired motion :math:`q_d(t)`.
    q0, dq0 : ndarray, shape (n,)
        Initial state [rad, rad/s], the same for every case.
    T, dt : float
        Duration and step [s].
    record_every : int
        Record one sample every this many steps (and the last one).
    sampled : bool
        Zero-order hold of the torque over each ``dt``.
    progress : object with ``advance(n)``, optional
        Advanced once per 1 % of the steps.

    Returns
    -------
    list of TrackingRun
        One per case, in order.

    Raises
    ------
    SimulationDivergedError
        Before integrating, when the closed loop is so stiff that RK4 would need more than
        :data:`MAX_RK4_STEPS` steps (a coarser step would diverge).
    """
    rate = fastest_rate(plant, [c.law for c in cases], trajectory, T, q0)
    substeps, steps = rk4_work(rate, T, dt)
    if steps > MAX_RK4_STEPS:
        raise SimulationDivergedError(
            f"the closed loop is too stiff for RK4 at dt = {dt:g} s: its fastest rate is "
            f"{rate:.3g} 1/s, so each step needs {substeps} substeps, {steps} RK4 steps over "
            f"T = {T:g} s (expected at most {MAX_RK4_STEPS}; lower the gains or T)")
    schedule = _Schedule(steps=steps, h=dt / substeps, substeps=substeps,
                         record_every=record_every * substeps, sampled=sampled)
    values = np.stack([np.asarray(c.values, float) for c in cases])
    torque = _BatchTorque.build(controller.bind(values), cases, trajectory,
                                getattr(plant, "friction_torque", None))
    x0 = np.tile(np.concatenate([np.asarray(q0, float), np.asarray(dq0, float)]),
                 (len(cases), 1))
    history = _integrate(plant, torque, x0, schedule, progress)
    return _runs(plant, cases, trajectory, history, substeps)


@dataclass(frozen=True)
class _Schedule:
    """The RK4 steps of one simulation: ``steps`` of ``h`` [s], ``substeps`` per ``dt``."""

    steps: int
    h: float
    substeps: int
    record_every: int
    sampled: bool


@dataclass(frozen=True)
class _BatchTorque:
    """Every case's torque at one time and batched state, the model evaluated once."""

    model: BoundModel
    laws: tuple[TrackingLaw, ...]
    groups: Mapping[int, list[int]]  # law index -> rows of the batch that use it
    trajectory: JointTrajectory
    shape: tuple[int, int]
    friction: Callable[[np.ndarray], np.ndarray] | None = None  # the plant's, compensated

    @staticmethod
    def build(model: BoundModel, cases: Sequence[TrackingCase],
              trajectory: JointTrajectory,
              friction: Callable[[np.ndarray], np.ndarray] | None = None) -> "_BatchTorque":
        groups: dict[int, list[int]] = {}
        laws: list[TrackingLaw] = []
        for b, case in enumerate(cases):
            key = next((i for i, law in enumerate(laws) if law is case.law), None)
            if key is None:
                laws.append(case.law)
                key = len(laws) - 1
            groups.setdefault(key, []).append(b)
        return _BatchTorque(model, tuple(laws), groups, trajectory, (len(cases), trajectory.n),
                            friction)

    def __call__(self, time: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        qd, dqd, ddqd = self.trajectory.sample(time)
        snap = _Snapshot(*self.model.terms(q, dq))
        f = None if self.friction is None else self.friction(dq)
        u = np.empty(self.shape)
        for key, rows in self.groups.items():
            sub = _Snapshot(snap.M_[rows], snap.c_[rows], snap.g_[rows], snap.S_[rows],
                            None if f is None else f[rows])
            u[rows] = self.laws[key].compute_torque(sub, q[rows], dq[rows], qd, dqd, ddqd)
        return u


@dataclass(frozen=True)
class _History:
    """Recorded samples: times (N,), states (B, N, 2n), torques (B, N, n)."""

    t: np.ndarray
    X: np.ndarray
    U: np.ndarray


def _integrate(plant: Plant, torque: _BatchTorque, x: np.ndarray, schedule: _Schedule,
               progress: Progress | None) -> _History:
    """Fixed-step RK4 of the whole batch; a row that stops being finite becomes NaN."""
    n, dt, substeps = torque.shape[1], schedule.h, schedule.substeps

    def rhs(time: float, x: np.ndarray, held: np.ndarray | None) -> np.ndarray:
        q, dq = x[:, :n], x[:, n:]
        u = torque(time, q, dq) if held is None else held
        return np.concatenate([dq, plant.forward(q, dq, u)], axis=1)

    times, states, torques = [0.0], [x.copy()], [torque(0.0, x[:, :n], x[:, n:])]
    chunk = max(1, schedule.steps // 100)
    held: np.ndarray | None = None
    with np.errstate(all="ignore"):
        for k in range(schedule.steps):
            time = k * dt
            if schedule.sampled and k % substeps == 0:
                held = torque(time, x[:, :n], x[:, n:])
            k1 = rhs(time, x, held)
            k2 = rhs(time + dt / 2, x + dt / 2 * k1, held)
            k3 = rhs(time + dt / 2, x + dt / 2 * k2, held)
            k4 = rhs(time + dt, x + dt * k3, held)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[~np.isfinite(x).all(axis=1)] = np.nan
            if (k + 1) % schedule.record_every == 0 or k + 1 == schedule.steps:
                times.append((k + 1) * dt)
                states.append(x.copy())
                torques.append(torque((k + 1) * dt, x[:, :n], x[:, n:]))
            if progress is not None and (k + 1) % chunk == 0:
                progress.advance(1)
    return _History(np.array(times), np.stack(states, axis=1), np.stack(torques, axis=1))


def _runs(plant: Plant, cases: Sequence[TrackingCase], trajectory: JointTrajectory,
          history: _History, substeps: int) -> list[TrackingRun]:
    """One read-only :class:`TrackingRun` per case, with its summary and Lyapunov function."""
    n, t, X, U = trajectory.n, history.t, history.X, history.U
    qd, dqd, _ = trajectory.sample(t)
    M_true = plant.M(np.nan_to_num(X[..., :n]))
    runs = []
    for b, case in enumerate(cases):
        q, dq = X[b, :, :n], X[b, :, n:]
        e, de = qd - q, dqd - dq
        bad = ~np.isfinite(X[b]).all(axis=1)
        diverged_at = float(t[bad.argmax()]) if bad.any() else None
        Kp = np.array(case.law.Kp.evalf(), dtype=float)
        V = lyapunov_glb(M_true[b], e, de, Kp)
        arrays = {name: a.copy() for name, a in
                  (("t", t), ("q", q), ("dq", dq), ("e", e), ("de", de), ("u", U[b]), ("V", V))}
        for a in arrays.values():
            a.setflags(write=False)
        runs.append(TrackingRun(case.law.key, case.law.label, case.model, **arrays,
                                diverged_at=diverged_at,
                                summary={**_summary(t, e, U[b], diverged_at),
                                         "substeps": substeps}))
    return runs


def perturbation_factors(spec_value, p: int) -> np.ndarray:
    """Return relative factors ``1 + delta_i`` for ``p`` parameters.

    A scalar ``delta`` gives alternating signs ``(+delta, -delta, +delta, ...)``; a list
    gives each ``delta_i``.

    Examples
    --------
    >>> perturbation_factors(0.2, 3).tolist()
    [1.2, 0.8, 1.2]
    """
    if np.ndim(spec_value) == 0:
        delta = float(spec_value) * np.array([(-1.0) ** i for i in range(p)])
    else:
        delta = np.asarray(spec_value, dtype=float)
        if delta.shape != (p,):
            raise ValueError(f"expected {p} relative perturbations, got {delta.shape}")
    return 1.0 + delta
