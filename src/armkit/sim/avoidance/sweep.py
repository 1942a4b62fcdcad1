"""Monte Carlo sweeps of obstacle-avoidance episodes on a local or a Dask engine.

A sweep is split into *chunks* (one controller, up to ``chunk`` episode indices); each
chunk is simulated by :func:`run_chunk` — a pure function of (scenario, controller,
episode indices), because each episode's obstacle comes from (seed, index) — and its
rows are committed to the :class:`~armkit.sim.avoidance.store.SweepStore` in one transaction by
the coordinating process only. So every engine and every chunking gives the same rows;
a killed worker only loses its unfinished chunk, which is computed again (the local
engine restarts its pool, Dask reschedules it); an interrupted run keeps every
committed chunk and ``resume`` computes only the missing episodes.

Memory is bounded whatever the number of episodes: the chunks are planned lazily (the
stored episodes are read a window at a time), at most ``2 x workers`` chunks are in
flight, a chunk's rows are dropped once committed, and :func:`summarize` reads the
store in batches (:class:`~armkit.sim.avoidance.metrics.RunningAggregate`). Every chunk
reports its worker's peak resident memory; :class:`SweepReport` gives the peaks of the
coordinator and of each worker, also recorded in the store's ``runs`` table.
"""

from __future__ import annotations

import itertools
import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing import get_context
from typing import Callable, Iterator, Literal

import numpy as np

from armkit.display import RichDisplay
from armkit.errors import ArmkitError
from armkit.sim.avoidance.episodes import simulate_batch
from armkit.sim.avoidance.metrics import EpisodeMetrics, RunningAggregate
from armkit.sim.avoidance.processes import die_with_parent, kill_processes, peak_rss_mb
from armkit.sim.avoidance.scenario import Scenario, sample_obstacles
from armkit.sim.avoidance.store import BATCH_ROWS, SweepStore, sweep_id

Engine = Literal["local", "dask"]


class SweepError(ArmkitError, RuntimeError):
    """A sweep could not be completed (e.g. its workers kept dying)."""


@dataclass(frozen=True)
class Chunk:
    """One unit of work: a controller and the episode indices to simulate."""

    controller: str
    episodes: tuple[int, ...]


@dataclass(frozen=True)
class ChunkResult:
    """What :func:`run_chunk` returns (picklable)."""

    chunk: Chunk
    center: np.ndarray
    radius: np.ndarray
    metrics: EpisodeMetrics
    seconds: float
    steps: int
    pid: int = 0
    peak_rss_mb: float = 0.0


def run_chunk(scenario: Scenario, chunk: Chunk) -> ChunkResult:
    """Simulate one chunk with the batched simulator."""
    start = time.perf_counter()
    episodes = np.array(chunk.episodes, dtype=np.int64)
    obstacles = sample_obstacles(scenario, episodes)
    metrics = simulate_batch(scenario, scenario.controller(chunk.controller), episodes,
                             obstacles)
    steps = int(np.nansum(np.round(metrics.end_time / scenario.dt)) + np.isfinite(
        metrics.end_time).sum())
    return ChunkResult(chunk, obstacles.center, obstacles.radius, metrics,
                       time.perf_counter() - start, steps, os.getpid(), peak_rss_mb())


PLAN_WINDOW = 65_536
"""Episode indices whose stored rows :func:`plan` reads at a time."""


def plan(store: SweepStore, sweep: str, scenario: Scenario, episodes: int, chunk_size: int
         ) -> Iterator[Chunk]:
    """Yield the chunks still missing from the store for episodes ``0 .. episodes - 1``.

    Lazily, controller by controller: the stored episodes are read ``PLAN_WINDOW`` at
    a time, so memory does not grow with ``episodes``; the chunks are those of one pass
    over all the missing episodes (full chunks of ``chunk_size``, the last one shorter).
    """
    for controller in scenario.controllers:
        waiting = np.empty(0, dtype=np.int64)
        for low in range(0, episodes, PLAN_WINDOW):
            high = min(episodes, low + PLAN_WINDOW)
            done = store.done(sweep, controller.name, high, low)
            missing = np.setdiff1d(np.arange(low, high, dtype=np.int64), done)
            waiting = np.concatenate([waiting, missing])
            while waiting.size >= chunk_size:
                yield Chunk(controller.name, tuple(int(i) for i in waiting[:chunk_size]))
                waiting = waiting[chunk_size:]
        if waiting.size:
            yield Chunk(controller.name, tuple(int(i) for i in waiting))


Progress = Callable[[int], None]


@dataclass
class _Tally:
    """The peak resident memory [MB] each worker process reported (by process id)."""

    peaks: dict[int, float] = field(default_factory=dict)

    def note(self, result: ChunkResult) -> None:
        self.peaks[result.pid] = max(self.peaks.get(result.pid, 0.0), result.peak_rss_mb)


