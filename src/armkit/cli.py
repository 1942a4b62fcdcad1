"""The ``armkit`` command line: argument parsing and exit statuses (see the README).

Exit status: 0 solved, 2 bad input (one ``error: FILE:LINE: ...`` line per problem,
no traceback; bad arguments too), 1 internal failure, 130 interrupted (Ctrl-C), 141 when
standard output is closed early. Set ``ARMKIT_DEBUG=1`` to see tracebacks of internal
failures.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from typing import NoReturn, Sequence

from armkit.errors import EXIT_BAD_INPUT, EXIT_INTERNAL, ArmkitError, SpecError
from armkit.version import __version__


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2
        self.exit(EXIT_BAD_INPUT, f"error: {self.prog}: {message} (see '{self.prog} --help')\n")


DESCRIPTION = ("Robot-manipulator problems, written once as a TOML spec, solved into exact "
               "derivations, numbers, simulations and a report.")
EXAMPLES = """\
examples:
  armkit solve                                  solve the built-in exam into armkit-out/
  armkit solve my_robot.toml -o out --quick     your own spec, short simulations
  armkit list                                   the built-in problem sets and problems
  armkit check my_robot.toml                    validate a spec without solving it
  armkit sweep exam-2020-09-11/ex1 --episodes 1000 --store sweep.sqlite
                                                Monte Carlo over obstacle placements
  armkit bench --quick                          benchmarks beside their anchors

Exit status: 0 solved, 2 bad input (one 'error: FILE:LINE: ...' line), 1 internal failure.
The spec format, key by key: docs/spec-format.md.
"""


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the ``armkit`` command."""
    parser = _Parser(prog="armkit", description=DESCRIPTION, epilog=EXAMPLES,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"armkit {__version__}",
                        help="print the armkit version and exit")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND",
                                help="what to do (armkit COMMAND --help for its options)")

    solve = sub.add_parser("solve", help="solve specs or built-in problems and write the report",
                           description="Solve specs or built-in problems and write index.html, "
                           "report.md, results.json and figures/ into DIR.",
                           epilog="example: armkit solve exam-2020-09-11/ex3 -o out")
    solve.add_argument("specs", nargs="*", metavar="SPEC_OR_BUILTIN",
                       help="spec files or built-in names (default: exam-2020-09-11)")
    solve.add_argument("-o", "--output", default="armkit-out", metavar="DIR",
                       help="output directory (default: armkit-out)")
    solve.add_argument("--allow-long", action="store_true",
                       help="no time budget per problem (default 1800 s)")
    solve.add_argument("--quick", action="store_true",
                       help="shorten simulations and sweeps for a fast look")
    solve.add_argument("--json-only", action="store_true",
                       help="write results.json only (no report, no figures) and print "
                       "nothing but errors: for scripts")

    sub.add_parser("list", help="list built-in problem sets and problems",
                   description="List the built-in problem sets and their problems.",
                   epilog="example: armkit list")

    check = sub.add_parser("check", help="validate specs without solving them",
                           description="Read every spec as solve would, derive nothing, and "
                           "print 'ok' or one located error line per spec.",
                           epilog="example: armkit check my_robot.toml")
    check.add_argument("specs", nargs="+", metavar="SPEC",
                       help="spec files or built-in names")

    sweep = sub.add_parser("sweep", help="Monte Carlo evaluation into an SQLite store",
                           description="Run an obstacle-avoidance spec over many obstacle "
                           "placements and store every episode's metrics in SQLite.",
                           epilog="example: armkit sweep exam-2020-09-11/ex1 --episodes 1000")
    sweep.add_argument("spec", metavar="SPEC", help="an obstacle-avoidance spec or built-in")
    sweep.add_argument("--episodes", type=int, default=None, metavar="N",
                       help="number of obstacle placements (default: the spec's [sweep])")
    sweep.add_argument("--engine", choices=["local", "dask"], default="local",
                       help="worker processes on this machine, or a Dask cluster")
    sweep.add_argument("--scheduler", default=None, metavar="ADDR",
                       help="address of an existing Dask scheduler")
    sweep.add_argument("--store", default="armkit-sweep.sqlite", metavar="FILE",
                       help="SQLite file for the results (default: armkit-sweep.sqlite)")
    sweep.add_argument("--resume", action="store_true", help="compute only what is missing")
    sweep.add_argument("--overwrite", action="store_true",
                       help="delete this sweep's stored rows and compute them again")
    sweep.add_argument("--workers", type=int, default=None, metavar="N",
                       help="worker processes (default: the CPU count; at most that "
                       "unless --force)")
    sweep.add_argument("--force", action="store_true",
                       help="allow more --workers than CPUs")
    sweep.add_argument("--allow-long", action="store_true",
                       help="run a sweep whose work estimate is over the limit")
    sweep.add_argument("--quick", action="store_true",
                       help="the spec's short sweep (quick_episodes)")

    bench = sub.add_parser("bench", help="run the benchmark suite beside its anchors",
                           description="Run every benchmark beside its anchor in one process "
                           "and report ratios.", epilog="example: armkit bench --quick")
    bench.add_argument("--quick", action="store_true", help="smaller sizes, fewer repeats")
    bench.add_argument("--json", default=None, metavar="FILE",
                       help="also write the results as JSON to FILE")
    return parser


