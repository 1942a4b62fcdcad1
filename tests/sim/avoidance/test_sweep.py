"""Sweeps: SQLite store, resume, the local and Dask engines, killed runs and workers, CLI."""

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from obstacle_test_specs import write_small

from armkit.cli import main
from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.sim.avoidance import SweepStore, run_sweep
from armkit.sim.avoidance.store import COLUMNS
from armkit.spec import load_spec

pytestmark = pytest.mark.slow  # Dask clusters, worker processes and killed runs

CONTROLLERS = 4


@pytest.fixture(scope="module")
def spec_path(tmp_path_factory):
    """Write the small spec with chunks of 3 episodes."""
    return write_small(tmp_path_factory.mktemp("sweep") / "small.toml",
                       **{"chunk = 6": "chunk = 3"})


@pytest.fixture(scope="module")
def reference(spec_path, tmp_path_factory):
    """Run an uninterrupted in-process sweep of 12 episodes (the rows to compare with)."""
    scenario = read_scenario(load_spec(spec_path))
    path = tmp_path_factory.mktemp("ref") / "ref.sqlite"
    with SweepStore(path) as store:
        report = run_sweep(scenario, store, episodes=12, workers=1, chunk_size=4)
        rows = store.load(report.sweep)
    return scenario, report, rows


def assert_same_rows(a, b):
    """Assert that two loaded stores hold the same rows."""
    assert sorted(a) == sorted(b)
    for name in a:
        for column in ("episode",) + COLUMNS:
            np.testing.assert_array_equal(a[name][column], b[name][column], err_msg=column)


def test_store_holds_one_row_per_episode_and_controller(reference):
    """A sweep stores one row per episode and controller and summarises each controller."""
    scenario, report, rows = reference
    assert report.store_rows == 12 * CONTROLLERS
    assert report.computed_runs == 12 * CONTROLLERS
    for columns in rows.values():
        assert list(columns["episode"]) == list(range(12))
    assert set(report.summary) == {c.name for c in scenario.controllers}
    for values in report.summary.values():
        assert 0 <= values["success_rate"] <= 1 and values["episodes"] == 12
    # workers=1: the chunks ran in this process, whose peak is the coordinator's
    assert list(report.peak_rss_workers_mb) == [os.getpid()]
    assert 0 < report.peak_rss_workers_mb[os.getpid()] <= report.peak_rss_coordinator_mb


def test_resume_computes_only_what_is_missing(reference, tmp_path):
    """Resuming computes only the missing episodes and gives the uninterrupted rows."""
    scenario, _, rows = reference
    with SweepStore(tmp_path / "s.sqlite") as store:
        run_sweep(scenario, store, episodes=5, workers=1, chunk_size=5)
        again = run_sweep(scenario, store, episodes=12, workers=1, resume=True, chunk_size=4)
        assert again.computed_runs == 7 * CONTROLLERS
        assert again.store_rows == 12 * CONTROLLERS
        nothing = run_sweep(scenario, store, episodes=12, workers=1, resume=True)
        assert nothing.computed_runs == 0
        assert_same_rows(store.load(again.sweep), rows)


def test_dask_local_cluster_gives_the_local_results(reference, tmp_path):
    """A Dask LocalCluster stores the rows of the local engine."""
    pytest.importorskip("dask.distributed")
    scenario, _, rows = reference
    with SweepStore(tmp_path / "dask.sqlite") as store:
        report = run_sweep(scenario, store, episodes=12, engine="dask", workers=2,
                           processes=False, chunk_size=3)
        assert report.store_rows == 12 * CONTROLLERS
        assert_same_rows(store.load(report.sweep), rows)


def test_dask_existing_scheduler_by_address(reference, tmp_path):
    """A sweep on an existing Dask scheduler stores the same rows."""
    distributed = pytest.importorskip("dask.distributed")
    scenario, _, rows = reference
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        with SweepStore(tmp_path / "addr.sqlite") as store:
            report = run_sweep(scenario, store, episodes=12, engine="dask",
                               scheduler=cluster.scheduler_address, chunk_size=6)
            assert_same_rows(store.load(report.sweep), rows)


