"""What the commands do: resolve specs, solve them, write the output directory atomically.

``armkit solve`` (:func:`solve_command`) in four phases:

1. **Load and validate** every spec. Any :class:`~armkit.errors.SpecError` prints one
   ``error: FILE:LINE: ...`` line per problem and exits 2 before anything is solved or
   written.
2. **Solve** each problem into its own work folder inside a staging directory (a hidden
   sibling of DIR), with Rich progress bars on the long steps. A problem whose ``solve``
   raises is *failed*: its work folder (partial figures and all) is deleted, and the other
   problems still land. An :class:`~armkit.errors.ArmkitError` (e.g. a singular
   configuration) counts as bad input, anything else as an internal failure.
3. **Write** ``results.json``, ``index.html``, ``report.md`` and ``figures/`` into the
   staging directory; a failed problem appears there marked failed with its reason, so
   the output is a complete account of the run.
4. **Move into place**: the staging directory replaces DIR by rename, only once complete.
   If anything before this point fails (or is interrupted), DIR is left as it was and
   the staging directory is removed: DIR is never half-written.

Exit status: 0 when every problem was solved; 2 when a problem failed on
its input (an ``ArmkitError``); 1 when one failed internally (that wins over 2).
For safety an existing DIR is replaced only when it is empty or holds exactly what an
earlier armkit run wrote (its ``.armkit-manifest.json``, see :mod:`armkit.outdir`), and
never when it is the current directory or one above it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import json
import os
import shutil
import signal
import sys
import tempfile
import threading
import time
import traceback
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Iterator, Sequence

from armkit.errors import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    EXIT_OK,
    ArmkitError,
    ModelError,
    SpecError,
)
from armkit.kinds import Kind, SolveContext, get_kind
from armkit.outdir import (
    OutputDirectoryError,
    check_target,
    make_staging,
    move_into_place,
    os_error_text,
    write_manifest,
)
from armkit.report.labels import label
from armkit.results import Figure, ProblemResult, mark_non_finite
from armkit.spec import DEFAULT_SET, Spec, builtin_sets, load_spec, resolve_builtin
from armkit.version import __version__


def resolve_specs(names: Sequence[str]) -> list[str | Path]:
    """Expand built-in set names into their problems; keep files and problem names as given."""
    resolved: list[str | Path] = []
    for name in names or [DEFAULT_SET]:
        if Path(name).is_file():
            resolved.append(name)
            continue
        builtin = resolve_builtin(name)
        if builtin is not None and len(builtin) > 1:
            set_dir = builtin[0].parent.name
            resolved.extend(f"{set_dir}/{p.stem}" for p in builtin)
        else:
            resolved.append(name)
    return resolved


def kind_unavailable(kind: str) -> str | None:
    """Return why the package of ``kind`` cannot be imported, or ``None`` when it can."""
    try:
        get_kind(kind)
    except ImportError as exc:
        return f"kind '{kind}' is not available in this armkit ({type(exc).__name__}: {exc})"
    return None


@dataclass(frozen=True)
class ReadSpec:
    """A loaded spec and what its kind read from it.

    ``inputs`` is ``None`` when the kind's package cannot be imported: solving it then
    fails as an internal failure.
    """

    spec: Spec
    inputs: Any


def read_spec(spec: Spec) -> ReadSpec:
    """Read ``spec`` with its kind (every check ``solve`` relies on, no derivation)."""
    if kind_unavailable(spec.kind) is not None:
        return ReadSpec(spec, None)
    return ReadSpec(spec, get_kind(spec.kind).read(spec))


def load_and_validate(names: Sequence[str]) -> tuple[list[ReadSpec], list[SpecError]]:
    """Load and read every spec; return the good ones (with their inputs) and every error.

    A spec whose kind package cannot be imported is kept unread: solving it fails
    (an internal failure, reported per problem) while the others go on.
    """
    specs, errors = [], []
    for name in resolve_specs(names):
        try:
            specs.append(read_spec(load_spec(name)))
        except SpecError as exc:
            errors.append(exc)
    return specs, errors


def problem_id(spec: Spec, taken: set[str]) -> str:
    """Return a short unique id: the spec file's stem (``ex3``), suffixed when taken."""
    base = spec.path.stem if spec.path is not None else "problem"
    candidate, n = base, 2
    while candidate in taken:
        candidate, n = f"{base}-{n}", n + 1
    taken.add(candidate)
    return candidate


