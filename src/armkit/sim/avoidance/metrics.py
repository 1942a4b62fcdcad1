"""Metrics of episodes: per episode (:class:`EpisodeMetrics`) and aggregated (:func:`aggregate`).

The names are those of ``docs/obstacle-avoidance.md`` (Metrics). Aggregate rates are
over the simulated (not excluded) episodes. Per-episode values are combined
as follows: ``path_error_rms`` and ``path_error_max`` are means over episodes (the worst
episode is ``path_error_max_worst``); ``min_clearance`` is the smallest over all
episodes; ``switches`` is the mean per episode; ``max_dq_jump`` is the largest over all
episodes; ``completion_time`` is the mean over successful episodes.
"""

from __future__ import annotations

from typing import Mapping, NamedTuple

import numpy as np

SUCCESS, COLLISION, STUCK, TIMEOUT, EXCLUDED = 0, 1, 2, 3, 4
STATUS_NAMES = ("success", "collision", "stuck", "timeout", "excluded")

METRICS = (
    "status", "end_time", "completion_time", "path_error_rms", "path_error_max",
    "path_error_far_max", "path_error_avoid_max", "min_clearance", "switches",
    "max_dq_jump", "max_dq_jump_at_switch", "max_dq_jump_smooth", "max_dq", "avoid_time",
    "blind_near", "sensed",
)
"""Per-episode metrics (one array each in :class:`EpisodeMetrics`)."""


class EpisodeMetrics(NamedTuple):
    r"""Metrics of a set of episodes, one entry per episode.

    Attributes
    ----------
    status : int
        0 success (B reached within tolerance, no collision), 1 collision, 2 stuck (no
        progress towards B for ``stuck_window``), 3 timeout, 4 excluded (the obstacle
        intersects the start configuration; not simulated).
    end_time, completion_time : float
        When the episode ended; when B was reached (NaN unless success) [s].
    path_error_rms, path_error_max : float
        Distance of the end effector from the segment AB, RMS and max over samples [m].
    path_error_far_max : float
        Max path error over the samples before the law first left pure tracking [m].
    path_error_avoid_max : float
        Max path error over samples where the law was in its avoidance mode [m].
    min_clearance : float
        Smallest true skeleton clearance [m] (<= 0 on collision).
    switches : int
        Changes of the law's mode (see :class:`armkit.control.avoidance.Command`).
    max_dq_jump : float
        Largest :math:`\lVert \dot q_k - \dot q_{k-1} \rVert_\infty` [rad/s];
        ``_at_switch`` over samples where the mode changed, ``_smooth`` elsewhere.
    max_dq : float
        Largest commanded :math:`|\dot q_i|` [rad/s] (never above the limit).
    avoid_time : float
        Time spent in the avoidance mode [s].
    blind_near : bool
        The true obstacle came within the controller's epsilon of a link while it was
        beyond the sensor's range from the end effector.
    sensed : bool
        The sensor returned at least one point.
    """

    status: np.ndarray
    end_time: np.ndarray
    completion_time: np.ndarray
    path_error_rms: np.ndarray
    path_error_max: np.ndarray
    path_error_far_max: np.ndarray
    path_error_avoid_max: np.ndarray
    min_clearance: np.ndarray
    switches: np.ndarray
    max_dq_jump: np.ndarray
    max_dq_jump_at_switch: np.ndarray
    max_dq_jump_smooth: np.ndarray
    max_dq: np.ndarray
    avoid_time: np.ndarray
    blind_near: np.ndarray
    sensed: np.ndarray


def empty_metrics(count: int) -> dict[str, np.ndarray]:
    """Metrics of ``count`` episodes not simulated yet: status excluded, values NaN.

    Returns
    -------
    dict of str to ndarray, shape (count,)
        One array per name of :data:`METRICS` (the fields of :class:`EpisodeMetrics`).
    """
    out = {name: np.zeros(count) for name in METRICS}
    out["status"] = np.full(count, EXCLUDED, dtype=np.int64)
    out["switches"] = np.zeros(count, dtype=np.int64)
    out["blind_near"] = np.zeros(count, dtype=bool)
    out["sensed"] = np.zeros(count, dtype=bool)
    for name in ("end_time", "completion_time", "path_error_rms", "path_error_max",
                 "path_error_far_max", "path_error_avoid_max", "min_clearance",
                 "max_dq_jump", "max_dq_jump_at_switch", "max_dq_jump_smooth", "max_dq",
                 "avoid_time"):
        out[name][:] = np.nan
    return out


