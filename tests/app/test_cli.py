"""The command line's error handling: exit statuses, one line per error, no traceback."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import types
from pathlib import Path

import pytest

import armkit.app
import armkit.cli as cli
from armkit.cli import main
from armkit.outdir import write_manifest

GOOD = ('armkit = 1\nkind = "dynamics"\ntitle = "one link"\n'
        '[[robot.planar]]\njoint = "R"\nlength = 1.0\nmass = 1.0\n')


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


def one_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


# -- arguments ----------------------------------------------------------------------------------
@pytest.mark.parametrize("argv, message", [
    (["frobnicate"], r"invalid choice: 'frobnicate'"),
    (["check"], r"armkit check: the following arguments are required: SPEC"),
    (["--bogus"], r"unrecognized arguments: --bogus"),
    (["sweep", "x.toml", "--episodes", "many"], r"invalid int value: 'many'"),
    (["sweep", "x.toml", "--engine", "mpi"], r"invalid choice: 'mpi'"),
])
def test_argument_errors_exit_2_with_one_line(argv, message):
    import re

    status, out, err = run(argv)
    assert status == 2 and out == ""
    line = one_line(err)
    assert re.search(message, line) and line.endswith("--help')")


def test_help_and_version_exit_0():
    status, out, _ = run(["--help"])
    assert status == 0 and "armkit" in out and "solve" in out
    status, out, _ = run(["--version"])
    assert status == 0 and out.startswith("armkit ")


def test_list_exits_0():
    status, out, err = run(["list"])
    assert status == 0 and err == ""


# -- failures that are not the user's -----------------------------------------------------------
def test_internal_failure_is_one_line_and_exit_1(monkeypatch):
    def broken(names):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(armkit.app, "check_command", broken)
    monkeypatch.delenv("ARMKIT_DEBUG", raising=False)
    status, _, err = run(["check", "x.toml"])
    assert status == 1
    assert one_line(err) == ("error: internal failure: RuntimeError: boom second line "
                             "(set ARMKIT_DEBUG=1 for a traceback)")


def test_debug_shows_the_traceback(monkeypatch):
    monkeypatch.setattr(armkit.app, "check_command", lambda names: 1 / 0)
    monkeypatch.setenv("ARMKIT_DEBUG", "1")
    status, _, err = run(["check", "x.toml"])
    assert status == 1 and "Traceback" in err and "ZeroDivisionError" in err


def test_keyboard_interrupt_exits_130(monkeypatch):
    def interrupted(names):
        raise KeyboardInterrupt

    monkeypatch.setattr(armkit.app, "check_command", interrupted)
    status, _, err = run(["check", "x.toml"])
    assert status == 130 and one_line(err) == "error: interrupted"


def test_broken_pipe_exits_141_quietly(monkeypatch):
    class ClosedPipe(io.StringIO):
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            raise BrokenPipeError(32, "Broken pipe")

    err = io.StringIO()
    monkeypatch.setattr(sys, "stdout", ClosedPipe())
    with contextlib.redirect_stderr(err):
        status = main(["list"])
    assert status == 141 and err.getvalue() == ""


def test_broken_pipe_in_a_real_process():
    """The reader goes away before armkit writes: no 'Exception ignored' noise on stderr."""
    proc = subprocess.Popen([sys.executable, "-m", "armkit", "list"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()
    _, err = proc.communicate(timeout=120)
    assert proc.returncode in (0, 141)  # 0 only if the pipe took everything before closing
    assert b"Traceback" not in err and b"Exception ignored" not in err


def test_unavailable_kind_is_an_internal_failure(monkeypatch, tmp_path):
    import armkit.kinds as problems

    monkeypatch.setitem(problems.KIND_PACKAGES, "dynamics", "armkit.kinds.not_in_this_build")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a.toml").write_text(GOOD, encoding="utf-8")
    status, out, err = run(["check", "a.toml"])
    assert status == 1 and out == ""
    assert "kind 'dynamics' is not available" in one_line(err)
    status, out, err = run(["solve", "a.toml", "-o", "OUT"])
    assert status == 1 and "Traceback" not in err
    assert "not available" in err


def test_unavailable_command_is_an_internal_failure(monkeypatch):
    monkeypatch.setitem(sys.modules, "armkit.bench", types.ModuleType("armkit.bench"))
    status, _, err = run(["bench", "--quick"])
    assert status == 1
    assert one_line(err) == ("error: armkit bench is not available in this build "
                             "(armkit.bench has no bench_command)")
    with pytest.raises(cli._Unavailable, match="module armkit.no_such_module is missing"):
        cli._optional("armkit.no_such_module", "f", "armkit x")


# -- the output directory ---------------------------------------------------------------------
@pytest.mark.parametrize("target", ["spec.toml", ".", "notes"])
def test_output_that_must_not_be_replaced(tmp_path, monkeypatch, target):
    pytest.importorskip("armkit.kinds.dynamics.solve")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "spec.toml").write_text(GOOD, encoding="utf-8")
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "mine.txt").write_text("keep me", encoding="utf-8")
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    status, _, err = run(["solve", "spec.toml", "-o", target])
    assert status == 2
    assert "refusing" in one_line(err) or "not a directory" in err
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before
    assert (tmp_path / "spec.toml").read_text(encoding="utf-8") == GOOD


# -- a real process -----------------------------------------------------------------------------
def test_python_m_armkit_bad_spec(tmp_path):
    (tmp_path / "bad.toml").write_text('armkit = 1\nkind = "dynamics"\n[robot\n', "utf-8")
    env = dict(os.environ, ARMKIT_DEBUG="")
    proc = subprocess.run([sys.executable, "-m", "armkit", "check", "bad.toml"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 2 and proc.stdout == ""
    assert one_line(proc.stderr).startswith("error: bad.toml:3: invalid TOML")
    assert not any(Path(tmp_path).glob(".armkit-*"))


# -- interrupted solves leave DIR as it was -------------------------------------------------
@pytest.fixture
def interrupting_kind(monkeypatch):
    """Route ``dynamics`` to a kind whose solve writes a figure, then is interrupted."""
    import armkit.kinds as problems

    module = types.ModuleType("armkit_test_interrupting_kind")

    def solve(spec, context):
        (context.figures_dir / "half.svg").write_text("<svg/>", encoding="utf-8")
        raise KeyboardInterrupt

    module.KIND = problems.Kind("dynamics", (), read=lambda spec: spec, solve=solve)
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(problems.KIND_PACKAGES, "dynamics", module.__name__)


@pytest.mark.parametrize("existing", [False, True])
def test_interrupted_solve_leaves_no_half_written_output(interrupting_kind, tmp_path,
                                                         monkeypatch, existing):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a.toml").write_text(GOOD, encoding="utf-8")
    if existing:  # an earlier armkit output stays exactly as it was
        (tmp_path / "OUT").mkdir()
        (tmp_path / "OUT" / "results.json").write_text('{"old": true}\n', encoding="utf-8")
        write_manifest(tmp_path / "OUT", "0.2.0")
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    status, _, err = run(["solve", "a.toml", "-o", "OUT"])
    assert status == 130 and err.splitlines()[-1] == "error: interrupted"
    assert "Traceback" not in err
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) == before
    if existing:
        assert (tmp_path / "OUT" / "results.json").read_text("utf-8") == '{"old": true}\n'


def test_bare_armkit_prints_the_usage_with_one_example_per_command():
    status, out, err = run([])
    assert status == 0 and err == ""
    assert out.startswith("usage: armkit")
    for command in ("solve", "list", "check", "sweep", "bench"):
        assert f"\n  armkit {command}" in out, command
    assert "DESIGN" not in out


def test_every_option_and_command_has_help_text():
    import argparse

    parser = cli.build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in [("armkit", parser), *commands.choices.items()]:
        assert sub.description, name
        for action in sub._actions:
            assert action.help, (name, action.dest)
        if sub is not parser:
            assert sub.epilog and sub.epilog.startswith("example: armkit"), name


def test_version():
    status, out, _ = run(["--version"])
    assert status == 0 and out.strip() == f"armkit {armkit.__version__}"


def _fresh_python(code: str) -> str:
    """Return what ``code`` prints in a new Python process."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True).stdout


def test_importing_armkit_loads_no_sympy_numpy_or_matplotlib_until_used():
    code = ("import sys, armkit; heavy = {'sympy', 'numpy', 'matplotlib'}; "
            "print(sorted(heavy & set(sys.modules))); "
            "print(armkit.solve.__name__, armkit.Robot.__name__, armkit.notebook.__name__); "
            "print('sympy' in sys.modules, 'load_spec' in dir(armkit))")
    assert _fresh_python(code).splitlines() == ["[]", "solve_spec Robot armkit.notebook",
                                                "True True"]


def test_a_result_displays_itself_without_importing_the_notebook_package_first():
    code = ("import sys, armkit.results as r; "
            "p = r.ProblemResult(id='a', kind='dynamics', title='t', spec='s'); "
            "assert 'armkit.notebook' not in sys.modules; html = p._repr_html_(); "
            "print('armkit.notebook' in sys.modules, html is not None and '<' in html)")
    assert _fresh_python(code).split() == ["True", "True"]