def solve_spec(spec: Spec | str | Path, context: SolveContext | None = None, *,
               quick: bool = False) -> ProblemResult:
    """Solve one spec (a :class:`~armkit.spec.Spec`, a file or a built-in name).

    Figures go to a temporary folder when no context is given; ``quick`` shortens
    simulations and sweeps as ``armkit solve --quick`` does (ignored with a context).

    Examples
    --------
    >>> result = solve_spec("exam-2020-09-11/ex3")  # doctest: +SKIP
    >>> result.results["Mp_value"]                   # doctest: +SKIP
    """
    if not isinstance(spec, Spec):
        spec = load_spec(spec)
    read = read_spec(spec)
    if context is None:
        context = SolveContext(problem_id=spec.path.stem if spec.path else "problem",
                               output_dir=Path(tempfile.mkdtemp(prefix="armkit-")),
                               quick=quick)
    result = solve_read(read, context)
    return dataclasses.replace(result, output_dir=str(context.output_dir))


def solve_read(read: ReadSpec, context: SolveContext) -> ProblemResult:
    """Solve a spec its kind has read already."""
    from armkit.report.figures import figure_style

    kind: Kind = get_kind(read.spec.kind)
    with figure_style():
        return kind.solve(read.inputs, context)


# -------------------------------------------------------------------------------------------
# solving one problem in isolation
# -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Outcome:
    """One problem's run: its result (``error`` set when it failed), time and exit code."""

    result: ProblemResult
    seconds: float
    exit_code: int = EXIT_OK
    message: str = ""  # the ``error: ...`` line for standard error when it failed


def _failed_result(spec: Spec, pid: str, error: str) -> ProblemResult:
    return ProblemResult(id=pid, kind=spec.kind, title=spec.title, spec=spec.source,
                         statement=spec.statement, error=error)


def _bad_input_lines(exc: SpecError | ModelError, source: str) -> tuple[str, str]:
    """Return ``(result error, standard-error line)`` for bad input found while solving.

    A located :class:`SpecError` prints as ``error: FILE:LINE: message``; an unlocated
    one, and a :class:`ModelError` raised below the spec layer (no line to point at), as
    ``error: FILE: message``.
    """
    if isinstance(exc, SpecError):
        located = " ".join(exc.located().split())
        shown = located if exc.source else f"{source}: {located}"
        return f"{type(exc).__name__}: {located}", f"error: {shown}"
    message = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {message}", f"error: {source}: {message}"


_WRITE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EFBIG}


PROBLEM_SECONDS = 1800.0
"""Wall-clock budget of one problem in ``armkit solve`` [s] (``--allow-long``: none;
``ARMKIT_PROBLEM_SECONDS`` overrides it). The spec-time limits make ``check`` refuse what
is known to be long; this budget stops what they could not foresee."""


class ProblemBudgetExceeded(BaseException):
    """A problem ran past its time budget (a BaseException: no kind's handler swallows it)."""


@contextlib.contextmanager
def time_budget(seconds: float | None) -> Iterator[None]:
    """Raise :class:`ProblemBudgetExceeded` in the block after ``seconds`` (main thread only).

    An outer ``SIGALRM`` timer that would fire first is left alone, and a later one is
    restored afterwards (test runners use them too).
    """
    usable = (seconds is not None and hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread())
    if not usable or seconds is None:
        yield
        return
    outer, interval = signal.getitimer(signal.ITIMER_REAL)
    if outer and outer <= seconds:
        yield
        return

    def stop(signum, frame):
        raise ProblemBudgetExceeded(f"stopped after its time budget of {seconds:g} s (the "
                                    "derivation or simulation is larger than armkit's "
                                    "limits foresaw): simplify the spec, or give "
                                    "--allow-long to let it run")

    previous = signal.signal(signal.SIGALRM, stop)
    start = time.monotonic()
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if outer:
            left = outer - (time.monotonic() - start)
            signal.setitimer(signal.ITIMER_REAL, max(left, 1e-3), interval)


@contextlib.contextmanager
def _numpy_overflows(found: list[str]) -> Iterator[None]:
    """Record NumPy overflows and invalid operations (inf - inf) in the block, not warn."""
    import numpy as np

    previous = np.seterrcall(lambda kind, flag: found.append(kind))
    try:
        with np.errstate(over="call", invalid="call"):
            yield
    finally:
        np.seterrcall(previous)


def _first_infinite(value: Any, name: str) -> str | None:
    """Return the name of the first infinite number in a result value, or None."""
    import numpy as np

    if isinstance(value, (float, np.floating)):
        return name if np.isinf(value) else None
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        return name if np.isinf(value).any() else None
    if isinstance(value, dict):
        value = list(value.values())
    if isinstance(value, (list, tuple)):
        for item in value:
            found = _first_infinite(item, name)
            if found:
                return found
    return None


