"""Fault injection (issue 20): SIGKILL of the sweep coordinator or of a worker, then resume.

Each run starts ``armkit sweep`` (local engine, two worker processes) in a child process,
kills the coordinator or one worker with SIGKILL once a seeded random number of rows is
committed, checks that no process of the run is left behind, resumes the sweep
in-process and checks that every (episode, controller) row is there exactly once with
the metrics of an uninterrupted run. ``make test`` runs ``ARMKIT_FAULT_RUNS`` runs
(default 2: one coordinator kill, one worker kill); ``ARMKIT_FAULT_RUNS=20`` runs the
full series. A Ctrl-C test sends SIGINT to the whole process group, as a terminal does.
"""

from __future__ import annotations

import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from obstacle_test_specs import write_small
from tests.hostile.hostile_helpers import run

from armkit.sim.avoidance import SweepStore

pytestmark = pytest.mark.slow  # child processes with worker pools

RUNS = int(os.environ.get("ARMKIT_FAULT_RUNS", "2"))
EPISODES = 8
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def spec(tmp_path_factory) -> str:
    """Write a two-controller scenario in chunks of 2 episodes (8 chunks for 8 episodes)."""
    folder = tmp_path_factory.mktemp("faults")
    return str(write_small(folder / "faults.toml", **{
        "T = 3.5": "T = 1.0", "rays = 90": "rays = 16", "chunk = 6": "chunk = 2",
        '[[controllers]]\nname = "task-priority"\nalpha = 0.5\n': "",
        '[[controllers]]\nname = "cbf-qp"\nalpha = 0.5\n': ""}))


def _rows(path: Path) -> list[tuple]:
    if not path.exists():
        return []
    connection = sqlite3.connect(path, timeout=30)
    try:
        return connection.execute("SELECT * FROM episodes ORDER BY 1, 2, 3").fetchall()
    except sqlite3.OperationalError:  # the schema is not there yet
        return []
    finally:
        connection.close()


@pytest.fixture(scope="module")
def reference(spec, tmp_path_factory) -> list[tuple]:
    """Return the rows of an uninterrupted in-process sweep."""
    store = tmp_path_factory.mktemp("reference") / "ref.sqlite"
    status, _, err = run(["sweep", spec, "--episodes", str(EPISODES), "--store", str(store),
                          "--workers", "1"])
    assert status == 0, err
    rows = _rows(store)
    assert len(rows) == 2 * EPISODES
    return rows


def _start(spec: str, store: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), ARMKIT_DEBUG="")
    return subprocess.Popen(
        [sys.executable, "-m", "armkit", "sweep", spec, "--episodes", str(EPISODES),
         "--store", str(store), "--workers", "2", "--force", "--resume"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        start_new_session=True)


def _workers(process: subprocess.Popen) -> list[psutil.Process]:
    try:
        return [c for c in psutil.Process(process.pid).children()
                if "spawn_main" in " ".join(c.cmdline())]
    except psutil.Error:
        return []


def _wait_for(store: Path, process: subprocess.Popen, rows: int, need_worker: bool) -> None:
    deadline = time.monotonic() + 240
    while process.poll() is None and time.monotonic() < deadline:
        if len(_rows(store)) >= rows and (not need_worker or _workers(process)):
            return
        time.sleep(0.05)


def _kill_once(spec: str, store: Path, seed: int) -> tuple[str, int]:
    rng = random.Random(seed)
    victim = "coordinator" if seed % 2 == 0 else "worker"
    process = _start(spec, store)
    try:
        _wait_for(store, process, rng.randrange(0, 2 * EPISODES - 2, 2), victim == "worker")
        time.sleep(rng.uniform(0.0, 0.3))
        family = []
        try:
            family = psutil.Process(process.pid).children(recursive=True)
        except psutil.Error:
            pass
        if victim == "coordinator":
            os.kill(process.pid, signal.SIGKILL)
        else:
            workers = _workers(process)
            if workers:
                rng.choice(workers).kill()
        code = process.wait(timeout=240)
        _, alive = psutil.wait_procs(family, timeout=15)
        assert not alive, f"left behind after killing the {victim}: {alive}"
        if victim == "worker":  # the coordinator rebuilds its pool and finishes
            assert code == 0, process.stderr.read() if process.stderr else ""
        return victim, code
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
        if process.stderr:
            process.stderr.close()


@pytest.mark.parametrize("seed", range(RUNS))
def test_sigkill_then_resume_gives_the_uninterrupted_rows(spec, reference, tmp_path, seed):
    store = tmp_path / "faults.sqlite"
    _kill_once(spec, store, seed)
    assert len(set(_rows(store))) == len(_rows(store))  # never a row twice
    status, _, err = run(["sweep", spec, "--episodes", str(EPISODES), "--store", str(store),
                          "--workers", "1", "--resume"])
    assert status == 0, err
    assert _rows(store) == reference  # every (episode, controller) once, identical metrics
    with SweepStore(store) as opened:
        assert opened.runs()[-1][-1] == "finished"


def test_ctrl_c_is_one_line_and_leaves_no_worker(spec, tmp_path):
    store = tmp_path / "interrupt.sqlite"
    process = _start(spec, store)
    try:
        _wait_for(store, process, 2, need_worker=True)
        family = psutil.Process(process.pid).children(recursive=True)
        os.killpg(process.pid, signal.SIGINT)  # as the terminal does: the whole group
        _, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    _, alive = psutil.wait_procs(family, timeout=15)
    assert not alive
    if process.returncode == 0:
        pytest.skip("the sweep finished before the interrupt")
    lines = [line for line in err.splitlines() if line.strip() and "━" not in line]
    assert process.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert lines == ["error: interrupted (every committed chunk is kept: rerun with "
                     "--resume)"], err
