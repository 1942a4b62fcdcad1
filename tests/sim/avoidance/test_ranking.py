"""Ranking of avoidance laws: Wilson and bootstrap intervals, failure modes."""

import numpy as np

from armkit.sim.avoidance import empty_metrics
from armkit.sim.avoidance.metrics import COLLISION, EXCLUDED, STUCK, SUCCESS, EpisodeMetrics
from armkit.sim.avoidance.ranking import (
    bootstrap_mean_interval,
    failure_modes,
    rank,
    wilson_interval,
)


def test_wilson_interval_matches_the_closed_form_and_covers():
    """Wilson's interval for 92 of 100 (statsmodels' proportion_confint: 0.8500, 0.9589)."""
    low, high = wilson_interval(92, 100)
    assert np.isclose(low, 0.8500, atol=1e-4) and np.isclose(high, 0.9589, atol=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    # coverage of the 95 % interval on simulated binomials stays near 95 %
    rng = np.random.default_rng(0)
    k = rng.binomial(200, 0.03, 2000)
    covered = [lo <= 0.03 <= hi for lo, hi in (wilson_interval(int(x), 200) for x in k)]
    assert 0.92 < np.mean(covered) < 0.99


def test_bootstrap_interval_of_the_mean_shrinks_like_one_over_root_n():
    """Bootstrap widths on normal samples: about 2 * 1.96 / sqrt(n) for unit variance."""
    rng = np.random.default_rng(1)
    for n in (100, 400):
        low, high = bootstrap_mean_interval(rng.standard_normal(n), resamples=400)
        assert 0.7 < (high - low) / (2 * 1.96 / np.sqrt(n)) < 1.3


def metrics(status, blind=None, end=None):
    """EpisodeMetrics with the given statuses (other fields simple)."""
    out = empty_metrics(len(status))
    out["status"][:] = status
    out["blind_near"][:] = blind if blind is not None else False
    out["end_time"][:] = end if end is not None else np.arange(len(status))
    out["path_error_rms"][:] = 0.01
    out["max_dq_jump"][:] = 0.1
    return EpisodeMetrics(**out)


def test_rank_sorts_by_success_then_collisions_and_leaves_out_excluded():
    """The better law ranks first; excluded episodes are not counted."""
    a = metrics([SUCCESS] * 9 + [COLLISION] + [EXCLUDED])
    b = metrics([SUCCESS] * 9 + [STUCK] + [EXCLUDED])
    c = metrics([SUCCESS] * 5 + [STUCK] * 5)
    rows = rank({"a": a, "b": b, "c": c}, resamples=50)
    assert [r["name"] for r in rows] == ["b", "a", "c"]
    assert rows[0]["episodes"] == 10 and rows[0]["success"] == 0.9


def test_failure_modes_count_and_pick_the_median_episode():
    """Blind and seen collisions are separated; the typical episode has the median end."""
    m = metrics([COLLISION, COLLISION, COLLISION, STUCK, SUCCESS],
                blind=[True, False, False, False, False], end=[1.0, 5.0, 2.0, 3.0, 4.0])
    modes = failure_modes(m, np.arange(10, 15))
    assert (modes["blind_collision"], modes["seen_collision"], modes["stuck"]) == (1, 2, 1)
    assert modes["mode"] == "seen_collision"
    assert modes["typical_episode"] == 12        # ends 2.0 and 5.0: the lower median
    assert failure_modes(metrics([SUCCESS]), np.arange(1))["mode"] is None
