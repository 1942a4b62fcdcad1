"""Rank avoidance laws on a Monte Carlo with confidence intervals, and name their failures.

Rates get Wilson score intervals, means a percentile bootstrap over episodes (seeded, so
a report is reproducible). The ranking sorts by success rate, then fewer collisions,
then fewer stuck episodes. :func:`failure_modes` splits the failures of each law into
collisions with an obstacle the sensor never saw near a link (``blind_near``), other
collisions, stuck episodes and timeouts, and picks a typical episode of the most common
mode (for a figure). See ``docs/obstacle-avoidance.md``.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from armkit.sim.avoidance.metrics import (
    COLLISION,
    EXCLUDED,
    STUCK,
    SUCCESS,
    TIMEOUT,
    EpisodeMetrics,
)

Z95 = 1.959963984540054
"""Two-sided 95 % standard normal quantile."""


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial rate (0, 1 when there are no trials).

    Examples
    --------
    >>> [round(v, 4) for v in wilson_interval(0, 10)]
    [0.0, 0.2775]
    """
    if trials <= 0:
        return 0.0, 1.0
    p = successes / trials
    z2 = z * z
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = z * np.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / (1 + z2 / trials)
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


def bootstrap_mean_interval(values: np.ndarray, resamples: int = 1000, seed: int = 0,
                            level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of the finite ``values``."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    means = np.empty(resamples)
    for k in range(resamples):   # row by row: bounded memory for any number of episodes
        means[k] = x[rng.integers(0, x.size, x.size)].mean()
    tail = 100 * (1 - level) / 2
    low, high = np.percentile(means, [tail, 100 - tail])
    return float(low), float(high)


RATES = (("success", SUCCESS), ("collision", COLLISION), ("stuck", STUCK))
MEANS = ("path_error_rms", "max_dq_jump")


def rank(metrics: Mapping[str, EpisodeMetrics], resamples: int = 1000) -> list[dict[str, Any]]:
    """One row per law, best first: rates with Wilson intervals, means with bootstrap ones.

    Parameters
    ----------
    metrics : mapping of str to EpisodeMetrics
        Per law, the episodes of one Monte Carlo (excluded episodes are left out).
    resamples : int
        Bootstrap resamples.

    Returns
    -------
    list of dict
        Keys ``name``, ``episodes``, ``rank`` and, for each of ``success``, ``collision``,
        ``stuck`` and ``path_error_rms``, ``max_dq_jump`` (means over episodes): the
        value and its ``[low, high]`` 95 % interval under ``<key>_ci``.
    """
    rows = []
    for name, m in metrics.items():
        status = np.asarray(m.status)
        simulated = status != EXCLUDED
        n = int(simulated.sum())
        row: dict[str, Any] = {"name": name, "episodes": n}
        for key, code in RATES:
            k = int((status[simulated] == code).sum())
            row[key] = k / n if n else float("nan")
            row[f"{key}_ci"] = list(wilson_interval(k, n))
        for key in MEANS:
            x = np.asarray(getattr(m, key), dtype=float)[simulated]
            row[key] = float(np.nanmean(x)) if n else float("nan")
            row[f"{key}_ci"] = list(bootstrap_mean_interval(x, resamples))
        rows.append(row)
    rows.sort(key=lambda r: (-r["success"], r["collision"], r["stuck"]))
    for position, row in enumerate(rows, start=1):
        row["rank"] = position
    return rows


def failure_modes(metrics: EpisodeMetrics, episodes: np.ndarray) -> dict[str, Any]:
    """Count a law's failures by mode and pick a typical episode of the most common one.

    The typical episode is the one whose end time is the median of that mode's episodes.

    Returns
    -------
    dict
        ``blind_collision``, ``seen_collision``, ``stuck``, ``timeout`` (counts), ``mode``
        (the most common, or None) and ``typical_episode`` (its index, or None).
    """
    status = np.asarray(metrics.status)
    blind = np.asarray(metrics.blind_near, dtype=bool)
    masks = {"blind_collision": (status == COLLISION) & blind,
             "seen_collision": (status == COLLISION) & ~blind,
             "stuck": status == STUCK, "timeout": status == TIMEOUT}
    out: dict[str, Any] = {k: int(v.sum()) for k, v in masks.items()}
    mode = max(masks, key=lambda k: out[k])
    if out[mode] == 0:
        return {**out, "mode": None, "typical_episode": None}
    index = np.nonzero(masks[mode])[0]
    ends = np.asarray(metrics.end_time)[index]
    typical = index[np.argsort(ends, kind="stable")[(index.size - 1) // 2]]
    return {**out, "mode": mode, "typical_episode": int(np.asarray(episodes)[typical])}


def format_ranking(rows: list[dict[str, Any]]) -> list[list[str]]:
    """Return the ranking as a table of strings (header first), intervals in brackets."""
    def rate(r: dict[str, Any], key: str) -> str:
        low, high = r[f"{key}_ci"]
        return f"{r[key]:.1%} [{low:.1%}, {high:.1%}]"

    def mean(r: dict[str, Any], key: str, digits: int) -> str:
        low, high = r[f"{key}_ci"]
        return f"{r[key]:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"

    table = [["rank", "law", "success", "collision", "stuck", "path err rms [m]",
              "mean largest dq jump [rad/s]"]]
    for r in rows:
        table.append([str(r["rank"]), r["name"], rate(r, "success"), rate(r, "collision"),
                      rate(r, "stuck"), mean(r, "path_error_rms", 4),
                      mean(r, "max_dq_jump", 3)])
    return table