def _refuse_overflowed(result: ProblemResult) -> None:
    """After an overflow, an infinite result is the inputs' size, not a value: refuse it."""
    for name, value in result.results.items():
        if _first_infinite(value, name):
            raise ModelError(f"result {name} overflowed to infinity: the spec's numbers are "
                             "too large for double precision (scale them, e.g. other units)")


def _reader_path(name: str) -> str:
    """Return a dotted result path in reader words (:func:`armkit.report.labels.label`).

    Examples
    --------
    >>> _reader_path("representative_case.completion_time")
    'representative case, completion time [s]'
    >>> _reader_path("Mp_eigenvalues")
    'eigenvalues of $M_p(q^*)$ [kg]'
    """
    parts = []
    for part in name.split("."):
        key, _, index = part.partition("[")
        text = label(key) if key else ""
        if index:
            text += f" (row {int(index.rstrip(']').split('][')[0]) + 1})"
        parts.append(text)
    return ", ".join(p for p in parts if p)


def _without_non_finite(result: ProblemResult) -> ProblemResult:
    """Give every inf or nan result as "undefined", with a finding naming them."""
    marked, names = mark_non_finite(result.results)
    if not names:
        return result
    readable = [_reader_path(name) for name in names]
    shown = "; ".join(readable[:8]) + (f" and {len(names) - 8} more" if len(names) > 8 else "")
    finding = (f"Not finite, so given as \"undefined\" instead of numbers: {shown} (a "
               "value past double precision, or a quantity that does not exist here).")
    return replace(result, results=marked, findings=[*result.findings, finding])


def problem_budget(allow_long: bool) -> float | None:
    """Return the per-problem budget [s]: none with ``--allow-long``."""
    if allow_long:
        return None
    try:
        return float(os.environ.get("ARMKIT_PROBLEM_SECONDS", PROBLEM_SECONDS))
    except ValueError:
        return PROBLEM_SECONDS


def _internal_failure(exc: Exception, source: str) -> tuple[int, str, str]:
    if os.environ.get("ARMKIT_DEBUG"):
        traceback.print_exc()
    text = f"internal failure: {type(exc).__name__}: {' '.join(str(exc).split())}"
    return EXIT_INTERNAL, text, f"error: {source}: {text}"


def _os_failure(exc: OSError, source: str) -> tuple[int, str, str]:
    """Classify an OSError: a full disk or a read-only device is the user's, not a bug."""
    if exc.errno not in _WRITE_ERRNOS:
        return _internal_failure(exc, source)
    text = f"cannot write the output ({os_error_text(exc)})"
    return EXIT_BAD_INPUT, text, f"error: {source}: {text}"


def solve_isolated(read: ReadSpec, pid: str, work: Path, quick: bool = False,
                   progress=None, budget: float | None = None) -> Outcome:
    """Solve a read spec with ``work`` as its output directory; never raises an ``Exception``.

    On success the result is checked for export (``results.json``) and for the report;
    on any failure ``work`` is deleted and the outcome holds a failed result.
    """
    from armkit.report.html import problem_html
    from armkit.report.markdown import problem_markdown

    work.mkdir(parents=True)
    context = SolveContext(problem_id=pid, output_dir=work, quick=quick, progress=progress)
    start = time.perf_counter()
    spec = read.spec
    overflows: list[str] = []  # NumPy overflows while solving (the inputs' size)
    missing = kind_unavailable(spec.kind)
    if missing:
        shutil.rmtree(work, ignore_errors=True)
        text = f"internal failure: {missing}"
        return Outcome(_failed_result(spec, pid, text), 0.0, EXIT_INTERNAL,
                       f"error: {spec.source}: {text}")
    try:
        with time_budget(budget), _numpy_overflows(overflows):
            result = solve_read(read, context)
        if "overflow" in overflows:
            _refuse_overflowed(result)
        if not isinstance(result, ProblemResult):
            raise TypeError(f"solve returned {type(result).__name__}, expected ProblemResult")
        result = replace(_without_non_finite(result), id=pid,
                         statement=result.statement or spec.statement, error="")
        json.dumps(result.to_json())       # exportable, or fail here rather than later
        problem_html(result, work)         # renderable, likewise
        problem_markdown(result, work)
        return Outcome(result, time.perf_counter() - start)
    except OverflowError as exc:  # a Python float past 1.8e308: the inputs' size
        code = EXIT_BAD_INPUT
        text = (f"a value overflowed double precision ({' '.join(str(exc).split())}): the "
                "spec's numbers are too large")
        line = f"error: {spec.source}: {text}"
    except ProblemBudgetExceeded as exc:  # a safety net: check could not foresee it
        code, text = EXIT_BAD_INPUT, str(exc)
        line = f"error: {spec.source}: {text}"
    except (SpecError, ModelError) as exc:  # bad input, found while solving
        code, text, line = EXIT_BAD_INPUT, *_bad_input_lines(exc, spec.source)
    except ArmkitError as exc:
        code, text = EXIT_BAD_INPUT, f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        line = f"error: {spec.source}: {text}"
    except OSError as exc:  # the output folder's device, or a bug
        code, text, line = _os_failure(exc, spec.source)
    except Exception as exc:  # a bug in a kind (or the inputs' size): report it, go on
        code, text, line = _internal_failure(exc, spec.source)
        if overflows or "must not contain infs or nans" in str(exc).lower():
            # a matrix that overflowed (LinAlgError, ValueError): the inputs' size
            code = EXIT_BAD_INPUT
            text = (f"values became infinite while solving ({type(exc).__name__}: "
                    f"{' '.join(str(exc).split())}): the spec's numbers are too large for "
                    "double precision (scale them, e.g. other units)")
            line = f"error: {spec.source}: {text}"
    shutil.rmtree(work, ignore_errors=True)
    return Outcome(_failed_result(spec, pid, text), time.perf_counter() - start, code, line)


