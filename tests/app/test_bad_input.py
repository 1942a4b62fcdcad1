"""Hostile and malformed input through the real command line (issue 10).

Each case is one spec (or file) given to ``armkit check`` and to ``armkit solve -o OUT``:
both must exit 2 with exactly one line ``error: FILE:LINE: ...`` on stderr naming what is
wrong and what is expected, print no traceback, run nothing, and leave no ``OUT``.

The cases and the messages armkit gives are listed in ``docs/bad-input.md``; regenerate
it with ``python tests/app/test_bad_input.py --write`` (a test checks that it is current).
"""

from __future__ import annotations

import contextlib
import importlib
import io
import json
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import tomllib
from hypothesis import given, settings
from hypothesis import strategies as st

from armkit.cli import main

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "bad-input.md"

HEAD = 'armkit = 1\nkind = "dynamics"\ntitle = "bad"\n'
ARM = HEAD + '[[robot.planar]]\njoint = "R"\nlength = 1.0\nmass = 2.0\ninertia = 0.1\n'
#            lines 1-3                4               5            6             7           8
DH = HEAD + ('[[robot.dh]]\njoint = "R"\na = 1\nalpha = 0\nd = 0\nmass = 1\n'
             'com = [0, 0, 0]\n')
#            4              5          6     7         8     9        10


@dataclass(frozen=True)
class Case:
    """One bad input: its file content, the line and the message pattern expected."""

    id: str
    group: str
    content: str | bytes | None  # None: the file is made by ``make`` (or missing)
    pattern: str
    line: int | None  # None: no line (a file-level error); 0: any line of a built-in spec
    needs: str | None = None  # a module that must be importable (a kind landing later)
    name: str = "bad.toml"
    shown: str = ""  # how docs/bad-input.md shows the input (default: from the content)
    known_bug: str = ""  # not refused yet: the test is an xfail naming the module to fix


def _builtin(name: str, old: str, new: str) -> str | None:
    """Return a built-in exam spec with the line ``old`` replaced by ``new`` (None if absent)."""
    path = ROOT / "src" / "armkit" / "problems" / "builtin" / "exam-2020-09-11" / f"{name}.toml"
    text = path.read_text(encoding="utf-8") if path.is_file() else ""
    if old not in text:
        BUILTIN_CHANGED.append(f"{name}: {old!r}")
        return None
    return text.replace(old, new, 1)


BUILTIN_CHANGED: list[str] = []  # cases dropped because their built-in spec changed


def _exprs(value: str) -> str:
    """Return the arm spec with its link length replaced by an expression."""
    return ARM.replace("length = 1.0", f"length = {value}")


