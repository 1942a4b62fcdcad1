r"""IBVS on any feature with a known interaction matrix (lines, moments, ellipses).

``feature(T)`` returns the feature :math:`s` seen from the camera pose ``T`` and its
interaction matrix :math:`J`. The law is the task-priority IBVS

.. math::

    \xi = -k J^{+} e + (I - J^{+} J)\, \xi_f,\qquad e = s - s^*,

where :math:`\xi_f` is an optional desired camera twist (``follow``, camera frame) carried
out only in the null space of the feature task: with a line feature it makes the camera
travel along the line while keeping its image (line following). Angular features have a
period (``periods``: 2π for θ of a line, π for the orientation α) and their error is taken
in :math:`(-P/2, P/2]`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from armkit.errors import ModelError, SimulationDivergedError
from armkit.numeric.arrays import frozen
from armkit.vision.camera import move_camera

FeatureOfPose = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class FeatureServoRun:
    """One run, one row per sample (arrays read-only)."""

    t: np.ndarray          # (K,) [s]
    poses: np.ndarray      # (K, 4, 4)
    features: np.ndarray   # (K, m)
    error: np.ndarray      # (K, m)
    velocity: np.ndarray   # (K, 6)
    desired: np.ndarray    # (m,)
    gain: float
    converged_time: float | None
    reason: str

    @property
    def error_norm(self) -> np.ndarray:
        """‖e‖ per sample."""
        return np.linalg.norm(self.error, axis=1)

    def decay_rate(self, floor: float = 1e-6) -> float:
        """Fit ``-d log‖e‖/dt`` over the samples with ``‖e‖ > floor ‖e_0‖``."""
        e = self.error_norm
        keep = e > max(floor * e[0], 1e-300)
        if keep.sum() < 3:
            return float("nan")
        return float(-np.polyfit(self.t[keep], np.log(e[keep]), 1)[0])


def wrapped_error(s: np.ndarray, target: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """Return ``s - target`` with the periodic rows wrapped into ``(-P/2, P/2]``."""
    e = np.asarray(s, float) - np.asarray(target, float)
    P = np.asarray(periods, float)
    periodic = P > 0
    e[periodic] = -((-e[periodic] + P[periodic] / 2) % P[periodic] - P[periodic] / 2)
    return e


def simulate_feature_servo(feature: FeatureOfPose, initial_pose: ArrayLike,
                           desired_pose: ArrayLike, gain: float = 1.0, dt: float = 0.01,
                           duration: float = 5.0, follow: ArrayLike | None = None,
                           periods: Sequence[float] | None = None, tolerance: float = 1e-6
                           ) -> FeatureServoRun:
    """Run the sampled feature servo (module docstring).

    Parameters
    ----------
    feature : callable
        ``feature(T_world_camera) -> (s, J)`` with ``s`` shape (m,), ``J`` shape (m, 6).
    initial_pose, desired_pose : array-like, shape (4, 4)
    gain, dt, duration : float
        k [1/s], sampling period and simulated time [s].
    follow : array-like, shape (6,), optional
        Camera twist [m/s, rad/s] pursued in the null space of the feature task.
    periods : sequence of float, optional
        Period of each feature (0: not periodic).
    tolerance : float
        Converged once ‖e‖ is at most this (the run goes on when following).

    Raises
    ------
    SimulationDivergedError
        If the feature or its matrix stops being finite.
    armkit.errors.ModelError
        If the feature cannot be seen (raised by ``feature``).
    """
    s_star, _ = feature(np.asarray(desired_pose, dtype=float))
    m = len(s_star)
    P = np.zeros(m) if periods is None else np.asarray(periods, dtype=float)
    xi_f = np.zeros(6) if follow is None else np.asarray(follow, dtype=float)
    T = np.asarray(initial_pose, dtype=float).copy()
    rows: dict[str, list] = {k: [] for k in ("t", "T", "s", "e", "xi")}
    converged, reason = None, f"time limit {duration:g} s reached before convergence"
    for step in range(int(round(duration / dt)) + 1):
        t = step * dt
        try:
            s, J = feature(T)
        except ModelError as exc:
            reason = f"the feature was lost at t = {t:.3g} s ({exc})"
            break
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(J))):
            raise SimulationDivergedError(f"the feature is not finite at t = {t:.3g} s")
        e = wrapped_error(s, s_star, P)
        Jp = np.linalg.pinv(J, rcond=1e-9)
        xi = -gain * Jp @ e + (np.eye(6) - Jp @ J) @ xi_f
        for key, value in (("t", t), ("T", T), ("s", s), ("e", e), ("xi", xi)):
            rows[key].append(np.array(value))
        if float(np.linalg.norm(e)) <= tolerance and converged is None:
            converged, reason = t, f"converged at t = {t:.3g} s (error norm <= {tolerance:g})"
            if follow is None:
                break
        T = move_camera(T, xi, dt)
    if not rows["t"]:
        raise ModelError(reason)
    return FeatureServoRun(frozen(rows["t"]), frozen(rows["T"]), frozen(rows["s"]),
                           frozen(rows["e"]), frozen(rows["xi"]), frozen(s_star), float(gain),
                           converged, reason)


__all__ = ["FeatureOfPose", "FeatureServoRun", "simulate_feature_servo", "wrapped_error"]