def merge_work(result: ProblemResult, work: Path, staging: Path) -> ProblemResult:
    """Move a solved problem's files from ``work`` into ``staging``; return the result.

    A file whose name is already taken gets the problem id as a prefix, and the
    returned result's figure paths follow the move.
    """
    renamed: dict[str, str] = {}
    for source in sorted(p for p in work.rglob("*") if p.is_file()):
        relative = source.relative_to(work)
        destination = staging / relative
        if destination.exists():
            destination = destination.with_name(f"{result.id}_{destination.name}")
            renamed[relative.as_posix()] = destination.relative_to(staging).as_posix()
        destination.parent.mkdir(parents=True, exist_ok=True)
        os.replace(source, destination)
    shutil.rmtree(work, ignore_errors=True)
    if not renamed:
        return result
    return replace(result, figures=[
        replace(f, path=renamed.get(Path(f.path).as_posix(), f.path))
        if isinstance(f, Figure) else f for f in result.figures])


def results_payload(results: Sequence[ProblemResult], meta=None) -> dict[str, Any]:
    """Return the content of ``results.json`` (its form: ``armkit/results.schema.json``).

    Besides each problem's results, findings and references (with the stated and the
    computed value), it records the armkit version, when the run was made, whether it was
    ``--quick``, each problem's status, solve time [s] and figures.
    """
    from armkit.report.document import ReportMeta

    meta = meta if meta is not None else ReportMeta()
    problems = []
    for r in results:
        entry = r.to_json()
        entry["status"] = "failed" if r.error else "solved"
        if r.error:
            entry["error"] = r.error
        seconds = meta.durations.get(r.id)
        entry["seconds"] = None if seconds is None else round(float(seconds), 3)
        entry["quick"] = bool(meta.quick)
        entry["figures"] = [{"path": f.path, "caption": f.caption} for f in r.figures]
        problems.append(entry)
    return {"armkit": __version__, "created": meta.generated.isoformat(timespec="seconds"),
            "quick": bool(meta.quick), "problems": problems}


def write_results(results: list[ProblemResult], directory: Path, meta=None,
                  json_only: bool = False) -> None:
    """Write ``results.json`` and the reports into ``directory`` (``json_only``: no reports)."""
    payload = results_payload(results, meta)
    if json_only:  # no figure files are kept, so none are listed
        for entry in payload["problems"]:
            entry["figures"] = []
    (directory / "results.json").write_text(json.dumps(payload, indent=2) + "\n",
                                            encoding="utf-8")
    if json_only:
        return
    from armkit.report import render

    render.write_reports(results, directory, meta)


def _finish_output(staging: Path, target: Path, results: list[ProblemResult], meta,
                   json_only: bool = False) -> None:
    """Write the reports and the manifest into ``staging``, then move it onto ``target``.

    ``json_only``: ``results.json`` (and the manifest) only, no figures.
    """
    try:
        shutil.rmtree(staging / ".work", ignore_errors=True)
        if json_only:
            shutil.rmtree(staging / "figures", ignore_errors=True)
        else:
            (staging / "figures").mkdir(exist_ok=True)
        write_results(results, staging, meta, json_only)
        write_manifest(staging, __version__)
    except OSError as exc:
        raise OutputDirectoryError(f"{target}: cannot write the output ({os_error_text(exc)}); "
                                   "the previous one is unchanged") from None
    move_into_place(staging, target)