def _store_result(store: SweepStore, sweep: str, result: ChunkResult, tally: _Tally,
                  advance: Progress) -> None:
    store.write(sweep, result.chunk.controller, result.chunk.episodes,
                (result.center, result.radius), result.metrics)
    tally.note(result)
    advance(len(result.chunk.episodes))


def _run_local(store: SweepStore, sweep: str, scenario: Scenario, chunks: Iterator[Chunk],
               workers: int, advance: Progress, tally: _Tally, retries: int = 3) -> None:
    if workers <= 1:
        for chunk in chunks:
            _store_result(store, sweep, run_chunk(scenario, chunk), tally, advance)
        return
    retry: list[Chunk] = []  # the chunks in flight when the pool broke
    failures = 0
    while True:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                                   initializer=die_with_parent, initargs=(os.getpid(),))
        futures: dict = {}
        try:
            while True:
                while len(futures) < 2 * workers:  # bounded: never all chunks at once
                    queued = retry.pop(0) if retry else next(chunks, None)
                    if queued is None:
                        break
                    try:
                        futures[pool.submit(run_chunk, scenario, queued)] = queued
                    except BrokenProcessPool:  # a worker died: this chunk is not lost
                        retry.insert(0, queued)
                        raise
                if not futures:
                    break
                finished, _ = wait(futures, return_when=FIRST_COMPLETED)
                for future in finished:
                    result = future.result()
                    del futures[future]
                    _store_result(store, sweep, result, tally, advance)
        except BrokenProcessPool:
            pool.shutdown(wait=True)
            retry = list(futures.values()) + retry
            failures += 1
            if failures > retries:
                raise SweepError(f"the worker pool broke {failures} times; chunks are "
                                 "missing (rerun with --resume)") from None
            continue
        except BaseException:  # Ctrl-C or an error: stop the workers now, not after a chunk
            # the pool's own processes (CPython keeps them in ``_processes``), else every
            # spawned child of this process
            own = list(getattr(pool, "_processes", None) or {}) or _child_pids()
            kill_processes(own)
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        return


def _child_pids() -> list[int]:
    """Return the process ids of this process's spawned workers (not the tracker)."""
    import psutil

    try:
        children = psutil.Process().children()
    except psutil.Error:
        return []
    found = []
    for child in children:
        try:
            command = " ".join(child.cmdline())
            if "spawn_main" in command and "resource_tracker" not in command:
                found.append(child.pid)
        except psutil.Error:
            continue
    return found


def _run_dask(store: SweepStore, sweep: str, scenario: Scenario, chunks: Iterator[Chunk],
              workers: int, advance: Progress, tally: _Tally, scheduler: str | None,
              processes: bool) -> None:
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        client = Client(scheduler, timeout="20s")
    else:
        cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1,
                               processes=processes, dashboard_address=None,
                               silence_logs=50)
        client = Client(cluster)
    pids: list[int] = []
    try:
        if cluster is not None and processes:
            from armkit.sim.avoidance.dask_watch import ParentWatch

            client.register_plugin(ParentWatch(os.getpid()))
            pids = list(client.run(os.getpid).values())
        shared = client.scatter(scenario, broadcast=True)
        flight = 2 * max(1, workers, len(client.scheduler_info().get("workers", {})))
        running = as_completed()
        for chunk in itertools.islice(chunks, flight):  # bounded: never all chunks at once
            running.add(client.submit(run_chunk, shared, chunk, pure=False, retries=3))
        for future in running:
            result = future.result()
            future.release()
            _store_result(store, sweep, result, tally, advance)
            queued = next(chunks, None)
            if queued is not None:
                running.add(client.submit(run_chunk, shared, queued, pure=False, retries=3))
    except KeyboardInterrupt:  # Ctrl-C: our workers go now; closing the cluster takes seconds
        if cluster is not None and processes:
            kill_processes(pids + _child_pids())
        raise
    except BaseException:
        _close_quietly(client, cluster)
        raise
    _close_quietly(client, cluster)


def _close_quietly(client, cluster) -> None:
    import logging

    quiet = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
    levels = [logger.level for logger in quiet]
    for logger in quiet:
        logger.setLevel(logging.CRITICAL + 1)
    try:
        client.close(timeout=2)
        if cluster is not None:
            cluster.close(timeout=2)
    except Exception:  # the workers were killed: closing may complain, nothing is lost
        pass
    finally:
        for logger, level in zip(quiet, levels, strict=True):
            logger.setLevel(level)


