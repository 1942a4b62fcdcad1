"""``armkit bench``: every benchmark beside its anchor, in one run (``docs/performance.md``).

A benchmark module ``armkit.bench.<topic>`` defines ``benchmarks(quick: bool) ->
list[dict]``; each record has the keys ``name, anchor, ours_s, anchor_s, speedup,
detail`` (``anchor_s`` and ``speedup`` are None when the anchor is missing: reported as
skipped, never estimated). Modules listed in :data:`MODULES` that are not installed are
skipped; a module that fails is reported as a failed row and makes the exit status 1.
"""

from __future__ import annotations

import importlib
import json
import os
import platform
import time
import traceback
from pathlib import Path
from typing import Literal

MODULES = ("armkit.bench.dynamics", "armkit.bench.urdf", "armkit.bench.symbolic",
           "armkit.bench.episodes", "armkit.bench.redundancy")
"""The benchmark modules, in run order."""

KEYS = ("name", "anchor", "ours_s", "anchor_s", "speedup", "detail")


def format_seconds(value: float | None) -> str:
    """``1.23 s``, ``45.6 ms``, ``7.8 us`` (``-`` for None)."""
    if value is None:
        return "-"
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "us")):
        if value >= scale or unit == "us":
            return f"{value / scale:.3g} {unit}"
    return f"{value:.3g} s"


def run_benchmarks(quick: bool, modules=None) -> tuple[list[dict], list[str]]:
    """Run every available module (default :data:`MODULES`); return ``(rows, notes)``."""
    rows, notes = [], []
    for name in MODULES if modules is None else modules:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name and name.startswith(exc.name):
                notes.append(f"{name}: not available, skipped")
                continue
            rows.append(_failed(name, exc))
            notes.append(f"{name}: cannot be imported: {exc}")
            continue
        start = time.perf_counter()
        try:
            found = module.benchmarks(quick)
        except Exception as exc:  # a broken benchmark is reported, the others still run
            notes.append(f"{name}: failed: {type(exc).__name__}: {exc}")
            rows.append(_failed(name, exc))
            continue
        for record in found:
            missing = [k for k in KEYS if k not in record]
            if missing:
                raise ValueError(f"{name}: benchmark record lacks {missing}: {record}")
            rows.append({k: record[k] for k in KEYS})
        notes.append(f"{name}: {len(found)} benchmarks in {time.perf_counter() - start:.1f} s")
    return rows, notes


def _failed(name: str, exc: BaseException) -> dict:
    return {"name": name, "anchor": None, "ours_s": None, "anchor_s": None, "speedup": None,
            "detail": f"failed: {type(exc).__name__}: {exc}", "failed": True,
            "traceback": traceback.format_exc(limit=5)}


def _table(rows: list[dict], quick: bool):
    from rich.table import Table

    table = Table(title=f"armkit bench{' --quick' if quick else ''}", show_lines=False)
    columns: tuple[tuple[str, Literal["left", "right"]], ...] = (
        ("benchmark", "left"), ("anchor", "left"), ("ours", "right"), ("anchor time", "right"),
        ("speedup", "right"), ("detail", "left"))
    for column, justify in columns:
        table.add_column(column, justify=justify, overflow="fold")
    for r in rows:
        if r.get("failed"):
            speedup = "failed"
        elif r["speedup"] is None and "anchor failed" in (r["detail"] or ""):
            speedup = "anchor failed"
        elif r["speedup"] is None:
            speedup = "skipped" if r["anchor_s"] is None else "-"
        else:
            bound = "≥ " if "lower bound" in (r["detail"] or "") else ""
            speedup = f"{bound}{r['speedup']:.3g}x"
        table.add_row(r["name"], r["anchor"] or "-", format_seconds(r["ours_s"]),
                      format_seconds(r["anchor_s"]), speedup, r["detail"] or "")
    return table


def _load_average() -> float | None:
    try:
        return float(os.getloadavg()[0])
    except (AttributeError, OSError):
        return None


def bench_command(quick: bool = False, json_path: str | None = None, modules=None) -> int:
    """Run the suite, print the table, optionally write ``{"benchmarks": [...]}``.

    Returns
    -------
    int
        0 when every benchmark ran, 1 when one failed.
    """
    from rich.console import Console

    console = Console()
    if not console.is_terminal:
        console = Console(width=160)
    with console.status("running benchmarks beside their anchors ..."):
        load = _load_average()
        rows, notes = run_benchmarks(quick, modules)
    console.print(_table(rows, quick))
    if load is not None:
        notes.append(f"load average at start: {load:.2f} on {os.cpu_count()} CPUs "
                     "(other processes slow both sides of every ratio)")
    for note in notes:
        console.print(f"  {note}", style="dim")
    if json_path:
        document = {"benchmarks": [{k: r[k] for k in KEYS} for r in rows],
                    "quick": quick, "machine": {"python": platform.python_version(),
                                                "platform": platform.platform(),
                                                "cpus": os.cpu_count(),
                                                "load_average_at_start": load}}
        Path(json_path).write_text(json.dumps(document, indent=2) + "\n")
        console.print(f"  wrote {json_path}", style="dim")
    return 1 if any(r.get("failed") for r in rows) else 0


def script_main(description: str, modules: tuple[str, ...]) -> int:
    """Run a ``benchmarks/`` script: ``[--quick] [--json FILE]`` over ``modules``."""
    import argparse

    parser = argparse.ArgumentParser(description=description.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", default=None, metavar="FILE")
    args = parser.parse_args()
    return bench_command(quick=args.quick, json_path=args.json, modules=modules)

