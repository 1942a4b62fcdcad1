"""``armkit sweep SPEC``: Monte Carlo evaluation of the obstacle-avoidance controllers.

Progress is a Rich bar counting *episode runs* (one episode with one controller) with
their rate; the aggregated table is printed at the end. Bad input is one
``error: ...`` line and exit status 2 (raised as :class:`~armkit.errors.ArmkitError`
and reported by :mod:`armkit.cli`).
"""

from __future__ import annotations

import math
import os
import sys
from typing import Any, Mapping

from armkit.errors import SpecError
from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.sim.avoidance import MAX_EPISODES, SweepStore, format_table, run_sweep
from armkit.sim.avoidance.scenario import SWEEP_WORK_LIMIT, work_estimate
from armkit.spec import load_spec


def _progress_factory(console):
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    class RateColumn(ProgressColumn):
        def render(self, task) -> Text:
            elapsed = task.elapsed or 0.0
            rate = task.completed / elapsed if elapsed > 0 else 0.0
            return Text(f"{rate:,.0f} episodes/s")

    progress = Progress(TextColumn("[bold]sweep"), BarColumn(), MofNCompleteColumn(),
                        RateColumn(), TimeElapsedColumn(), TimeRemainingColumn(),
                        console=console, transient=False)

    def start(total: int):
        progress.start()
        task = progress.add_task("sweep", total=total)
        return lambda n: progress.advance(task, n)

    return progress, start


def _check_workers(workers: int | None, force: bool) -> None:
    cpus = os.cpu_count() or 1
    if workers is None:
        return
    if workers < 1:
        raise SpecError(f"--workers must be at least 1, got {workers}")
    if workers > cpus and not force:
        raise SpecError(f"--workers {workers} is more than the {cpus} CPUs of this machine "
                        "(each worker holds its own copy of the simulation; add --force to "
                        "run them anyway)")
    if workers > 256:
        raise SpecError(f"--workers must be at most 256, got {workers}")


def _run(scenario, store, episodes, source, args, start, progress):
    """Run the sweep; on Ctrl-C stop at once (one line, exit 130, no worker left)."""
    # multiprocessing's tracker would warn about the semaphores of a pool left by Ctrl-C
    quiet = "ignore::UserWarning:multiprocessing.resource_tracker"
    if quiet not in os.environ.get("PYTHONWARNINGS", ""):
        os.environ["PYTHONWARNINGS"] = ",".join(
            w for w in (os.environ.get("PYTHONWARNINGS", ""), quiet) if w)
    try:
        return run_sweep(scenario, store, episodes=episodes, source=source,
                         engine=args.engine, workers=args.workers, scheduler=args.scheduler,
                         resume=args.resume, overwrite=getattr(args, "overwrite", False),
                         progress=start)
    except KeyboardInterrupt:
        if args.workers == 1 and args.engine == "local":
            raise  # no worker processes: the usual exit path is quick
        # the workers are killed already; a pool's or cluster's threads must not delay the
        # exit (Python joins them at exit): every committed chunk is in the store
        progress.stop()
        store.close()
        print("error: interrupted (every committed chunk is kept: rerun with --resume)",
              file=sys.stderr)
        sys.stderr.flush()
        sys.stdout.flush()
        os._exit(130)


def sweep_command(args: Any) -> int:
    """Run ``armkit sweep`` with the parsed ``args``; return the exit status."""
    from rich.console import Console
    from rich.table import Table

    if args.episodes is not None and not 1 <= args.episodes <= MAX_EPISODES:
        raise SpecError(f"--episodes must be between 1 and {MAX_EPISODES}, got {args.episodes}")
    _check_workers(args.workers, getattr(args, "force", False))
    if args.resume and getattr(args, "overwrite", False):
        raise SpecError("--resume and --overwrite exclude each other (keep the stored rows, "
                        "or delete them)")
    if args.scheduler and args.engine != "dask":
        raise SpecError("--scheduler needs --engine dask")
    spec = load_spec(args.spec)
    scenario = read_scenario(spec)
    episodes = args.episodes or (scenario.quick_episodes if args.quick else scenario.episodes)
    work = work_estimate(scenario.T, scenario.dt, scenario.sensor.rays,
                         len(scenario.controllers), episodes)
    if work > SWEEP_WORK_LIMIT and not getattr(args, "allow_long", False):
        raise SpecError(f"{spec.source}: this sweep would take {work:.3g} ray-steps (episodes "
                        f"{episodes} x T/dt {math.ceil(scenario.T / scenario.dt)} x rays "
                        f"{scenario.sensor.rays} x controllers {len(scenario.controllers)}; "
                        f"at most {SWEEP_WORK_LIMIT:.0e} without --allow-long): add "
                        "--allow-long to run it knowingly (it is resumable), or fewer episodes")
    console = Console(stderr=True)
    progress, start = _progress_factory(console)
    store = SweepStore(args.store)
    try:
        report = _run(scenario, store, episodes, spec.source, args, start, progress)
    finally:
        progress.stop()
        store.close()
    rows = format_table(report.summary)
    table = Table(title=f"{spec.title} — {episodes} episodes, seed {scenario.seed}")
    for header in rows[0]:
        table.add_column(header, justify="left" if header == "controller" else "right")
    for row in rows[1:]:
        table.add_row(*row)
    out = Console(file=sys.stdout, width=160)
    out.print(table)
    first: Mapping[str, float | int] = next(iter(report.summary.values()), {})
    runs_per_s = report.computed_runs / report.seconds if report.seconds > 0 else 0.0
    out.print(f"excluded (obstacle on the start configuration): {first.get('excluded', 0)}; "
              f"obstacle near a link but outside the sensor's range: "
              + ", ".join(f"{k} {v['blind_near']}" for k, v in report.summary.items()))
    out.print(f"computed {report.computed_runs} episode runs in {report.seconds:.1f} s "
              f"({runs_per_s:,.0f} runs/s, engine {args.engine}); store {args.store}: "
              f"sweep {report.sweep}, {report.store_rows} rows")
    out.print(peak_memory_line(report))
    return 0


def peak_memory_line(report) -> str:
    """Return the line of the peak resident memory of the coordinator and each worker."""
    own = os.getpid()
    workers = [f"{'in the coordinator' if pid == own else f'pid {pid}'} {mb:,.0f} MB"
               for pid, mb in sorted(report.peak_rss_workers_mb.items())]
    return (f"peak memory (resident): coordinator {report.peak_rss_coordinator_mb:,.0f} MB; "
            f"workers: {', '.join(workers) or 'none ran'}")
