"""Worker processes that die with their coordinator and leave Ctrl-C to it.

A sweep's workers (the local engine's process pool, a Dask ``LocalCluster``'s worker
processes) call :func:`die_with_parent` when they start:

- Ctrl-C (SIGINT) is ignored in the worker: the terminal sends it to the whole process
  group, and only the coordinator should answer it (one line, no worker tracebacks); the
  coordinator then kills its workers (:func:`kill_processes`).
- On Linux the kernel sends the worker SIGKILL when its parent dies
  (``prctl(PR_SET_PDEATHSIG)`` through ctypes), and on every platform a daemon thread
  polls the parent's process id and exits when it changes (the worker was re-parented):
  a coordinator killed by SIGKILL leaves no worker behind.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
from typing import Iterable

PR_SET_PDEATHSIG = 1
_WATCHING: list[int] = []  # the parent watched by this process's thread (at most one)


def _set_parent_death_signal() -> None:
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # no libc prctl: the polling thread remains
        pass


def _watch(parent: int, interval: float) -> None:
    while True:
        if os.getppid() != parent:
            os._exit(1)
        time.sleep(interval)


def die_with_parent(parent: int, interval: float = 0.25) -> None:
    """Make the calling worker process exit when process ``parent`` dies; ignore SIGINT.

    Parameters
    ----------
    parent : int
        The coordinator's process id (the worker's parent at start).
    interval : float
        Seconds between two checks of the parent by the watching thread.
    """
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread (a Dask worker's plugin): keep the default
        pass
    _set_parent_death_signal()
    if os.getppid() != parent:  # the parent died before the death signal was armed
        os._exit(1)
    if not _WATCHING:
        _WATCHING.append(parent)
        threading.Thread(target=_watch, args=(parent, interval), daemon=True,
                         name="armkit-parent-watch").start()


def kill_processes(pids: Iterable[int]) -> None:
    """Send SIGKILL to each of ``pids`` (gone ones are skipped) and reap our children."""
    pids = [int(p) for p in pids]
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            continue
    deadline = time.monotonic() + 2.0
    for pid in pids:
        while time.monotonic() < deadline:
            try:
                done, _ = os.waitpid(pid, os.WNOHANG)
            except ChildProcessError:  # not our child, or reaped already
                break
            if done:
                break
            time.sleep(0.01)


def peak_rss_mb(children: bool = False) -> float:
    """Return the peak resident memory of this process (or its reaped children) [MB].

    ``resource.getrusage(...).ru_maxrss`` (kilobytes on Linux, bytes on macOS); where
    ``resource`` is missing (Windows), the current resident size from psutil.

    Parameters
    ----------
    children : bool
        ``RUSAGE_CHILDREN``: the largest peak among the terminated, waited-for children.
    """
    try:
        import resource
    except ImportError:  # pragma: no cover - Windows
        import psutil

        return psutil.Process().memory_info().rss / 2**20
    who = resource.RUSAGE_CHILDREN if children else resource.RUSAGE_SELF
    peak = resource.getrusage(who).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 2**10