def _print_error(exc: BaseException) -> None:
    text = exc.located() if isinstance(exc, SpecError) else str(exc)
    print(f"error: {' '.join(text.split())}", file=sys.stderr)


def _parse_args(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    """Parse ``argv`` (a bare ``armkit`` has no command: the caller prints the usage)."""
    return parser.parse_args(argv)


def _run(args: argparse.Namespace) -> int:
    command = args.command
    if command == "solve":
        from armkit.app import solve_command

        return solve_command(args.specs, output=args.output, quick=args.quick,
                             json_only=args.json_only, allow_long=args.allow_long)
    if command == "list":
        from armkit.app import list_command

        return list_command()
    if command == "check":
        from armkit.app import check_command

        return check_command(args.specs)
    if command == "sweep":
        sweep = _optional("armkit.sweep_app", "sweep_command", "armkit sweep")
        return sweep(args)
    if command == "bench":
        bench = _optional("armkit.bench", "bench_command", "armkit bench")
        return bench(quick=args.quick, json_path=args.json)
    raise ValueError(f"unknown command {command!r}")  # pragma: no cover - argparse refuses


class _Unavailable(Exception):
    """A part of armkit that this build does not have (an internal failure, exit 1)."""


def _optional(module_name: str, function: str, what: str):
    """Return ``module_name.function``, or raise :class:`_Unavailable` if the build lacks it."""
    import importlib

    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and (exc.name == module_name or module_name.startswith(exc.name + ".")):
            raise _Unavailable(f"{what} is not available in this build (module {module_name} "
                               "is missing)") from None
        raise
    if not hasattr(module, function):
        raise _Unavailable(f"{what} is not available in this build ({module_name} has no "
                           f"{function})")
    return getattr(module, function)


def _silence_stdout() -> None:
    """After a broken pipe: point stdout at /dev/null so that the final flush is quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file descriptor (tests)
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status.

    0 solved or valid; 2 bad input (one ``error: FILE:LINE: ...`` line per problem, also
    for bad command-line arguments); 1 internal failure (a bug, or a part of armkit this
    build lacks); 130 interrupted; 141 stdout closed early (``armkit list | head -1``).
    No traceback is shown unless ``ARMKIT_DEBUG=1``.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser()
        try:
            args = _parse_args(parser, argv)
        except SystemExit as exc:  # --help, --version, or a usage error (already printed)
            return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        if args.command is None:  # bare `armkit`: the usage and one example per command
            parser.print_help()
            return 0
        try:
            status = _run(args)
        except ArmkitError as exc:
            _print_error(exc)
            status = EXIT_BAD_INPUT
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's last flush
        return status
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _silence_stdout()
        return 141
    except _Unavailable as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    except Exception as exc:  # an internal failure, never the user's fault
        if os.environ.get("ARMKIT_DEBUG"):
            traceback.print_exc()
        detail = " ".join(str(exc).split())
        if len(detail) > 300:
            detail = detail[:297] + "..."
        print(f"error: internal failure: {type(exc).__name__}: {detail} "
              "(set ARMKIT_DEBUG=1 for a traceback)", file=sys.stderr)
        return EXIT_INTERNAL
