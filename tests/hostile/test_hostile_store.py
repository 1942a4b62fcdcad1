"""Hostile sweep stores (issue 20): committed rows are never lost, foreign files untouched.

Every case runs ``armkit sweep`` in-process on a tiny scenario (one worker, a few episodes)
and checks exit 0 or 2, one error line, and every committed row still there row for row
(foreign files byte for byte, their journal mode unchanged).
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest
from obstacle_test_specs import write_small
from tests.hostile.hostile_helpers import run

from armkit.sim.avoidance import StoreBusyError, SweepStore
from armkit.sim.avoidance.store import APPLICATION_ID, SCHEMA_VERSION

pytestmark = pytest.mark.slow  # a few in-process sweeps (the first compiles the kernels)


@pytest.fixture(scope="module")
def spec(tmp_path_factory) -> str:
    """Write a two-controller scenario with short episodes (a few seconds a sweep)."""
    folder = tmp_path_factory.mktemp("store")
    path = write_small(folder / "tiny.toml", **{
        "T = 3.5": "T = 1.0", "rays = 90": "rays = 16",
        '[[controllers]]\nname = "task-priority"\nalpha = 0.5\n': "",
        '[[controllers]]\nname = "cbf-qp"\nalpha = 0.5\n': ""})
    return str(path)


def _rows(path: Path) -> list[tuple]:
    with sqlite3.connect(path) as connection:
        return connection.execute("SELECT * FROM episodes ORDER BY 1, 2, 3").fetchall()


def _sweep(spec, store, *extra) -> tuple[int, str]:
    status, _, err = run(["sweep", spec, "--store", str(store), "--workers", "1", *extra])
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert status in (0, 2) and len(errors) == (status == 2), err
    return status, (errors[0] if errors else "")


@pytest.fixture(scope="module")
def finished(spec, tmp_path_factory) -> tuple[Path, list[tuple]]:
    """Return a store holding a finished 6-episode sweep, and its rows."""
    store = tmp_path_factory.mktemp("finished") / "s.sqlite"
    assert _sweep(spec, store, "--episodes", "6")[0] == 0
    return store, _rows(store)


def _copy(finished, tmp_path) -> Path:
    store = tmp_path / "s.sqlite"
    store.write_bytes(finished[0].read_bytes())
    return store


def test_a_rerun_with_fewer_episodes_is_refused_and_keeps_every_row(spec, finished, tmp_path):
    store = _copy(finished, tmp_path)
    status, line = _sweep(spec, store, "--episodes", "3")
    assert status == 2 and "already holds 12 rows" in line and "--resume" in line
    assert _rows(store) == finished[1]


def test_resume_with_fewer_episodes_keeps_every_row(spec, finished, tmp_path):
    store = _copy(finished, tmp_path)
    assert _sweep(spec, store, "--episodes", "3", "--resume")[0] == 0
    assert _rows(store) == finished[1]


def test_overwrite_recomputes_the_same_rows(spec, finished, tmp_path):
    store = _copy(finished, tmp_path)
    assert _sweep(spec, store, "--episodes", "6", "--overwrite")[0] == 0
    assert _rows(store) == finished[1]
    with SweepStore(store) as opened:
        assert [r[-1] for r in opened.runs()] == ["finished", "finished"]


def test_resume_and_overwrite_exclude_each_other(spec, finished, tmp_path):
    store = _copy(finished, tmp_path)
    status, line = _sweep(spec, store, "--resume", "--overwrite")
    assert status == 2 and "exclude each other" in line
    assert _rows(store) == finished[1]


def test_a_second_writer_is_refused(spec, finished, tmp_path):
    store = _copy(finished, tmp_path)
    with SweepStore(store) as first, first.writer("other", 10):
        status, line = _sweep(spec, store, "--episodes", "50", "--resume")
        assert status == 2 and "another armkit sweep is writing" in line and "pid" in line
        with SweepStore(store) as second, pytest.raises(StoreBusyError):
            with second.writer("x", 1):
                pass  # pragma: no cover - refused
    assert _rows(store) == finished[1]


def test_a_killed_writer_leaves_no_stale_lock(spec, finished, tmp_path):
    """The flock dies with its process: a run after an interrupted one is not refused."""
    store = _copy(finished, tmp_path)
    with SweepStore(store) as first:
        with pytest.raises(KeyboardInterrupt), first.writer("x", 1):
            raise KeyboardInterrupt
        assert first.runs()[-1][-1] == "interrupted"
    assert _sweep(spec, store, "--episodes", "6", "--resume")[0] == 0


def _foreign(path: Path, journal: str = "delete") -> bytes:
    with sqlite3.connect(path) as connection:
        connection.execute(f"PRAGMA journal_mode={journal}")
        connection.execute("CREATE TABLE notes (id INTEGER PRIMARY KEY, text TEXT)")
        connection.execute("INSERT INTO notes (text) VALUES ('my data')")
    connection.close()
    return path.read_bytes()


@pytest.mark.parametrize("kind", ["sqlite", "sqlite-with-episodes", "text", "newer", "folder"])
def test_foreign_stores_are_refused_untouched(spec, tmp_path, kind):
    store = tmp_path / "other.db"
    if kind == "sqlite":
        before, needle = _foreign(store), "another program's SQLite database"
    elif kind == "sqlite-with-episodes":
        before = _foreign(store)
        with sqlite3.connect(store) as connection:
            connection.execute("CREATE TABLE episodes (x)")
        connection.close()
        before, needle = store.read_bytes(), "tables: episodes, notes"
    elif kind == "text":
        store.write_text("name,value\nmine,1\n", encoding="utf-8")
        before, needle = store.read_bytes(), "is not an SQLite database"
    elif kind == "newer":
        with sqlite3.connect(store) as connection:
            connection.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            connection.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
        connection.close()
        before, needle = store.read_bytes(), "newer armkit"
    else:
        store.mkdir()
        before, needle = b"", "is a folder"
    status, line = _sweep(spec, store, "--episodes", "2")
    assert status == 2 and needle in line and str(store) in line
    if kind != "folder":
        assert store.read_bytes() == before
        assert not Path(f"{store}-wal").exists()
    if kind.startswith("sqlite"):
        with sqlite3.connect(store) as connection:
            assert connection.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
        connection.close()


def test_an_armkit_0_2_store_is_adopted_and_versioned(spec, finished, tmp_path):
    """A store from before the schema version (no application_id) keeps its rows."""
    store = _copy(finished, tmp_path)
    with sqlite3.connect(store) as connection:
        connection.execute("DROP TABLE runs")
        connection.execute("PRAGMA application_id = 0")
        connection.execute("PRAGMA user_version = 0")
    connection.close()
    assert _sweep(spec, store, "--episodes", "6", "--resume")[0] == 0
    assert _rows(store) == finished[1]
    with sqlite3.connect(store) as connection:
        assert connection.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        assert connection.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    connection.close()


@pytest.mark.parametrize("workers, needle", [("256", "more than the"), ("0", "at least 1"),
                                             ("100000", "more than the")])
def test_workers_beyond_the_cpus_are_refused(spec, tmp_path, workers, needle):
    status, _, err = run(["sweep", spec, "--store", str(tmp_path / "w.sqlite"),
                          "--workers", workers])
    assert status == 2 and needle in err and len(err.splitlines()) == 1
    assert not (tmp_path / "w.sqlite").exists()