TABLE_COLUMNS = (
    ("success_rate", "success", "{:.1%}"),
    ("collision_rate", "collisions", "{:.1%}"),
    ("stuck_rate", "stuck", "{:.1%}"),
    ("path_error_rms", "path error RMS [m]", "{:.4f}"),
    ("path_error_max", "path error max [m]", "{:.4f}"),
    ("min_clearance", "min clearance [m]", "{:+.4f}"),
    ("switches", "switches per episode", "{:.2f}"),
    ("max_dq_jump", "max joint-velocity jump [rad/s]", "{:.3f}"),
    ("completion_time", "completion time [s]", "{:.2f}"),
)


def _finite(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return values[np.isfinite(values)]


def _mean(values: np.ndarray) -> float:
    values = _finite(values)
    return float(values.mean()) if values.size else float("nan")


def _max(values: np.ndarray) -> float:
    values = _finite(values)
    return float(values.max()) if values.size else float("nan")


def _min(values: np.ndarray) -> float:
    values = _finite(values)
    return float(values.min()) if values.size else float("nan")


def aggregate(metrics: EpisodeMetrics | Mapping[str, np.ndarray]) -> dict[str, float | int]:
    """Aggregate per-episode metrics of one controller.

    Parameters
    ----------
    metrics : EpisodeMetrics or mapping of name to ndarray, shape (E,)

    Returns
    -------
    dict
        ``success_rate, collision_rate, stuck_rate, timeout_rate, path_error_rms,
        path_error_max, path_error_max_worst, path_error_far_max, path_error_avoid_mean,
        min_clearance, min_clearance_mean, switches, max_dq_jump, max_dq_jump_at_switch,
        max_dq_jump_smooth, max_dq, avoid_time, completion_time, episodes, simulated,
        excluded, blind_near, sensed``.

    Examples
    --------
    >>> m = empty_metrics(2); m["status"][:] = [0, 4]; m["path_error_rms"][0] = 0.5
    >>> a = aggregate(m); a["success_rate"], a["excluded"], a["path_error_rms"]
    (1.0, 1, 0.5)
    """
    m = metrics._asdict() if hasattr(metrics, "_asdict") else dict(metrics)
    status = np.asarray(m["status"])
    simulated = status != EXCLUDED
    count = int(simulated.sum())

    def rate(code: int) -> float:
        return float((status[simulated] == code).mean()) if count else float("nan")

    def pick(name: str) -> np.ndarray:
        return np.asarray(m[name], dtype=float)[simulated]

    return {
        "success_rate": rate(SUCCESS),
        "collision_rate": rate(COLLISION),
        "stuck_rate": rate(STUCK),
        "timeout_rate": rate(TIMEOUT),
        "path_error_rms": _mean(pick("path_error_rms")),
        "path_error_max": _mean(pick("path_error_max")),
        "path_error_max_worst": _max(pick("path_error_max")),
        "path_error_far_max": _max(pick("path_error_far_max")),
        "path_error_avoid_mean": _mean(pick("path_error_avoid_max")),
        "min_clearance": _min(pick("min_clearance")),
        "min_clearance_mean": _mean(pick("min_clearance")),
        "switches": _mean(pick("switches")),
        "max_dq_jump": _max(pick("max_dq_jump")),
        "max_dq_jump_mean": _mean(pick("max_dq_jump")),
        "max_dq_jump_at_switch": _max(pick("max_dq_jump_at_switch")),
        "max_dq_jump_smooth": _max(pick("max_dq_jump_smooth")),
        "max_dq": _max(pick("max_dq")),
        "avoid_time": _mean(pick("avoid_time")),
        "completion_time": _mean(pick("completion_time")),
        "episodes": int(status.size),
        "simulated": count,
        "excluded": int((~simulated).sum()),
        "blind_near": int(np.asarray(m["blind_near"], dtype=bool)[simulated].sum()),
        "sensed": int(np.asarray(m["sensed"], dtype=bool)[simulated].sum()),
    }


_MEANS = (("path_error_rms", "path_error_rms"), ("path_error_max", "path_error_max"),
          ("path_error_avoid_mean", "path_error_avoid_max"),
          ("min_clearance_mean", "min_clearance"), ("switches", "switches"),
          ("max_dq_jump_mean", "max_dq_jump"), ("avoid_time", "avoid_time"),
          ("completion_time", "completion_time"))
_MAXIMA = (("path_error_max_worst", "path_error_max"),
           ("path_error_far_max", "path_error_far_max"), ("max_dq_jump", "max_dq_jump"),
           ("max_dq_jump_at_switch", "max_dq_jump_at_switch"),
           ("max_dq_jump_smooth", "max_dq_jump_smooth"), ("max_dq", "max_dq"))
_ORDER = ("success_rate", "collision_rate", "stuck_rate", "timeout_rate", "path_error_rms",
          "path_error_max", "path_error_max_worst", "path_error_far_max",
          "path_error_avoid_mean", "min_clearance", "min_clearance_mean", "switches",
          "max_dq_jump", "max_dq_jump_mean", "max_dq_jump_at_switch", "max_dq_jump_smooth",
          "max_dq", "avoid_time", "completion_time", "episodes", "simulated", "excluded",
          "blind_near", "sensed")


class RunningAggregate:
    """The aggregate of :func:`aggregate`, fed a batch of episodes at a time.

    Memory does not grow with the number of episodes: counts, sums of finite values,
    minima and maxima are kept. Each batch is summed with NumPy (pairwise) and the batch
    sums are added in order, so with one batch the result is bit for bit that of
    :func:`aggregate`; with several, a mean may differ from it in the last digits
    (relative ~1e-15, the rounding of a different summation order).

    Examples
    --------
    >>> m = empty_metrics(3); m["status"][:] = [0, 4, 1]; m["path_error_rms"][:] = [1, 9, 2]
    >>> running = RunningAggregate()
    >>> for part in (slice(0, 2), slice(2, 3)):
    ...     running.add({k: v[part] for k, v in m.items()})
    >>> r = running.result(); r["success_rate"], r["path_error_rms"], r["excluded"]
    (0.5, 1.5, 1)
    """

    def __init__(self) -> None:
        self.episodes = 0
        self.simulated = 0
        self.status = {code: 0 for code in (SUCCESS, COLLISION, STUCK, TIMEOUT)}
        self.flags = {"blind_near": 0, "sensed": 0}
        self.sums = {key: 0.0 for key, _ in _MEANS}
        self.counts = {key: 0 for key, _ in _MEANS}
        self.maxima: dict[str, float] = {}
        self.minimum: float | None = None

    def add(self, batch: EpisodeMetrics | Mapping[str, np.ndarray]) -> None:
        """Add the episodes of ``batch`` (per-episode arrays of one controller)."""
        m = batch._asdict() if hasattr(batch, "_asdict") else dict(batch)
        status = np.asarray(m["status"])
        simulated = status != EXCLUDED
        self.episodes += int(status.size)
        self.simulated += int(simulated.sum())
        for code in self.status:
            self.status[code] += int((status[simulated] == code).sum())
        for name in self.flags:
            self.flags[name] += int(np.asarray(m[name], dtype=bool)[simulated].sum())

        def pick(name: str) -> np.ndarray:
            return _finite(np.asarray(m[name], dtype=float)[simulated])

        for key, name in _MEANS:
            values = pick(name)
            if values.size:
                self.sums[key] += float(values.sum())
                self.counts[key] += int(values.size)
        for key, name in _MAXIMA:
            values = pick(name)
            if values.size:
                top = float(values.max())
                self.maxima[key] = max(self.maxima.get(key, top), top)
        values = pick("min_clearance")
        if values.size:
            low = float(values.min())
            self.minimum = low if self.minimum is None else min(self.minimum, low)

    def result(self) -> dict[str, float | int]:
        """Return the aggregate (the keys and meaning of :func:`aggregate`)."""
        nan = float("nan")
        count = self.simulated
        out: dict[str, float | int] = {}
        for key, code in (("success_rate", SUCCESS), ("collision_rate", COLLISION),
                          ("stuck_rate", STUCK), ("timeout_rate", TIMEOUT)):
            out[key] = self.status[code] / count if count else nan
        for key, _ in _MEANS:
            out[key] = self.sums[key] / self.counts[key] if self.counts[key] else nan
        for key, _ in _MAXIMA:
            out[key] = self.maxima.get(key, nan)
        out["min_clearance"] = nan if self.minimum is None else self.minimum
        out.update(episodes=self.episodes, simulated=count, excluded=self.episodes - count,
                   **self.flags)
        return {key: out[key] for key in _ORDER}


def format_table(summary: Mapping[str, Mapping[str, float]]) -> list[list[str]]:
    """Rows ``[controller, value, ...]`` for :data:`TABLE_COLUMNS` (a header row first)."""
    rows = [["controller"] + [label for _, label, _ in TABLE_COLUMNS]]
    for name, values in summary.items():
        row = [name]
        for key, _, fmt in TABLE_COLUMNS:
            value = values.get(key, float("nan"))
            row.append("-" if value is None or not np.isfinite(value) else fmt.format(value))
        rows.append(row)
    return rows
