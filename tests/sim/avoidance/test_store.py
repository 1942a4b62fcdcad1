"""The sweep store read in batches: the streaming summary and the lazy plan."""

import math

import numpy as np
import pytest
from obstacle_test_specs import write_small

from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.sim.avoidance import EpisodeMetrics, SweepStore, aggregate, sweep
from armkit.sim.avoidance.metrics import METRICS, RunningAggregate
from armkit.sim.avoidance.store import SCHEMA_VERSION
from armkit.spec import load_spec

EPISODES = 300


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    """Read the small spec's scenario (nothing is simulated here)."""
    return read_scenario(load_spec(write_small(tmp_path_factory.mktemp("st") / "s.toml")))


def _metrics(rng, episodes: np.ndarray) -> EpisodeMetrics:
    """Random per-episode metrics with every status and some non-finite values."""
    n = episodes.size
    values = {name: rng.normal(0.1, 0.05, n) for name in METRICS}
    values["status"] = rng.integers(0, 5, n)
    values["switches"] = rng.integers(0, 4, n)
    values["blind_near"] = rng.random(n) < 0.2
    values["sensed"] = rng.random(n) < 0.7
    for name in ("completion_time", "path_error_avoid_max", "max_dq_jump_at_switch"):
        values[name][rng.random(n) < 0.3] = np.nan
    values["min_clearance"][rng.random(n) < 0.05] = np.inf  # stored as NULL: not finite
    return EpisodeMetrics(**values)


@pytest.fixture(scope="module")
def store(scenario, tmp_path_factory):
    """Write EPISODES synthetic rows per controller in shuffled chunks."""
    rng = np.random.default_rng(7)
    path = tmp_path_factory.mktemp("store") / "rows.sqlite"
    with SweepStore(path) as s:
        sweep_id = sweep.sweep_id(scenario)
        for controller in scenario.controllers[:2]:
            for part in np.array_split(rng.permutation(EPISODES), 9):
                s.write(sweep_id, controller.name, part.tolist(),
                        (rng.random((part.size, 2)), rng.random(part.size)),
                        _metrics(rng, part))
    return path, sweep_id


def _same(a: dict, b: dict, rel: float = 0.0) -> None:
    assert list(a) == list(b)
    for key in a:
        if isinstance(a[key], float) and math.isnan(a[key]):
            assert math.isnan(b[key]), key
        else:
            assert a[key] == pytest.approx(b[key], rel=rel, abs=0.0), key


def test_streaming_summary_equals_the_in_memory_one(scenario, store):
    """One batch gives aggregate(load()) bit for bit; small batches agree to rounding."""
    path, sweep_id = store
    with SweepStore(path) as s:
        loaded = s.load(sweep_id, limit=250)
        whole = sweep.summarize(s, sweep_id, scenario, 250)
        batched = sweep.summarize(s, sweep_id, scenario, 250, batch=7)
    assert list(whole) == [c.name for c in scenario.controllers[:2]]  # no rows, no entry
    for name, columns in loaded.items():
        _same(whole[name], aggregate(columns))
        _same(batched[name], aggregate(columns), rel=1e-12)
        assert whole[name]["episodes"] == 250 and whole[name]["excluded"] > 0


def test_the_summary_reads_fixed_size_batches(scenario, store, monkeypatch):
    """The summary never asks the store for more than ``batch`` rows at a time."""
    path, sweep_id = store
    sizes = []
    add = RunningAggregate.add

    def spy(self, part):
        sizes.append(len(part["status"]))
        add(self, part)

    monkeypatch.setattr(RunningAggregate, "add", spy)
    with SweepStore(path) as s:
        sweep.summarize(s, sweep_id, scenario, EPISODES, batch=32)
    assert max(sizes) == 32 and sum(sizes) == 2 * EPISODES
    assert len(sizes) == 2 * math.ceil(EPISODES / 32)


def test_the_lazy_plan_gives_the_chunks_of_one_pass(scenario, store, monkeypatch, tmp_path):
    """Reading the stored episodes by windows gives the chunks of a one-pass plan."""
    path, sweep_id = store
    copy = tmp_path / "copy.sqlite"
    with SweepStore(path) as s:
        s.connection.execute(f"VACUUM INTO '{copy}'")
    with SweepStore(copy) as s:
        s.connection.execute("DELETE FROM episodes WHERE episode % 7 = 3 OR episode > 280")
        for window in (10_000, 5, 64):
            monkeypatch.setattr(sweep, "PLAN_WINDOW", window)
            chunks = list(sweep.plan(s, sweep_id, scenario, 320, 11))
            for controller in scenario.controllers:
                done = set(s.done(sweep_id, controller.name, 320).tolist())
                missing = [e for e in range(320) if e not in done]
                mine = [c.episodes for c in chunks if c.controller == controller.name]
                expected = [tuple(missing[i:i + 11]) for i in range(0, len(missing), 11)]
                assert mine == expected, (controller.name, window)


def test_a_schema_2_store_gets_the_columns_of_the_peaks(tmp_path):
    """Opening a store of schema 2 adds the peak-memory columns to ``runs``, rows kept."""
    path = tmp_path / "v2.sqlite"
    with SweepStore(path) as s:
        s.connection.execute("INSERT INTO runs (sweep, status) VALUES ('x', 'finished')")
        for column in ("peak_rss_coordinator_mb", "peak_rss_worker_mb", "workers"):
            s.connection.execute(f"ALTER TABLE runs DROP COLUMN {column}")
        s.connection.execute("PRAGMA user_version = 2")
    with SweepStore(path) as s:
        assert s.connection.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        s.record_peaks(1, 200.0, 180.0, 2)
        assert s.connection.execute(
            "SELECT sweep, status, peak_rss_coordinator_mb, peak_rss_worker_mb, workers "
            "FROM runs").fetchall() == [("x", "finished", 200.0, 180.0, 2)]
