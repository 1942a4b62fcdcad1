"""The terminal side of ``armkit solve``: Rich progress bars and the summary table.

Progress goes to standard error (live bars only on a terminal; one log line per problem
everywhere), the summary table to standard output.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path
from typing import Mapping, Sequence

from rich import box
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    SpinnerColumn,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
)
from rich.table import Table
from rich.text import Text

from armkit.report.document import SUMMARY_HEADING, disagreements, failed, reference_counts
from armkit.report.labels import label
from armkit.report.values import classify, format_number
from armkit.results import ProblemResult
from armkit.symbolic.latex import numbers_tex


def _console(stderr: bool) -> Console:
    stream = sys.stderr if stderr else sys.stdout
    width = None
    if not stream.isatty() and "COLUMNS" not in os.environ:
        width = 120  # logs and captures: wide enough for the table
    return Console(file=stream, width=width, highlight=False)


class _RichTask:
    """One progress bar; what :meth:`SolveContext.task` returns on the command line."""

    def __init__(self, progress: Progress, task_id: TaskID):
        self._progress = progress
        self._id = task_id

    def advance(self, n: int = 1) -> None:
        """Record ``n`` more units done."""
        self._progress.advance(self._id, n)

    def close(self) -> None:
        """Finish the bar and take it off the display."""
        self._progress.remove_task(self._id)


class ProgressDisplay:
    """Progress of a whole ``solve``: one bar over the problems, one per long step.

    Use as a context manager; :meth:`task` is the ``SolveContext.progress`` callable.
    """

    def __init__(self, problems: int, console: Console | None = None):
        self.console = console or _console(stderr=True)
        self.progress = Progress(
            SpinnerColumn(), TextColumn("{task.description}"), BarColumn(),
            MofNCompleteColumn(), TimeElapsedColumn(),
            console=self.console, disable=not self.console.is_terminal)
        self._overall = self.progress.add_task("problems", total=problems)
        self._current = ""

    def __enter__(self) -> "ProgressDisplay":
        self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        self.progress.update(self._overall, description="problems")
        self.progress.stop()

    def start(self, problem_id: str, title: str) -> None:
        """Show that a problem begins."""
        self._current = problem_id
        short = title if len(title) <= 40 else title[:39].rstrip() + "…"
        self.progress.update(self._overall, description=f"{problem_id}: {short}")

    def task(self, description: str, total: int) -> _RichTask:
        """Start a bar for one long step of the current problem."""
        task_id = self.progress.add_task(f"  {self._current} {description}",
                                         total=max(int(total), 1))
        return _RichTask(self.progress, task_id)

    def finish(self, result: ProblemResult, seconds: float) -> None:
        """Log one line for a finished problem and advance the overall bar."""
        if failed(result):
            line = Text(f"✘ {result.id} failed after {seconds:.1f} s", style="bold red")
        else:
            line = Text(f"✔ {result.id} solved in {seconds:.1f} s", style="green")
        self.progress.console.print(line)
        self.progress.advance(self._overall)


def summary_table(results: Sequence[ProblemResult], durations: Mapping[str, float]) -> Table:
    """Return the summary: one row per problem (status, key numbers, references, time)."""
    table = Table(box=box.SIMPLE_HEAD, show_lines=False, pad_edge=False, expand=False)
    table.add_column("problem", no_wrap=True)
    table.add_column("status", no_wrap=True)
    table.add_column("key numbers", overflow="fold", ratio=1)
    table.add_column("references", no_wrap=True)
    table.add_column("time", justify="right", no_wrap=True)
    for r in results:
        seconds = durations.get(r.id)
        if failed(r):
            status = Text("FAILED", style="bold red")
            key = Text(" ".join(r.error.split()), style="red")
            refs = Text("—")
        else:
            status = Text("solved", style="green")
            key = Text(plain_math(r.summary) if r.summary else "—")
            agree, disagree = reference_counts(r)
            refs = Text(f"{agree}/{agree + disagree} agree" if agree + disagree else "—",
                        style="yellow" if disagree else "")
        table.add_row(r.id, status, key, refs,
                      f"{seconds:.1f} s" if seconds is not None else "—")
    return table


_TEX = (
    (re.compile(r"\\(?:left|right|,|;|!|quad)"), ""),
    (re.compile(r"\\(?:text|mathrm|operatorname)\{([^{}]*)\}"), r"\1"),
    (re.compile(r"\\dot\{([^{}]*)\}"), "\\1\u0307"),
    (re.compile(r"\\ddot\{([^{}]*)\}"), "\\1\u0308"),
    (re.compile(r"\\frac\{([^{}]*)\}\{([^{}]*)\}"), r"(\1)/(\2)"),
    (re.compile(r"\\begin\{[pb]?matrix\}"), "["),
    (re.compile(r"\\end\{[pb]?matrix\}"), "]"),
    (re.compile(r"\\\\"), "; "),
    (re.compile(r"\s*&\s*"), ", "),
    (re.compile(r"\^\{2\}|\^2"), "²"),
    (re.compile(r"\^\{([^{}]*)\}"), r"^\1"),
    (re.compile(r"_\{([^{}]*)\}"), r"\1"),
    (re.compile(r"\\cdot"), "·"),
    (re.compile(r"\\(?:ne|neq)\b"), "≠"),
    (re.compile(r"\\le\b"), "≤"),
    (re.compile(r"\\ge\b"), "≥"),
    (re.compile(r"\\det\b"), "det"),
    (re.compile(r"\\ddot ([a-z])"), "\\1\u0308"),
    (re.compile(r"\\dot ([a-z])"), "\\1\u0307"),
    (re.compile(r"\\(lambda|pi|Delta|Omega|lVert|rVert)(?![A-Za-z])"), lambda m: {
        "lambda": "λ", "pi": "π", "Delta": "Δ", "Omega": "Ω", "lVert": "‖",
        "rVert": "‖"}[m.group(1)]),
)
_BRACES = re.compile(r"[{}$]")


def plain_math(text: str) -> str:
    r"""Return Markdown-with-TeX text as plain terminal text (``\dot{q}_{1}`` -> ``q̇1``).

    Examples
    --------
    >>> plain_math(r"stated $\frac{q_{2}^{2}}{2}$")
    'stated (q2²)/(2)'
    """
    for _ in range(3):  # nested fractions
        for pattern, replacement in _TEX:
            text = pattern.sub(replacement, text)
    return " ".join(_BRACES.sub("", text).split())


def _value_text(value) -> str:
    form, payload = classify(value)
    if form == "number":
        return format_number(payload, 4)
    if form == "bool":
        return "yes" if payload else "no"
    if form == "math":
        return plain_math(payload)
    if form == "array":
        return plain_math(numbers_tex(payload))
    if form == "none":
        return "—"
    if form == "list":
        return ", ".join(_value_text(v) for v in payload)
    return plain_math(str(payload))


def _shorten(text: str, width: int) -> str:
    return text if len(text) <= width else text[: width - 1].rstrip() + "…"


def print_differences(results: Sequence[ProblemResult], console: Console) -> None:
    """Print one line per stated answer that disagrees: stated, computed, why."""
    found = disagreements(results)
    if not found:
        return
    console.print(Text(f"{SUMMARY_HEADING} ({len(found)}):", style="bold yellow"))
    for r, ref in found:
        line = (f"  {r.id} {plain_math(label(ref.name))}: stated "
                f"{_shorten(_value_text(ref.stated), 60)}, computed "
                f"{_shorten(_value_text(ref.computed), 60)} — "
                f"{_shorten(plain_math(ref.detail), 220)}")
        console.print(Text(line), soft_wrap=True)


def print_summary(results: Sequence[ProblemResult], durations: Mapping[str, float],
                  target: Path, console: Console | None = None) -> None:
    """Print the summary table and where the output went."""
    console = console or _console(stderr=False)
    console.print(summary_table(results, durations))
    print_differences(results, console)
    n_failed = sum(1 for r in results if failed(r))
    figures = target / "figures"
    n_figures = sum(1 for p in figures.iterdir() if p.is_file()) if figures.is_dir() else 0
    tail = f" ({n_failed} of {len(results)} problems FAILED)" if n_failed else ""
    plural = "s" if n_figures != 1 else ""
    console.print(Text(f"wrote {target}/: index.html, report.md, results.json, "
                       f"{n_figures} figure file{plural}{tail}"), soft_wrap=True)