@dataclass(frozen=True)
class SweepReport(RichDisplay):
    """Outcome of :func:`run_sweep`.

    ``peak_rss_coordinator_mb`` is the coordinating process's peak resident memory over
    its whole life (``ru_maxrss``: imports, planning, committing and the summary
    included); ``peak_rss_workers_mb`` maps each process that simulated chunks (its
    process id; the coordinator's own id when it simulated them itself) to its peak
    after its last chunk [MB].
    """

    sweep: str
    episodes: int
    computed_runs: int
    seconds: float
    summary: dict[str, dict[str, float | int]]
    store_rows: int
    peak_rss_coordinator_mb: float = 0.0
    peak_rss_workers_mb: dict[int, float] = field(default_factory=dict)


def run_sweep(scenario: Scenario, store: SweepStore, *, episodes: int, source: str = "",
              engine: Engine = "local", workers: int | None = None,
              scheduler: str | None = None, resume: bool = False, overwrite: bool = False,
              chunk_size: int | None = None, processes: bool = True,
              progress: Callable[[int], Progress] | None = None) -> SweepReport:
    """Run (or resume) a sweep of ``episodes`` episodes for every controller.

    Parameters
    ----------
    scenario : Scenario
    store : SweepStore
    episodes : int
        Episodes ``0 .. episodes - 1``.
    engine : {"local", "dask"}
    workers : int, optional
        Processes (local) or Dask workers; default: the number of CPUs.
    scheduler : str, optional
        Address of an existing Dask scheduler (engine ``dask``).
    resume : bool
        Keep the rows already stored and compute only the missing ones.
    overwrite : bool
        Delete the sweep's stored rows first. Without ``resume`` or ``overwrite`` a sweep
        that already has rows in the store is refused (:class:`SweepError`): committed
        rows are never deleted silently.
    chunk_size : int, optional
        Episodes per chunk (default: the spec's ``[sweep] chunk``, smaller if that leaves
        workers idle).
    processes : bool
        Dask LocalCluster with worker processes (``False``: threads, for tests).
    progress : callable, optional
        ``progress(total)`` returns ``advance(n)``.

    Returns
    -------
    SweepReport

    Raises
    ------
    StoreBusyError
        Another process is writing the store.
    """
    sweep = sweep_id(scenario)
    tally = _Tally()
    with store.writer(sweep, episodes) as run:
        stored = store.count(sweep)
        if stored and not (resume or overwrite):
            raise SweepError(
                f"{store.path}: already holds {stored} rows of this sweep ({sweep}, the same "
                "spec and seed): add --resume to keep them and compute only what is missing, "
                "--overwrite to delete and recompute them, or use another --store")
        store.register(sweep, scenario, source)
        if overwrite:
            store.delete(sweep)
        workers = workers or os.cpu_count() or 1
        size = chunk_size or max(1, min(scenario.chunk, -(-episodes // max(1, 2 * workers))))
        total = sum(episodes - store.count(sweep, c.name, episodes)
                    for c in scenario.controllers)
        chunks = plan(store, sweep, scenario, episodes, size)
        advance = progress(total) if progress is not None else (lambda n: None)
        start = time.perf_counter()
        if total:
            if engine == "local":
                _run_local(store, sweep, scenario, chunks, workers, advance, tally)
            elif engine == "dask":
                _run_dask(store, sweep, scenario, chunks, workers, advance, tally, scheduler,
                          processes)
            else:
                raise ValueError(f"engine must be 'local' or 'dask', got {engine!r}")
        seconds = time.perf_counter() - start
        missing = sum(episodes - store.count(sweep, c.name, episodes)
                      for c in scenario.controllers)
        if missing:  # never report a sweep complete that is not
            raise SweepError(f"{missing} episode runs are missing from the store after the "
                             "run (rerun with --resume to compute them)")
        summary = summarize(store, sweep, scenario, episodes)
        coordinator = peak_rss_mb()
        store.record_peaks(run, coordinator, max(tally.peaks.values(), default=None),
                           len(tally.peaks))
    return SweepReport(sweep, episodes, total, seconds, summary, store.count(sweep),
                       coordinator, dict(tally.peaks))


def summarize(store: SweepStore, sweep: str, scenario: Scenario, episodes: int,
              batch: int = BATCH_ROWS) -> dict[str, dict[str, float | int]]:
    """Aggregate metrics per controller from the stored rows of episodes below ``episodes``.

    The rows are read ``batch`` at a time into a
    :class:`~armkit.sim.avoidance.metrics.RunningAggregate`: memory does not grow with
    the number of rows.
    """
    out = {}
    for controller in scenario.controllers:
        running = RunningAggregate()
        for part in store.batches(sweep, controller.name, limit=episodes, size=batch):
            running.add(part)
        if running.episodes:
            out[controller.name] = running.result()
    return out