def report_meta(names: Sequence[str], specs: Sequence[Spec], quick: bool, durations: dict):
    """Return the report header for what was asked: a built-in set, one spec, or several."""
    from armkit.report.document import ReportMeta, meta_for_set

    sets = builtin_sets()
    asked = list(names) or [DEFAULT_SET]
    if len(asked) == 1 and asked[0] in sets:
        return meta_for_set(asked[0], quick=quick, durations=durations)
    if len(specs) == 1:
        return ReportMeta(title=specs[0].title, subtitle=f"armkit solution of {specs[0].source}",
                          quick=quick, durations=durations)
    return ReportMeta(title="armkit report", quick=quick, durations=durations,
                      subtitle=f"{len(specs)} problems: " + ", ".join(s.source for s in specs))


class _QuietDisplay:
    """The progress display of ``--json-only``: shows nothing."""

    def __enter__(self) -> "_QuietDisplay":
        return self

    def __exit__(self, *exc) -> None:
        return None

    def start(self, problem_id: str, title: str) -> None:
        """Show nothing."""

    def finish(self, result: ProblemResult, seconds: float) -> None:
        """Show nothing."""


def solve_command(names: Sequence[str], output: str = "armkit-out", quick: bool = False,
                  json_only: bool = False, allow_long: bool = False) -> int:
    """``armkit solve``: solve everything in a staging directory, then move it into place.

    ``json_only``: write ``results.json`` only and print nothing but errors (for scripts);
    ``allow_long``: no time budget per problem.
    """
    from armkit.report.terminal import ProgressDisplay, print_summary

    reads, errors = load_and_validate(names)
    if errors:
        for exc in errors:
            print(f"error: {exc.located()}", file=sys.stderr)
        return EXIT_BAD_INPUT
    specs = [r.spec for r in reads]
    target = Path(output)
    check_target(target, [s.path for s in specs if s.path is not None])
    staging = make_staging(target)
    outcomes: list[Outcome] = []
    try:
        taken: set[str] = set()
        display: _QuietDisplay | ProgressDisplay = (
            _QuietDisplay() if json_only else ProgressDisplay(len(specs)))
        with display:
            for read in reads:
                pid = problem_id(read.spec, taken)
                display.start(pid, read.spec.title)
                work = staging / ".work" / pid
                outcome = solve_isolated(read, pid, work, quick=quick,
                                         progress=getattr(display, "task", None),
                                         budget=problem_budget(allow_long))
                if not outcome.result.error:
                    outcome = replace(outcome, result=merge_work(outcome.result, work, staging))
                display.finish(outcome.result, outcome.seconds)
                outcomes.append(outcome)
        _finish_output(staging, target, [o.result for o in outcomes],
                       report_meta(names, specs, quick, {o.result.id: o.seconds
                                                         for o in outcomes}), json_only)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    for outcome in outcomes:
        if outcome.message:
            print(outcome.message, file=sys.stderr)
    if not json_only:
        print_summary([o.result for o in outcomes], {o.result.id: o.seconds for o in outcomes},
                  target)
    return max((o.exit_code for o in outcomes), key=lambda c: (c == EXIT_INTERNAL, c),
               default=EXIT_OK)


def list_command() -> int:
    """``armkit list``: the built-in problem sets and their problems."""
    sets = builtin_sets()
    width = max((len(f"{s}/{p.stem}") for s, paths in sets.items() for p in paths), default=0)
    for set_name, paths in sets.items():
        print(set_name)
        for path in paths:
            name = f"{set_name}/{path.stem}"
            try:
                spec = load_spec(name)
                print(f"  {name:{width}s}  {spec.kind:22s} {spec.title}")
            except SpecError as exc:
                print(f"  {name:{width}s}  (invalid: {exc.located()})")
    return EXIT_OK


def check_command(names: Sequence[str]) -> int:
    """``armkit check``: validate specs only."""
    reads, errors = load_and_validate(names)
    status = EXIT_BAD_INPUT if errors else EXIT_OK
    for spec in (r.spec for r in reads):
        missing = kind_unavailable(spec.kind)
        if missing:
            print(f"error: {spec.source}: {missing}", file=sys.stderr)
            status = status or EXIT_INTERNAL
        else:
            print(f"ok: {spec.source} ({spec.kind}: {spec.title})")
    for exc in errors:
        print(f"error: {exc.located()}", file=sys.stderr)
    return status