def _count(path: Path) -> int:
    try:
        with sqlite3.connect(path, timeout=30) as connection:
            return connection.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


def _sweep(spec_path, store, *extra):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "armkit", "sweep", str(spec_path),
                             "--episodes", "12", "--store", str(store), *extra],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)


def _wait_for_rows(path: Path, process, at_least: int, timeout: float = 90.0) -> int:
    start = time.monotonic()
    while time.monotonic() - start < timeout and process.poll() is None:
        count = _count(path)
        if count >= at_least:
            return count
        time.sleep(0.05)
    return _count(path)


def test_killed_run_then_resume_stores_every_episode_exactly_once(spec_path, reference,
                                                                  tmp_path):
    """A killed run keeps whole chunks; resuming stores every row exactly once."""
    scenario, _, rows = reference
    store = tmp_path / "killed.sqlite"
    process = _sweep(spec_path, store, "--workers", "1")
    try:
        before = _wait_for_rows(store, process, at_least=6)
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert 0 < before < 12 * CONTROLLERS, "the run was not interrupted mid-sweep"
    kept = _count(store)
    assert kept % 3 == 0  # whole chunks only
    assert main(["sweep", str(spec_path), "--episodes", "12", "--store", str(store),
                 "--resume", "--workers", "1"]) == 0
    with sqlite3.connect(store) as connection:
        total, distinct = connection.execute(
            "SELECT COUNT(*), COUNT(DISTINCT sweep || ':' || episode || ':' || controller) "
            "FROM episodes").fetchone()
    assert total == distinct == 12 * CONTROLLERS
    with SweepStore(store) as s:
        sweep = s.connection.execute("SELECT sweep FROM sweeps").fetchone()[0]
        assert_same_rows(s.load(sweep), rows)


def test_killed_worker_is_replaced_and_nothing_is_lost(spec_path, reference, tmp_path):
    """A killed worker's chunk is computed again; the rows are complete and the same."""
    scenario, _, rows = reference
    store = tmp_path / "worker.sqlite"
    process = _sweep(spec_path, store, "--workers", "2")
    killed = False
    try:
        _wait_for_rows(store, process, at_least=3)
        children = Path(f"/proc/{process.pid}/task/{process.pid}/children")
        for pid in children.read_text().split() if children.exists() else []:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
            if b"spawn_main" in cmdline:
                os.kill(int(pid), signal.SIGKILL)
                killed = True
                break
        process.wait(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    if not killed:
        pytest.skip("no worker process was found to kill (the sweep finished too fast)")
    assert process.returncode == 0
    with SweepStore(store) as s:
        sweep = s.connection.execute("SELECT sweep FROM sweeps").fetchone()[0]
        assert s.count(sweep) == 12 * CONTROLLERS
        assert_same_rows(s.load(sweep), rows)


def test_sweep_cli_prints_the_table(spec_path, tmp_path, capsys):
    """``armkit sweep`` prints the summary table and the peak memory, kept in the store."""
    assert main(["sweep", str(spec_path), "--episodes", "3", "--store",
                 str(tmp_path / "cli.sqlite"), "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "switching-points" in out and "success" in out and "excluded" in out
    assert "peak memory (resident): coordinator" in out and "in the coordinator" in out
    with sqlite3.connect(tmp_path / "cli.sqlite") as connection:
        coordinator, worker, workers = connection.execute(
            "SELECT peak_rss_coordinator_mb, peak_rss_worker_mb, workers FROM runs").fetchone()
    connection.close()
    assert 0 < worker <= coordinator and workers == 1


@pytest.mark.parametrize("argv, message", [
    (["sweep", "no-such-spec.toml"], "no such file"),
    (["sweep", "SPEC", "--episodes", "0"], "--episodes"),
    (["sweep", "SPEC", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler needs --engine dask"),
    (["sweep", "exam-2020-09-11/nothing"], "no such file"),
])
def test_sweep_bad_input_is_one_error_line_and_exit_2(spec_path, argv, message, capsys):
    """Bad sweep arguments give one error line and exit status 2."""
    argv = [str(spec_path) if a == "SPEC" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and message in err[0]
