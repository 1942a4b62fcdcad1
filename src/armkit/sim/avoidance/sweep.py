"""Monte Carlo sweeps of obstacle-avoidance episodes on a local or a Dask engine.

A sweep is split into *chunks* (one controller, up to ``chunk`` episode indices); each
chunk is simulated by :func:`run_chunk` — a pure function of (scenario, controller,
episode indices), because each episode's obstacle comes from (seed, index) — and its
rows are committed to the :class:`~armkit.sim.avoidance.store.SweepStore` in one transaction by
the coordinating process only. So every engine and every chunking gives the same rows;
a killed worker only loses its unfinished chunk, which is computed again (the local
engine restarts its pool, Dask reschedules it); an interrupted run keeps every
committed chunk and ``resume`` computes only the missing episodes.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Callable, Literal

import numpy as np

from armkit.display import RichDisplay
from armkit.errors import ArmkitError
from armkit.sim.avoidance.episodes import simulate_batch
from armkit.sim.avoidance.metrics import EpisodeMetrics, aggregate
from armkit.sim.avoidance.processes import die_with_parent, kill_processes
from armkit.sim.avoidance.scenario import Scenario, sample_obstacles
from armkit.sim.avoidance.store import SweepStore, sweep_id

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
                       time.perf_counter() - start, steps)


def plan(store: SweepStore, sweep: str, scenario: Scenario, episodes: int, chunk_size: int
         ) -> list[Chunk]:
    """Return the chunks still missing from the store for episodes ``0 .. episodes - 1``."""
    chunks = []
    for controller in scenario.controllers:
        done = store.done(sweep, controller.name, episodes)
        missing = np.setdiff1d(np.arange(episodes, dtype=np.int64), done)
        for start in range(0, missing.size, chunk_size):
            part = missing[start:start + chunk_size]
            chunks.append(Chunk(controller.name, tuple(int(i) for i in part)))
    return chunks


def _store_result(store: SweepStore, sweep: str, result: ChunkResult) -> int:
    return store.write(sweep, result.chunk.controller, result.chunk.episodes,
                       (result.center, result.radius), result.metrics)


Progress = Callable[[int], None]


def _run_local(store: SweepStore, sweep: str, scenario: Scenario, chunks: list[Chunk],
               workers: int, advance: Progress, retries: int = 3) -> None:
    if workers <= 1:
        for chunk in chunks:
            _store_result(store, sweep, run_chunk(scenario, chunk))
            advance(len(chunk.episodes))
        return
    pending = list(chunks)
    failures = 0
    while pending:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                                   initializer=die_with_parent, initargs=(os.getpid(),))
        try:
            futures = {pool.submit(run_chunk, scenario, c): c for c in pending}
            while futures:
                finished, _ = wait(futures, return_when=FIRST_COMPLETED)
                for future in finished:
                    chunk = futures.pop(future)
                    _store_result(store, sweep, future.result())
                    pending.remove(chunk)
                    advance(len(chunk.episodes))
        except BrokenProcessPool:
            pool.shutdown(wait=True)
            failures += 1
            if failures > retries:
                raise SweepError(f"the worker pool broke {failures} times; "
                                 f"{len(pending)} chunks are missing (rerun with --resume)"
                                 ) from None
        except BaseException:  # Ctrl-C or an error: stop the workers now, not after a chunk
            # the pool's own processes (CPython keeps them in ``_processes``), else every
            # spawned child of this process
            own = list(getattr(pool, "_processes", None) or {}) or _child_pids()
            kill_processes(own)
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        else:
            pool.shutdown(wait=True)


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


def _run_dask(store: SweepStore, sweep: str, scenario: Scenario, chunks: list[Chunk],
              workers: int, advance: Progress, scheduler: str | None,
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
        futures = [client.submit(run_chunk, shared, c, pure=False, retries=3) for c in chunks]
        for future in as_completed(futures):
            result = future.result()
            _store_result(store, sweep, result)
            advance(len(result.chunk.episodes))
            future.release()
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
    """Outcome of :func:`run_sweep`."""

    sweep: str
    episodes: int
    computed_runs: int
    seconds: float
    summary: dict[str, dict[str, float | int]]
    store_rows: int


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
    with store.writer(sweep, episodes):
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
        chunks = plan(store, sweep, scenario, episodes, size)
        total = sum(len(c.episodes) for c in chunks)
        advance = progress(total) if progress is not None else (lambda n: None)
        start = time.perf_counter()
        if chunks:
            if engine == "local":
                _run_local(store, sweep, scenario, chunks, workers, advance)
            elif engine == "dask":
                _run_dask(store, sweep, scenario, chunks, workers, advance, scheduler,
                          processes)
            else:
                raise ValueError(f"engine must be 'local' or 'dask', got {engine!r}")
        seconds = time.perf_counter() - start
    summary = summarize(store, sweep, scenario, episodes)
    return SweepReport(sweep, episodes, total, seconds, summary, store.count(sweep))


def summarize(store: SweepStore, sweep: str, scenario: Scenario, episodes: int
              ) -> dict[str, dict[str, float | int]]:
    """Aggregate metrics per controller from the stored rows of episodes below ``episodes``."""
    data = store.load(sweep, limit=episodes, controllers=[c.name for c in scenario.controllers])
    return {name: aggregate(columns) for name, columns in data.items()}
