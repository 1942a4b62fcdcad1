"""The SQLite results store of sweeps: one row per (sweep, episode, controller).

The primary key makes a row unique; rows are written a chunk at a time inside one
transaction with ``INSERT OR IGNORE``, so an interrupted run leaves only whole chunks
and re-running a chunk can never duplicate a row. A sweep is identified by a hash of
its scenario (robot, task, obstacle distribution, sensor, controllers, simulation
settings and seed): the same spec and seed resume into the same rows, and a changed
spec starts a new sweep in the same file.

Safety
------
- The file is armkit's when its ``PRAGMA application_id`` is :data:`APPLICATION_ID`
  (or it is empty, or an armkit store from before the id: exactly the tables ``sweeps``
  and ``episodes``). Any other SQLite file, and any file that is not SQLite, is refused
  *before anything is written to it* (no table added, journal mode unchanged).
- The schema is versioned by ``PRAGMA user_version`` (:data:`SCHEMA_VERSION`); a store
  written by a newer armkit is refused.
- One writer at a time: :meth:`SweepStore.writer` holds an exclusive ``flock`` on
  ``FILE.lock`` for the whole run (released by the kernel when the process dies, even by
  SIGKILL) and records the run in the ``runs`` table; a second writer is refused with
  the first one's process id.
- Each run's peak resident memory (coordinator, largest worker, number of workers) is
  recorded in ``runs`` (schema 3; a schema-2 store gets the columns when opened).
- The summary reads rows :data:`BATCH_ROWS` at a time (:meth:`SweepStore.batches`), so
  a store of millions of rows is aggregated in bounded memory.
- Committed rows are never deleted, except by :meth:`SweepStore.delete` under the writer
  lock (``armkit sweep --overwrite``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import socket
import sqlite3
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator, Sequence

import numpy as np

from armkit.errors import ArmkitError
from armkit.sim.avoidance.metrics import METRICS, EpisodeMetrics
from armkit.sim.avoidance.scenario import ObstacleSpace, Scenario

COLUMNS = ("cx", "cy", "radius") + METRICS
_INTEGER = {"status", "switches", "blind_near", "sensed"}
APPLICATION_ID = 0x41524B53  # "ARKS": armkit sweep store
SCHEMA_VERSION = 3  # 1: sweeps + episodes (armkit 0.2, no id); 2: + runs, ids; 3: + peaks
_RUN_PEAKS = ("peak_rss_coordinator_mb", "peak_rss_worker_mb", "workers")
BATCH_ROWS = 8192
"""Rows read at a time by :meth:`SweepStore.batches` (a few MB of Python objects)."""
_SQLITE_MAGIC = b"SQLite format 3\x00"


class StoreError(ArmkitError, OSError):
    """The store file cannot be opened or is not an armkit sweep store."""


class StoreBusyError(StoreError):
    """Another process is writing the store."""


def sweep_id(scenario: Scenario) -> str:
    """Return a stable id of the sweep: SHA-256 of the scenario without its episode counts."""
    config = dataclasses.asdict(scenario)
    # q0 fixes the start: the rule that produced it (``start``) is for the report only
    for key in ("episodes", "chunk", "quick_episodes", "solve_episodes", "start"):
        config.pop(key, None)
    # the obstacle keys added after 0.2 enter the hash only when used, so a 0.2 sweep keeps
    # its id (and its rows)
    space = config["obstacles"]
    for field in dataclasses.fields(ObstacleSpace):
        if field.name in space and field.default is not dataclasses.MISSING:
            if space[field.name] == field.default:
                space.pop(field.name)
    text = json.dumps(config, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _schema_sql() -> str:
    columns = ", ".join(f"{c} {'INTEGER' if c in _INTEGER else 'REAL'}" for c in COLUMNS)
    return f"""
        CREATE TABLE IF NOT EXISTS sweeps (
            sweep TEXT PRIMARY KEY, source TEXT, seed INTEGER, created TEXT,
            config TEXT);
        CREATE TABLE IF NOT EXISTS episodes (
            sweep TEXT NOT NULL, episode INTEGER NOT NULL, controller TEXT NOT NULL,
            {columns},
            PRIMARY KEY (sweep, episode, controller)) WITHOUT ROWID;
        CREATE TABLE IF NOT EXISTS runs (
            run INTEGER PRIMARY KEY, sweep TEXT, pid INTEGER, host TEXT, started TEXT,
            finished TEXT, episodes INTEGER, status TEXT,
            peak_rss_coordinator_mb REAL, peak_rss_worker_mb REAL, workers INTEGER);
        PRAGMA application_id = {APPLICATION_ID};
        PRAGMA user_version = {SCHEMA_VERSION};
    """


def _foreign_reason(path: Path) -> str | None:
    """Return why the existing file ``path`` is not an armkit store, or None; read only."""
    with open(path, "rb") as handle:
        magic = handle.read(len(_SQLITE_MAGIC))
    if not magic:
        return None  # an empty file: a new store
    if magic != _SQLITE_MAGIC:
        return "is not an SQLite database"
    connection = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=10.0)
    try:
        app_id = connection.execute("PRAGMA application_id").fetchone()[0]
        version = connection.execute("PRAGMA user_version").fetchone()[0]
        tables = sorted(r[0] for r in connection.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'"))
    finally:
        connection.close()
    if app_id == APPLICATION_ID:
        if version > SCHEMA_VERSION:
            return (f"was written by a newer armkit (store schema {version}, this armkit "
                    f"reads up to {SCHEMA_VERSION})")
        return None
    if app_id == 0 and version == 0 and tables in ([], ["episodes", "sweeps"]):
        return None  # empty, or an armkit 0.2 store
    shown = ", ".join(tables[:5]) + (", ..." if len(tables) > 5 else "") or "none"
    return (f"is another program's SQLite database (application_id {app_id}, tables: "
            f"{shown})")


class SweepStore:
    """An open store file.

    Parameters
    ----------
    path : str or Path
        The SQLite file (created if missing).
    timeout : float
        Seconds to wait for SQLite's lock of one transaction held by another process.

    Raises
    ------
    StoreError
        The file is not an armkit store (nothing is written to it), or cannot be opened.
    """

    def __init__(self, path: str | Path, timeout: float = 60.0):
        self.path = Path(path)
        self._lock: int | None = None
        try:
            if self.path.is_dir():
                raise StoreError(f"{self.path}: is a folder (expected a sweep store file)")
            reason = _foreign_reason(self.path) if self.path.exists() else None
            if reason:
                raise StoreError(f"{self.path}: {reason}: refusing to use it as a sweep "
                                 "store (choose another --store)")
            self.connection = sqlite3.connect(str(self.path), timeout=timeout,
                                              isolation_level=None)
        except (sqlite3.DatabaseError, OSError) as exc:
            if isinstance(exc, StoreError):
                raise
            raise StoreError(f"{self.path}: cannot use as a sweep store ({exc})") from None
        try:
            self.connection.execute("PRAGMA journal_mode=WAL")
            self.connection.execute("PRAGMA synchronous=FULL")
            self.connection.executescript("BEGIN IMMEDIATE;" + _schema_sql() + "COMMIT;")
            self._migrate()
        except sqlite3.DatabaseError as exc:
            self.connection.close()
            raise StoreError(f"{self.path}: cannot use as a sweep store ({exc})") from None

    def _migrate(self) -> None:
        """Add the columns of schema 3 to the ``runs`` table of a schema-2 store."""
        have = {row[1] for row in self.connection.execute("PRAGMA table_info(runs)")}
        missing = [c for c in _RUN_PEAKS if c not in have]
        if missing:
            with self.connection:
                self.connection.execute("BEGIN IMMEDIATE")
                for column in missing:
                    kind = "INTEGER" if column == "workers" else "REAL"
                    self.connection.execute(f"ALTER TABLE runs ADD COLUMN {column} {kind}")

    def close(self) -> None:
        """Close the connection (and release the writer lock if held)."""
        self._release()
        self.connection.close()

    def __enter__(self) -> "SweepStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the writer lock ---------------------------------------------------------------------
    @property
    def lock_path(self) -> Path:
        """The lock file beside the store."""
        return self.path.with_name(self.path.name + ".lock")

    def _release(self) -> None:
        if self._lock is not None:
            os.close(self._lock)  # closing the descriptor drops the flock
            self._lock = None

    @contextmanager
    def writer(self, sweep: str, episodes: int) -> Iterator[int]:
        """Hold the store's writer lock for a run of ``sweep``; yield the run's id.

        Raises
        ------
        StoreBusyError
            Another process holds the lock (the message names its process id).
        """
        import fcntl

        descriptor = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(descriptor, 200, 0).decode("utf-8", "replace").strip()
            os.close(descriptor)
            raise StoreBusyError(
                f"{self.path}: another armkit sweep is writing this store "
                f"({holder or 'process unknown'}); wait for it to finish or use another "
                "--store") from None
        os.ftruncate(descriptor, 0)
        os.pwrite(descriptor, f"pid {os.getpid()} on {socket.gethostname()}".encode(), 0)
        self._lock = descriptor
        with self.connection:
            self.connection.execute("BEGIN IMMEDIATE")
            self.connection.execute(  # runs left 'running' by a killed process
                "UPDATE runs SET status = 'interrupted' WHERE status = 'running'")
            run = self.connection.execute(
                "INSERT INTO runs (sweep, pid, host, started, episodes, status) "
                "VALUES (?, ?, ?, datetime('now'), ?, 'running')",
                (sweep, os.getpid(), socket.gethostname(), episodes)).lastrowid
        status = "interrupted"
        try:
            yield int(run or 0)
            status = "finished"
        finally:
            try:
                with self.connection:
                    self.connection.execute("BEGIN IMMEDIATE")
                    self.connection.execute(
                        "UPDATE runs SET status = ?, finished = datetime('now') WHERE run = ?",
                        (status, run))
            finally:
                self._release()

    # -- sweeps ------------------------------------------------------------------------------
    def register(self, sweep: str, scenario: Scenario, source: str) -> None:
        """Record the sweep's configuration (once)."""
        config = json.dumps(dataclasses.asdict(scenario), sort_keys=True, default=str)
        with self.connection:
            self.connection.execute("BEGIN IMMEDIATE")
            self.connection.execute(
                "INSERT OR IGNORE INTO sweeps VALUES (?, ?, ?, datetime('now'), ?)",
                (sweep, source, scenario.seed, config))

    def delete(self, sweep: str) -> int:
        """Delete every episode row of ``sweep`` (only under :meth:`writer`); return how many.

        Raises
        ------
        StoreError
            The writer lock is not held.
        """
        if self._lock is None:
            raise StoreError(f"{self.path}: rows may be deleted only by the store's writer")
        with self.connection:
            self.connection.execute("BEGIN IMMEDIATE")
            cursor = self.connection.execute("DELETE FROM episodes WHERE sweep = ?", (sweep,))
        return cursor.rowcount

    def record_peaks(self, run: int, coordinator_mb: float, worker_mb: float | None,
                     workers: int) -> None:
        """Record the peak resident memory of a run's coordinator and largest worker [MB]."""
        with self.connection:
            self.connection.execute("BEGIN IMMEDIATE")
            self.connection.execute(
                "UPDATE runs SET peak_rss_coordinator_mb = ?, peak_rss_worker_mb = ?, "
                "workers = ? WHERE run = ?", (coordinator_mb, worker_mb, workers, run))

    def runs(self) -> list[tuple]:
        """Return the recorded runs: (run, sweep, pid, started, finished, episodes, status)."""
        return self.connection.execute(
            "SELECT run, sweep, pid, started, finished, episodes, status FROM runs "
            "ORDER BY run").fetchall()

    # -- rows --------------------------------------------------------------------------------
    def done(self, sweep: str, controller: str, limit: int, low: int = 0) -> np.ndarray:
        """Episode indices in ``low .. limit - 1`` already stored for ``controller``."""
        rows = self.connection.execute(
            "SELECT episode FROM episodes WHERE sweep = ? AND controller = ? "
            "AND episode >= ? AND episode < ? ORDER BY episode",
            (sweep, controller, low, limit)).fetchall()
        return np.array([r[0] for r in rows], dtype=np.int64)

    def count(self, sweep: str, controller: str | None = None, limit: int | None = None
              ) -> int:
        """Return the number of rows of ``sweep`` (of one controller, below an episode)."""
        query = "SELECT COUNT(*) FROM episodes WHERE sweep = ?"
        params: list[str | int] = [sweep]
        if controller is not None:
            query += " AND controller = ?"
            params.append(controller)
        if limit is not None:
            query += " AND episode < ?"
            params.append(limit)
        return self.connection.execute(query, params).fetchone()[0]

    def batches(self, sweep: str, controller: str, limit: int | None = None,
                size: int = BATCH_ROWS) -> Iterator[dict[str, np.ndarray]]:
        """Yield ``controller``'s stored metrics by episode, ``size`` rows at a time.

        Each batch maps every name of :data:`METRICS` to a float array (NULL, i.e. a
        non-finite value, as NaN; the integer and flag columns as 0/1 floats): memory
        is bounded by ``size`` whatever the number of rows.
        """
        query = ("SELECT " + ", ".join(METRICS) + " FROM episodes WHERE sweep = ? AND "
                 "controller = ?")
        params: list = [sweep, controller]
        if limit is not None:
            query += " AND episode < ?"
            params.append(limit)
        cursor = self.connection.execute(query + " ORDER BY episode", params)
        try:
            while rows := cursor.fetchmany(max(1, size)):
                table = np.array(rows, dtype=float).reshape(len(rows), len(METRICS))
                yield {name: table[:, k] for k, name in enumerate(METRICS)}
        finally:
            cursor.close()

    def write(self, sweep: str, controller: str, episodes: Sequence[int],
              obstacles: tuple[np.ndarray, np.ndarray], metrics: EpisodeMetrics) -> int:
        """Write one chunk atomically; rows already present are left as they are.

        Returns
        -------
        int
            Rows inserted.
        """
        center, radius = obstacles
        values = [np.asarray(center)[:, 0], np.asarray(center)[:, 1], np.asarray(radius)]
        values += [np.asarray(getattr(metrics, name)) for name in METRICS]
        rows = []
        for i, episode in enumerate(episodes):
            row: list = [sweep, int(episode), controller]
            for name, column in zip(COLUMNS, values, strict=True):
                v = column[i]
                row.append(int(v) if name in _INTEGER else
                           (float(v) if np.isfinite(v) else None))
            rows.append(row)
        marks = ", ".join("?" * (3 + len(COLUMNS)))
        with self.connection:
            self.connection.execute("BEGIN IMMEDIATE")
            before = self.connection.total_changes
            self.connection.executemany(f"INSERT OR IGNORE INTO episodes VALUES ({marks})", rows)
            inserted = self.connection.total_changes - before
        return inserted

    def load(self, sweep: str, limit: int | None = None,
             controllers: Iterable[str] | None = None) -> dict[str, dict[str, np.ndarray]]:
        """Per controller, the stored columns ordered by episode (``episode`` included)."""
        query = "SELECT controller, episode, " + ", ".join(COLUMNS) + \
            " FROM episodes WHERE sweep = ?"
        params: list = [sweep]
        if limit is not None:
            query += " AND episode < ?"
            params.append(limit)
        query += " ORDER BY controller, episode"
        out: dict[str, dict[str, list]] = {}
        for row in self.connection.execute(query, params):
            table = out.setdefault(row[0], {name: [] for name in ("episode",) + COLUMNS})
            table["episode"].append(row[1])
            for name, value in zip(COLUMNS, row[2:], strict=True):
                table[name].append(np.nan if value is None else value)
        wanted = list(controllers) if controllers is not None else list(out)
        result = {}
        for name in wanted:
            if name not in out:
                continue
            result[name] = {k: np.array(v, dtype=np.int64 if k in _INTEGER | {"episode"}
                                        else float) for k, v in out[name].items()}
            for k in ("blind_near", "sensed"):
                result[name][k] = result[name][k].astype(bool)
        return result