CASES = [
    # -- the file itself --------------------------------------------------------------------
    Case("empty-file", "file", "", r"empty spec \(expected at least 'armkit = 1'", 1),
    Case("only-comments", "file", "# nothing here\n\n", "empty spec", 1),
    Case("missing-file", "file", None, "no such file or built-in problem", None,
         name="missing.toml"),
    Case("directory", "file", None, r"is a directory \(expected a TOML spec file\)", None,
         name="adir"),
    Case("non-utf8", "file", HEAD.encode() + b'statement = "caf\xe9"\n',
         r"not UTF-8 text \(expected UTF-8, got byte 0xe9", 4,
         shown='statement = "café" saved as Latin-1'),
    Case("utf16", "file", HEAD.encode("utf-16"), r"UTF-16 text \(expected UTF-8\)", 1,
         shown="lines 1-3 saved as UTF-16"),
    Case("nul-byte", "file", HEAD + 'title2 = "a\x00b"\n',
         r"NUL bytes \(expected a text file\)", 4),
    Case("huge-file", "file", HEAD + "# " + "x" * 1_000_100 + "\n",
         r"file too large \(expected a spec of at most 1000000 bytes\)", None),
    # -- TOML syntax --------------------------------------------------------------------------
    Case("toml-unclosed-header", "toml", HEAD + "[robot\n", "invalid TOML: .* at column", 4),
    Case("toml-missing-value", "toml", HEAD + "l1 =\n", "invalid TOML: Invalid value", 4),
    Case("toml-unterminated-string", "toml", HEAD + 'statement = "abc\n',
         r"invalid TOML: unterminated string \(a \"...\" string must end on its line", 4),
    Case("toml-duplicate-key", "toml", HEAD + 'title = "again"\n',
         r"invalid TOML: Cannot overwrite a value \(title is defined twice\)", 4),
    Case("toml-huge-integer", "toml", HEAD + "[params]\nl1 = " + "9" * 5000 + "\n",
         r"invalid TOML: number with too many digits \(expected at most 4300\)", 5),
    Case("toml-deep-nesting", "toml", HEAD + "x = " + "[" * 3000 + "]" * 3000 + "\n",
         r"nesting too deep \(expected at most 12 levels", None),
    Case("toml-nesting-over-limit", "toml", HEAD + "x = " + "[" * 20 + "]" * 20 + "\n",
         r"nesting too deep \(expected at most 12 levels", 4),
    # -- armkit and kind ----------------------------------------------------------------------
    Case("missing-armkit", "header", 'kind = "dynamics"\n', r"missing 'armkit = 1'", 1),
    Case("armkit-version-2", "header", 'armkit = 2\nkind = "dynamics"\n',
         r"unsupported spec format version \(expected armkit = 1, got an integer 2\)", 1),
    Case("armkit-version-string", "header", 'armkit = "1"\nkind = "dynamics"\n',
         r"expected armkit = 1, got a string '1'", 1),
    Case("missing-kind", "header", "armkit = 1\n", r"missing 'kind' \(expected one of: dynamics",
         1),
    Case("unknown-kind", "header", 'armkit = 1\nkind = "dynamcs"\n',
         r"unknown kind 'dynamcs' \(did you mean 'dynamics'\?\) \(expected one of", 2),
    Case("kind-not-a-string", "header", "armkit = 1\nkind = 3\n",
         r"kind must be a string \(expected one of: dynamics.*\), got an integer 3", 2),
    Case("kind-key-misspelled", "header", 'armkit = 1\nkidn = "dynamics"\n',
         r"unknown top-level key 'kidn' \(did you mean 'kind'\?\)", 2),
    # -- unknown keys ---------------------------------------------------------------------------
    Case("unknown-section", "keys", ARM + "[evalute]\nq = [0]\n",
         r"unknown top-level key 'evalute' \(did you mean 'evaluate'\?\) \(expected one of", 9),
    Case("section-of-another-kind", "keys", ARM + "[camera]\nfocal = 1\n",
         r"\[camera\] is not read by kind 'dynamics' \(it belongs to interaction-matrix", 9),
    Case("unknown-key-in-evaluate", "keys", ARM + "[evaluate]\nqq = [0]\n",
         r"unknown key 'qq' in \[evaluate\] \(did you mean 'q'\?\)", 10,
         needs="armkit.kinds.dynamics.solve"),
    Case("unknown-key-in-robot-row", "keys", ARM.replace("length =", "lenght ="),
         r"unknown key 'lenght' in \[\[robot.planar\]\] row 1 \(did you mean 'length'\?\)", 6,
         needs="armkit.kinds.dynamics.solve"),
    # -- robot forms ----------------------------------------------------------------------------
    Case("two-robot-forms", "robot", ARM + '[[robot.dh]]\njoint = "R"\na = 1\n',
         r"\[robot\] needs exactly one of \[\[robot.planar\]\], \[\[robot.dh\]\], "
         r"\[\[robot.bodies\]\]", 9, needs="armkit.kinds.dynamics.solve"),
    Case("no-robot-form", "robot", HEAD + "[robot]\ngravity = [0, -9.81]\n",
         r"needs exactly one of .*got none", 4, needs="armkit.kinds.dynamics.solve"),
    Case("robot-not-a-table", "robot", HEAD + "robot = 3\n", r"\[robot\] must be a table", 4,
         needs="armkit.kinds.dynamics.solve"),
    # -- types and dimensions -------------------------------------------------------------------
    Case("length-boolean", "types", _exprs("true"),
         r"length must be a number or an expression, got a boolean", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("mass-array", "types", ARM.replace("mass = 2.0", "mass = [1, 2]"),
         r"mass must be a number or an expression string, got an array", 7,
         needs="armkit.kinds.dynamics.solve"),
    Case("joint-unknown", "types", ARM.replace('joint = "R"', 'joint = "X"'),
         r"joint must be one of 'R', 'P', got 'X'", 5, needs="armkit.kinds.dynamics.solve"),
    Case("q-wrong-length", "dimensions", ARM + "[evaluate]\nq = [0, 1, 2]\n",
         r"q must have 1 entry, got 3", 10, needs="armkit.kinds.dynamics.solve"),
    Case("gravity-wrong-length", "dimensions",
         ARM.replace("[[robot.planar]]", "[robot]\ngravity = [0, 0, -9.81]\n[[robot.planar]]"),
         r"gravity must have 2 entries, got 3", 5, needs="armkit.kinds.dynamics.solve"),
    Case("dh-inertia-wrong-shape", "dimensions", DH + "inertia = [[1, 0], [0, 1]]\n",
         r"inertia must be .*3x3", 11, needs="armkit.kinds.dynamics.solve"),
    Case("params-not-a-number", "params", ARM + "[params]\nl1 = [1, 2]\n",
         r"\[params\] l1 must be a number \(or a constant expression such as \"pi/6\"\), got "
         "an array", 10),
    Case("params-infinite", "params", ARM + "[params]\nl1 = inf\n",
         r"\[params\] l1 must be a finite number", 10),
    Case("symbols-not-a-list", "params", HEAD + 'symbols = "m1"\n',
         r"'symbols' must be an array of names", 4),
    # -- non-physical values --------------------------------------------------------------------
    Case("negative-mass", "physics", ARM.replace("mass = 2.0", "mass = -1"),
         r"mass must be >= 0, got -1", 7, needs="armkit.kinds.dynamics.solve"),
    Case("negative-mass-via-params", "physics",
         ARM.replace("mass = 2.0", 'mass = "m1"') + "[params]\nm1 = -2.0\n",
         r"mass must be >= 0, got -2", 7, needs="armkit.kinds.dynamics.solve"),
    Case("negative-length", "physics", _exprs("-0.5"), r"length must be >= 0, got -0.5", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("negative-planar-inertia", "physics", ARM.replace("inertia = 0.1", "inertia = -0.1"),
         r"inertia must be >= 0", 8, needs="armkit.kinds.dynamics.solve"),
    Case("inertia-not-psd", "physics",
         DH + "inertia = [[1, 0, 0], [0, -1, 0], [0, 0, 1]]\n",
         r"inertia tensor must be positive semidefinite", 11, needs="armkit.kinds.dynamics.solve"),
    Case("inertia-not-symmetric", "physics",
         DH + "inertia = [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]\n",
         r"inertia tensor must be symmetric", 11, needs="armkit.kinds.dynamics.solve"),
    Case("negative-motor-inertia", "physics", DH + "motor_inertia = -0.01\n",
         r"motor_inertia must be >= 0, got -0.01", 11, needs="armkit.kinds.dynamics.solve"),
    Case("coulomb-three-values", "physics", DH + "coulomb = [0.1, -0.1, 0]\n",
         r"coulomb must be F_s or \[F_s\+, F_s-\]", 11, needs="armkit.kinds.dynamics.solve"),
    Case("positive-symbol-negative-value", "physics",
         HEAD + 'positive = ["m1"]\n[params]\nm1 = -1\n',
         r"\[params\] m1 is declared positive, got -1", 6),
    # -- symbols --------------------------------------------------------------------------------
    Case("undeclared-symbol", "symbols", _exprs('"l9"'),
         r"unknown name 'l9' \(expected a declared symbol: none; declare symbols in \[params\]",
         6, needs="armkit.kinds.dynamics.solve"),
    Case("undeclared-symbol-did-you-mean", "symbols",
         _exprs('"lenght1"') + "[params]\nlength1 = 1.0\n",
         r"unknown name 'lenght1' \(did you mean 'length1'\?\)", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("reserved-symbol-name", "symbols", ARM + "[params]\nq1 = 1.0\n",
         r"symbol name 'q1' is reserved", 10),
    Case("invalid-symbol-name", "symbols", HEAD + 'symbols = ["1x"]\n',
         r"symbol name '1x' is not a valid name \(expected letters", 4),
    Case("symbol-declared-twice", "symbols", HEAD + 'symbols = ["m1"]\npositive = ["m1"]\n',
         r"symbol 'm1' declared twice", 5),
    # -- code execution attempts ----------------------------------------------------------------
    Case("expr-import", "code", _exprs("\"__import__('os').system('touch PWNED')\""),
         r"string literals are not allowed|names may not start with '_'", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("expr-dunder", "code", _exprs('"__class__"'), r"names may not start with '_'", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("expr-attribute", "code", _exprs('"pi.evalf"'), r"attribute access is not allowed", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("expr-lambda", "code", _exprs('"lambda x: x"'), r"character ':' is not allowed", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("expr-string-literal", "code", _exprs("\"'1'\""), r"string literals are not allowed",
         6, needs="armkit.kinds.dynamics.solve"),
    Case("expr-call-builtin", "code", _exprs('"open(pi)"'),
         r"'open' is not a function \(functions: abs", 6, needs="armkit.kinds.dynamics.solve"),
    Case("expr-subscript", "code", _exprs('"pi[0]"'), r"character '\[' is not allowed", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("params-expression-import", "code", ARM + "[params]\nl1 = \"__import__('os')\"\n",
         r"\[params\] l1 .*(string literals|names may not start)", 10),
    # -- time and memory exhaustion -------------------------------------------------------------
    Case("expr-huge-power", "exhaustion", _exprs('"9^9^9"'), r"exponent too large", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("expr-huge-number", "exhaustion", _exprs('"10^64*10^64*10^64*10^64*10^64"'),
         r"number too large", 6, needs="armkit.kinds.dynamics.solve"),
    Case("expr-exp-tower", "exhaustion", _exprs('"exp(exp(exp(10)))"'), r"number too large",
         6, needs="armkit.kinds.dynamics.solve"),
    Case("expr-deep-nesting", "exhaustion", _exprs('"' + "(" * 200 + "1" + ")" * 200 + '"'),
         r"nesting deeper than 60 levels", 6, needs="armkit.kinds.dynamics.solve"),
    Case("expr-very-long", "exhaustion", _exprs('"' + "+".join(["1"] * 3000) + '"'),
         r"expression too long \(expected at most 4000 characters, got 5999\)", 6,
         needs="armkit.kinds.dynamics.solve"),
    Case("expr-expansion-blowup", "exhaustion",
         _exprs('"(l1+l2+l3+l4)^64"') + "[params]\nl1 = 1\nl2 = 1\nl3 = 1\nl4 = 1\n",
         r"expanding it would give more than 10000 terms", 6, needs="armkit.kinds.dynamics.solve"),
    Case("number-literal-too-large", "exhaustion", _exprs('"1e999999"'), r"number out of range",
         6, needs="armkit.kinds.dynamics.solve"),
    # -- the kinds' own sections (on the built-in exam specs) ---------------------------------
    Case("ex1-negative-obstacle-radius", "kinds",
         _builtin("ex1", 'radius = ["0.1*L", "L/4"]', 'radius = ["-0.1*L", "L/4"]'),
         r"radius", 0, needs="armkit.kinds.obstacle_avoidance.solve",
         shown='built-in ex1 with [obstacle] radius = ["-0.1*L", "L/4"]'),
    Case("ex1-unknown-controller", "kinds", _builtin("ex1", 'name = "switching"',
                                                     'name = "swiching"'),
         r"did you mean 'switching'", 0, needs="armkit.kinds.obstacle_avoidance.solve",
         shown='built-in ex1 with [[controllers]] name = "swiching"'),
    Case("ex2-too-many-points", "kinds", _builtin("ex2", "points = 3\n", "points = 300\n"),
         r"points must be <= 12, got 300", 0, needs="armkit.kinds.interaction_matrix.solve",
         shown="built-in ex2 with [features] points = 300"),
    Case("ex2-candidate-code", "kinds",
         _builtin("ex2", '["v1 + v2 + v3", "u1 + u2 + u3", 0, 0, 0,',
                  '["v1.__class__", "u1 + u2 + u3", 0, 0, 0,'),
         r"attribute access is not allowed", 0, needs="armkit.kinds.interaction_matrix.solve",
         shown='built-in ex2 with a candidate entry "v1.__class__"'),
    Case("ex3-q-wrong-length", "kinds", _builtin("ex3", "q = [0, 3]", "q = [0, 3, 1]"),
         r"q must have 2 entries, got 3", 0, needs="armkit.kinds.cartesian_inertia.solve",
         shown="built-in ex3 with [evaluate] q = [0, 3, 1]"),
    Case("ex4-constraint-undeclared", "kinds",
         _builtin("ex4", 'h = ["q1 + q2 + q3 - pi/2",', 'h = ["q1 + q2 + q3 - pie/2",'),
         r"unknown name 'pie' \(did you mean 'pi'\?\)", 0,
         needs="armkit.kinds.constrained_dynamics.solve",
         shown='built-in ex4 with [constraints] h[0] = "q1 + q2 + q3 - pie/2"'),
    Case("ex5-trajectory-in-x", "kinds",
         _builtin("ex5", 'qd = ["pi/2 + 3*sin(pi*t/2)"', 'qd = ["pi/2 + 3*sin(pi*x/2)"'),
         r"unknown name 'x'", 0, needs="armkit.kinds.tracking_comparison.solve",
         shown='built-in ex5 with [trajectory] qd[0] = "pi/2 + 3*sin(pi*x/2)"'),
    Case("simulation-too-many-steps", "exhaustion",
         _builtin("ex5", "dt = 0.001", "dt = 1e-12"),
         r"T/dt = .* steps is too many", 0, needs="armkit.kinds.tracking_comparison.solve",
         shown="built-in ex5 with [simulate] dt = 1e-12"),
    Case("constrained-simulation-too-many-steps", "exhaustion",
         _builtin("ex4", "dt = 0.005", "dt = 1e-12"), r"dt|steps", 0,
         shown="built-in ex4 with [simulate] dt = 1e-12",
         needs="armkit.kinds.constrained_dynamics.solve"),
    Case("sweep-too-many-episodes", "exhaustion",
         _builtin("ex1", "solve_episodes = 600", "solve_episodes = 1000000000000"),
         r"solve_episodes", 0, needs="armkit.kinds.obstacle_avoidance.solve",
         shown="built-in ex1 with [sweep] solve_episodes = 1e12"),
    Case("tracking-gains-too-stiff", "exhaustion",
         _builtin("ex5", "Kp = 100\nKd = 20", "Kp = 1e12\nKd = 1e6"),
         r"gains|stiff|steps", 0, needs="armkit.kinds.tracking_comparison.solve",
         shown="built-in ex5 with [gains] Kp = 1e12, Kd = 1e6"),
]
CASES = [c for c in CASES if c.content is not None or c.id in ("missing-file", "directory")]


def _make(case: Case, folder: Path) -> None:
    if case.id == "directory":
        (folder / case.name).mkdir()
    elif case.content is not None:
        data = case.content if isinstance(case.content, bytes) else case.content.encode()
        (folder / case.name).write_bytes(data)


def run(argv: list[str]) -> tuple[int, str, str]:
    """Run ``armkit argv`` in-process; return (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


def _available(module: str | None) -> bool:
    if module is None:
        return True
    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True


def _one_error_line(case: Case, stderr: str) -> str:
    lines = stderr.splitlines()
    assert len(lines) == 1, f"expected one error line, got:\n{stderr}"
    if case.line == 0:  # a line of a built-in spec: any line, but one
        assert re.match(rf"error: {re.escape(case.name)}:\d+: ", lines[0]), lines[0]
    else:
        where = f"{case.name}:{case.line}: " if case.line else f"{case.name}: "
        assert lines[0].startswith(f"error: {where}"), lines[0]
    assert re.search(case.pattern, lines[0]), (case.pattern, lines[0])
    assert "Traceback" not in stderr
    return lines[0]


def _param(case: Case):
    marks = [pytest.mark.xfail(reason=f"known bug: {case.known_bug}", strict=False)] if (
        case.known_bug) else []
    return pytest.param(case, id=case.id, marks=marks)


@pytest.mark.parametrize("case", [_param(c) for c in CASES])
def test_bad_input(case: Case, tmp_path, monkeypatch):
    if case.needs:
        pytest.importorskip(case.needs)
    monkeypatch.chdir(tmp_path)
    _make(case, tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())

    status, out, err = run(["check", case.name])
    assert status == 2, (status, out, err)
    assert out == ""
    _one_error_line(case, err)

    status, out, err = run(["solve", case.name, "-o", "OUT"])
    assert status == 2, (status, out, err)
    _one_error_line(case, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no OUT, no staging, no PWNED


def test_several_files_get_every_error_one_line_each(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    names = []
    for case in CASES[:3] + CASES[14:18]:
        folder = tmp_path / case.id
        folder.mkdir()
        _make(case, folder)
        names.append(f"{case.id}/{case.name}")
    status, out, err = run(["check", *names])
    assert status == 2
    assert len(err.splitlines()) == len(names)
    assert all(line.startswith("error: ") for line in err.splitlines())
    assert {line.split(":")[1].strip() for line in err.splitlines()} == set(names)


def test_a_bom_is_accepted(tmp_path, monkeypatch):
    """A UTF-8 byte-order mark (as some editors write) is not an error."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + b'armkit = 1\nkind = "dynamics"\n[x]\n')
    status, _, err = run(["check", "bom.toml"])
    assert status == 2 and err.startswith("error: bom.toml:3: unknown top-level key 'x'")


@contextlib.contextmanager
def strict_sympify():
    """Make ``sympy.sympify`` (and ``sympy.S``) refuse text while the block runs.

    User text must only ever reach armkit's own parser.
    """
    import sympy

    real = sympy.sympify

    def strict(value, *args, **kwargs):
        caller = sys._getframe(1).f_globals.get("__name__", "")
        if isinstance(value, str) and caller.startswith("armkit"):  # not SymPy's own imports
            raise AssertionError(f"sympify called by {caller} on text {value!r}")
        return real(value, *args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sympy, "sympify", strict)
        yield


def test_user_text_never_reaches_sympify(tmp_path, monkeypatch):
    """Every expression case again with ``sympy.sympify`` refusing strings."""
    monkeypatch.chdir(tmp_path)
    for case in CASES:
        if case.group in ("code", "exhaustion", "symbols") and _available(case.needs) and (
                not case.known_bug):
            _make(case, tmp_path)
            with strict_sympify():
                status, _, err = run(["check", case.name])
            assert status == 2 and "sympify called" not in err, err


# -------------------------------------------------------------------------------------------
# docs/bad-input.md
# -------------------------------------------------------------------------------------------
def collect_messages(folder: Path) -> list[tuple[Case, str]]:
    """Run every case in ``folder``; return each with the error line armkit printed."""
    rows = []
    cwd = os.getcwd()
    try:
        for case in CASES:
            work = folder / case.id
            work.mkdir()
            os.chdir(work)
            _make(case, work)
            status, _, err = run(["check", case.name])
            message = err.strip() if _available(case.needs) else ""
            if case.line == 0:  # a built-in spec's line moves when the spec is edited
                message = re.sub(rf"^error: {re.escape(case.name)}:\d+:",
                                 f"error: {case.name}:LINE:", message)
            rows.append((case, message))
    finally:
        os.chdir(cwd)
    return rows


def _shown_input(case: Case) -> str:
    if case.shown:
        return case.shown
    if case.content is None:
        return "(a directory)" if case.id == "directory" else "(no such file)"
    if isinstance(case.content, bytes):
        text = case.content.decode("utf-8", errors="backslashreplace")
    else:
        text = case.content
    for base in (ARM, DH, HEAD):
        base_lines = base.splitlines()
        if text.startswith(HEAD) and sum(b in text.splitlines() for b in base_lines) >= len(
                base_lines) - 1:
            prefix = {ARM: "(arm) ", DH: "(dh arm) ", HEAD: ""}[base]
            text = prefix + "\n".join(t for t in text.splitlines() if t not in base_lines)
            break
    text = text.replace("\n", " ⏎ ").strip()
    text = re.sub(r"(.)\1{30,}", lambda m: f"{m.group(1) * 5}… ({len(m.group())}×)", text)
    text = text if len(text) <= 90 else text[:87] + "..."
    return text.replace("|", "\\|").replace("\x00", "\\0")


def render_doc(rows: list[tuple[Case, str]]) -> str:
    """Return the Markdown list of every bad-input case with its message."""
    lines = [
        "# Bad input: every case and armkit's message",
        "",
        "Generated by `python tests/app/test_bad_input.py --write` from the cases of",
        "`tests/app/test_bad_input.py` (a test keeps this file current). Each case is run as",
        "`armkit check bad.toml` and `armkit solve bad.toml -o OUT`: both exit with status 2,",
        "print exactly the one line shown on stderr, no traceback, execute nothing and leave",
        "no `OUT`. The input column shows what each case adds to or changes in a valid base",
        "spec: lines 1–3 `armkit = 1`, `kind = \"dynamics\"`, `title = \"bad\"`; *(arm)* adds one",
        "`[[robot.planar]]` row (lines 4–8: `joint = \"R\"`, `length = 1.0`, `mass = 2.0`,",
        "`inertia = 0.1`), *(dh arm)* one `[[robot.dh]]` row (lines 4–10). ⏎ marks a line",
        "break.",
        "",
    ]
    group = None
    for case, message in rows:
        if case.known_bug:
            continue
        if case.group != group:
            group = case.group
            lines += ["", f"## {group}", "", "| case | input | message |", "|---|---|---|"]
        shown = message.replace("|", "\\|") or f"(needs {case.needs})"
        lines.append(f"| {case.id} | `{_shown_input(case)}` | `{shown}` |")
    bugs = [case for case, _ in rows if case.known_bug]
    if bugs:
        lines += ["", "## not refused yet (known bugs, xfail tests)", "",
                  "These inputs are accepted by `armkit check`, and `armkit solve` would run for",
                  "hours; each is an xfail test that passes once its module refuses it.", "",
                  "| case | input | to fix |", "|---|---|---|"]
        lines += [f"| {c.id} | `{_shown_input(c)}` | {c.known_bug} |" for c in bugs]
    return "\n".join(lines) + "\n"


def test_doc_lists_every_case_with_its_current_message(tmp_path):
    if not all(_available(c.needs) for c in CASES):
        pytest.skip("a kind module is missing: the doc is generated with all of them")
    if BUILTIN_CHANGED:
        pytest.skip(f"a built-in spec changed ({'; '.join(BUILTIN_CHANGED)}): update its "
                    "cases, then run python tests/app/test_bad_input.py --write")
    expected = render_doc(collect_messages(tmp_path))
    assert DOC.is_file(), "run: python tests/app/test_bad_input.py --write"
    assert DOC.read_text(encoding="utf-8") == expected, (
        "docs/bad-input.md is out of date: run python tests/app/test_bad_input.py --write")


if __name__ == "__main__":  # pragma: no cover - maintenance script
    import tempfile

    if "--write" not in sys.argv:
        sys.exit("usage: python tests/app/test_bad_input.py --write")
    with tempfile.TemporaryDirectory() as folder:
        DOC.write_text(render_doc(collect_messages(Path(folder))), encoding="utf-8")
    print(f"wrote {DOC}")


# -------------------------------------------------------------------------------------------
# fuzzing the spec structure: mutated built-in specs give SpecError or pass, nothing else
# -------------------------------------------------------------------------------------------
def toml_text(data: dict) -> str:
    """Write ``data`` as TOML: one ``key = value`` line per top-level key, inline tables."""

    def value(v) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return "nan" if v != v else ("inf" if v == float("inf") else (
                "-inf" if v == float("-inf") else repr(v)))
        if isinstance(v, int):
            return str(v)
        if isinstance(v, str):
            return json.dumps(v, ensure_ascii=False)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return "{" + ", ".join(f"{json.dumps(str(k))} = {value(x)}" for k, x in v.items()) + "}"

    return "".join(f"{json.dumps(str(k))} = {value(v)}\n" for k, v in data.items())


def _paths(data, prefix=()):
    yield prefix
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _paths(v, prefix + (i,))


def _builtin_data() -> list[dict]:
    from armkit.spec import builtin_sets

    return [tomllib.loads(p.read_text(encoding="utf-8"))
            for paths in builtin_sets().values() for p in paths]


HOSTILE_STRINGS = st.sampled_from([
    "", "x", "q1", "__import__('os')", "9^9^9", "1e999", "exp(exp(exp(9)))", "sqrt(-1)",
    "1/0", "nan", "inf", "R", "P", "points", "(" * 70 + "1" + ")" * 70, "pi/2", "q1.real",
    "lambda: 0", "a" * 5000, "\x00", "1" * 100, "-1", "0", "m1*l1", "t", "sin(t)", "λ",
])
HOSTILE_VALUES = st.one_of(
    HOSTILE_STRINGS, st.integers(-10, 10), st.integers(-2**70, 2**70),
    st.sampled_from([0.0, -1.0, 1e308, float("nan"), float("inf"), -0.5, 1e-320, True, False]),
    st.lists(st.one_of(st.integers(-3, 3), HOSTILE_STRINGS), max_size=4),
    st.lists(st.lists(st.integers(-3, 3), min_size=1, max_size=3), max_size=3),
    st.just({}), st.just([]), st.dictionaries(st.sampled_from(["a", "mass", "q"]),
                                              st.integers(-2, 2), max_size=2),
)


@st.composite
def mutated_specs(draw):
    """Draw a built-in spec with one to three of its values replaced, removed or added to."""
    import copy

    data = copy.deepcopy(draw(st.sampled_from(_builtin_data())))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from([p for p in _paths(data) if p]))
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        action = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if action == "replace":
            parent[path[-1]] = draw(HOSTILE_VALUES)
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.sampled_from(["extra", "mass", "lenght", "q", "kind"]))] = draw(
                HOSTILE_VALUES)
        else:
            parent.append(draw(HOSTILE_VALUES))
        if not data:
            break
    return toml_text(data)


@settings(max_examples=max(20, settings.default.max_examples // 3))  # a third of the profile's
@given(mutated_specs())
def test_mutated_builtin_specs_give_spec_errors_or_pass(text):
    """Every kind's ``read`` answers hostile specs with a located SpecError, never a crash.

    A crash is what the command line would report as an internal failure (exit 1).
    """
    from armkit.errors import SpecError
    from armkit.kinds import get_kind
    from armkit.spec.document import parse_spec

    try:
        with strict_sympify():
            spec = parse_spec(text, "fuzz.toml")
            get_kind(spec.kind).read(spec)
    except SpecError as exc:
        assert exc.source == "fuzz.toml"
        assert "\n" not in exc.located() or "\n" in text
