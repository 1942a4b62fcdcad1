"""Spec loading (armkit.spec.document, armkit.spec.table, armkit.spec.lines).

The line table is checked against an independent route: random documents are written
in every TOML form (headers, dotted keys, inline tables, arrays of tables, multi-line
arrays and strings holding decoy ``key = value`` lines), the writer records on which
line it put each key and entry, and the scanner must find the same lines.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp
import tomllib
from hypothesis import given, settings
from hypothesis import strategies as st

from armkit.errors import PhysicalValueError, SpecError
from armkit.spec.document import (
    COMMON_KEYS,
    KIND_SECTIONS,
    KINDS,
    Spec,
    Table,
    load_spec,
    parse_spec,
    robot_form,
)
from armkit.spec.lines import line_table, scan

HEAD = 'armkit = 1\nkind = "dynamics"\n'


def spec(body: str, head: str = HEAD) -> Spec:
    return parse_spec(head + body, "t.toml")


# -------------------------------------------------------------------------------------------
# line table: written forms, and a hypothesis writer that records where it writes
# -------------------------------------------------------------------------------------------
def test_line_table_forms():
    text = (
        'a = 1\n'                                  # 1
        'b.c.d = "x"   # comment with = sign\n'    # 2
        "s = '''\n"                                # 3
        "[decoy]\n"                                # 4
        "e = 2'''\n"                               # 5
        'm = [\n'                                  # 6
        '  [1, 2],  # ] and " in a comment\n'      # 7
        '  [3, 4],\n'                              # 8
        ']\n'                                      # 9
        'it = { p = 1, q = { r = [5,\n'            # 10
        '  6] } }\n'                               # 11
        '[t]\n'                                    # 12
        '"quoted key" = 1\n'                       # 13
        '[[rows]]\n'                               # 14
        'x = 1\n'                                  # 15
        '[[rows]]\n'                               # 16
        'x = 2\n'                                  # 17
        '[rows.sub]\n'                             # 18
        'y = 3\n'                                  # 19
    )
    tomllib.loads(text)
    lines = line_table(text)
    assert lines[("a",)] == 1 and lines[("b", "c", "d")] == 2 and lines[("b",)] == 2
    assert lines[("s",)] == 3 and ("decoy",) not in lines and ("e",) not in lines
    assert lines[("m", 0)] == 7 and lines[("m", 1)] == 8 and lines[("m", 1, 1)] == 8
    assert lines[("it", "q", "r", 1)] == 11 and lines[("it", "p")] == 10
    assert lines[("t", "quoted key")] == 13
    assert lines[("rows",)] == 14 and lines[("rows", 0, "x")] == 15
    assert lines[("rows", 1, "x")] == 17 and lines[("rows", 1, "sub", "y")] == 19


def test_line_table_crlf_and_duplicates():
    lines, duplicates = scan("a = 1\r\n[t]\r\nb = [1,\r\n 2]\r\na = 3\r\n")
    assert lines[("t", "b", 1)] == 4 and lines[("t", "a")] == 5 and not duplicates
    assert scan("a = 1\nb = 2\na = 3\n")[1] == [(("a",), 3)]


@pytest.mark.parametrize("text", ['a = "unterminated', "[[", "a = [1, 2", "= 1", "a = {b = 1",
                                  "x" * 10_000, "a = " + "[" * 5000])
def test_line_table_never_raises(text):
    assert isinstance(line_table(text), dict)


NAMES = st.from_regex(r"[a-z][a-z0-9_]{0,5}", fullmatch=True)
TEXT = st.text(st.characters(min_codepoint=32, max_codepoint=0x2FF, exclude_characters="\x7f"),
               max_size=12)
DECOY = st.sampled_from(["", "\n[decoy]\nk = 1\n", "\nz = [\n", "\n# not a comment\n"])


class Writer:
    """Writes TOML and records the line of each key and array entry it writes."""

    def __init__(self, draw):
        self.draw, self.text, self.lines = draw, "", {}

    @property
    def line(self) -> int:
        return self.text.count("\n") + 1

    def write(self, text: str) -> None:
        self.text += text

    def string(self, value: str) -> None:
        form = self.draw(st.sampled_from(["basic", "literal", "multi", "multiliteral"]))
        if form == "literal" and "'" not in value:
            self.write(f"'{value}'")
        elif form in ("multi", "multiliteral"):
            decoy = self.draw(DECOY)
            if form == "multiliteral" and "'" not in value:
                self.write(f"'''{value}{decoy}'''")
            else:
                body = (value + decoy).replace("\\", "\\\\").replace('"', '\\"')
                self.write(f'"""{body}"""')
        else:
            self.write(json.dumps(value, ensure_ascii=False))

    def value(self, value, path: tuple) -> None:
        if isinstance(value, str):
            self.string(value)
        elif isinstance(value, bool):
            self.write("true" if value else "false")
        elif isinstance(value, (int, float)):
            self.write(repr(value))
        elif isinstance(value, list):
            multi = self.draw(st.booleans())
            self.write("[")
            for i, item in enumerate(value):
                self.write("\n  " if multi else (" " if i else ""))
                if multi and self.draw(st.booleans()):
                    self.write("# a comment with ] and [ and = \n  ")
                self.lines[path + (i,)] = self.line
                self.value(item, path + (i,))
                self.write(",")
            self.write("\n]" if multi else "]")
        else:  # an inline table
            self.write("{")
            for i, (key, item) in enumerate(value.items()):
                self.write(", " if i else " ")
                self.lines[path + (key,)] = self.line
                self.write(f"{key} = ")
                self.value(item, path + (key,))
            self.write(" }")

    def pair(self, key: str, value, path: tuple, dotted: tuple = ()) -> None:
        self.lines[path + dotted + (key,)] = self.line
        prefix = "".join(f"{d}." for d in dotted)
        quoted = self.draw(st.booleans())
        self.write(f'{prefix}"{key}" = ' if quoted else f"{prefix}{key} = ")
        self.value(value, path + dotted + (key,))
        self.write(self.draw(st.sampled_from(["\n", "  # trailing = comment\n", "\n\n"])))


SCALARS = st.one_of(st.integers(-10**6, 10**6), st.booleans(), TEXT,
                    st.floats(-1e6, 1e6, allow_nan=False).filter(lambda f: f == f))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=3), st.dictionaries(NAMES, inner, max_size=3)), max_leaves=8)
TABLES = st.dictionaries(NAMES, VALUES, max_size=4)


@st.composite
def documents(draw):
    """Draw a random document, written in random TOML forms, with the lines of its keys."""
    root = draw(TABLES)
    sections = draw(st.dictionaries(NAMES.map(lambda n: "s_" + n), st.one_of(
        TABLES, st.lists(TABLES, min_size=1, max_size=3)), max_size=3))
    writer = Writer(draw)
    for key, value in root.items():
        writer.pair(key, value, ())
    dotted = {k: v for k, v in sections.items()
              if isinstance(v, dict) and v and draw(st.booleans())}
    for name, table in dotted.items():  # s.key = value at the top, before any header
        for key, value in table.items():
            writer.pair(key, value, (), (name,))
    for name, section in sections.items():
        if name in dotted:
            continue
        if isinstance(section, dict):
            writer.lines[(name,)] = writer.line
            writer.write(f"[{name}]\n")
            for key, value in section.items():
                writer.pair(key, value, (name,))
        else:
            for i, row in enumerate(section):
                writer.lines[(name, i)] = writer.line
                writer.write(f"[[ {name} ]]\n")
                for key, value in row.items():
                    writer.pair(key, value, (name, i))
    data = dict(root)
    data.update(sections)
    return writer.text, data, writer.lines


@settings(max_examples=max(20, settings.default.max_examples // 2))
@given(documents())
def test_line_table_finds_where_the_writer_wrote(document):
    text, data, expected = document
    parsed = tomllib.loads(text)  # the writer writes TOML with the keys it recorded
    assert set(parsed) == set(data)
    for path in expected:
        node = parsed
        for key in path:
            node = node[key]
    lines = line_table(text)
    wrong = {path: (line, lines.get(path)) for path, line in expected.items()
             if lines.get(path) != line}
    assert not wrong, text


# -------------------------------------------------------------------------------------------
# parse_spec and load_spec
# -------------------------------------------------------------------------------------------
def test_minimal_spec_and_symbols():
    s = spec('title = "T"\nsymbols = ["a"]\npositive = ["m"]\n[params]\nl1 = 0.5\n'
             'l2 = "sqrt(2)/2"\n')
    assert (s.kind, s.title, s.source) == ("dynamics", "T", "t.toml")
    assert s.symbols["m"].is_positive and s.symbols["a"].is_real
    assert s.params[s.symbols["l2"]] == pytest.approx(math.sqrt(2) / 2)
    assert s.numeric(s.symbols["l1"] * 4) == 2.0


def test_every_kind_has_its_sections():
    assert set(KIND_SECTIONS) == set(KINDS)
    for kind, sections in KIND_SECTIONS.items():
        for section in sections:
            body = f"{section} = {{}}\n" if section != "controllers" else f"{section} = []\n"
            assert spec(body, f'armkit = 1\nkind = "{kind}"\n').kind == kind
    assert "reference" in COMMON_KEYS


def test_bom_and_crlf_are_accepted():
    s = parse_spec("\ufeffarmkit = 1\r\nkind = \"dynamics\"\r\n[params]\r\nl1 = 1\r\n", "w.toml")
    assert s.line_of(("params", "l1")) == 4


def test_load_builtin_and_files(tmp_path):
    path = tmp_path / "a.toml"
    path.write_text(HEAD, encoding="utf-8")
    assert load_spec(path).path == path
    assert load_spec(str(path)).source == str(path)
    with pytest.raises(SpecError, match="no such file"):
        load_spec(tmp_path / "none.toml")
    with pytest.raises(SpecError, match="is a directory"):
        load_spec(tmp_path)
    with pytest.raises(SpecError, match="NUL byte"):
        load_spec("a\x00b")


def test_load_refuses_devices_without_reading_them():
    with pytest.raises(SpecError, match="not a regular file"):
        load_spec("/dev/zero")


def test_builtin_set_name_is_not_a_problem():
    from armkit.spec import DEFAULT_SET, builtin_sets

    if DEFAULT_SET not in builtin_sets():
        pytest.skip("no built-in set")
    with pytest.raises(SpecError, match="is a problem set, not one problem"):
        load_spec(DEFAULT_SET)
    name = f"{DEFAULT_SET}/{builtin_sets()[DEFAULT_SET][0].stem}"
    assert load_spec(name).source.startswith("builtin:")


# -------------------------------------------------------------------------------------------
# robot_form
# -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("body, form", [
    ('[[robot.planar]]\njoint = "R"\n', "planar"),
    ("[[robot.dh]]\na = 1\n", "dh"),
    ('robot.bodies = [{mass = 1}]\n', "bodies"),
])
def test_robot_form(body, form):
    assert robot_form(spec(body)) == form


@pytest.mark.parametrize("body, message, line", [
    ("", "got none", None),
    ("robot = 1\n", "must be a table", 3),
    ("[robot]\ngravity = [0, 1]\n", r"needs exactly one of .*got none\)", 3),
    ('[[robot.planar]]\njoint = "R"\n[[robot.bodies]]\nmass = 1\n',
     r"got \[\[robot.planar\]\] and \[\[robot.bodies\]\]", 5),
])
def test_robot_form_errors(body, message, line):
    with pytest.raises(SpecError, match=message) as info:
        robot_form(spec(body))
    assert info.value.line == line


# -------------------------------------------------------------------------------------------
# Table readers
# -------------------------------------------------------------------------------------------
BODY = ("[params]\nl1 = 2.0\n[evaluate]\n"            # 3 4 5
        "n = 3\n"                                      # 6
        'x = "pi/2"\n'                                 # 7
        "flag = true\n"                                # 8
        'name = "points"\n'                            # 9
        "v = [1,\n  2,\n  \"3*l9\"]\n"                 # 10 11 12
        "m = [[1, 0],\n     [0, \"2\"]]\n"             # 13 14
        "ragged = [[1, 2], [3]]\n"                     # 15
        'e = "l1/4"\n'                                 # 16
        "big = 1e301\n"                                # 17
        "k = 2\n")                                     # 18


@pytest.fixture
def evaluate() -> Table:
    return spec(BODY).table("evaluate")


def test_readers_return_values(evaluate):
    assert evaluate.integer("n", minimum=1) == 3
    assert evaluate.number("x") == pytest.approx(math.pi / 2)
    assert evaluate.boolean("flag") is True
    assert evaluate.boolean("missing", None) is None
    assert evaluate.string("name", choices=["points", "barycenter"]) == "points"
    assert evaluate.value("e") == 0.5
    assert evaluate.number("missing", 7.0) == 7.0
    np.testing.assert_array_equal(evaluate.gains("k", 2), 2 * np.eye(2))
    np.testing.assert_array_equal(evaluate.matrix("m", shape=(2, 2)), [[1, 0], [0, 2]])
    l1 = evaluate.spec.symbols["l1"]
    assert evaluate.expr("e") == l1 / 4
    assert evaluate.expr_matrix("m") == sp.Matrix([[1, 0], [0, 2]])


@pytest.mark.parametrize("call, message, line", [
    (lambda t: t.integer("x"), r"\[evaluate\] x must be an integer, got a string 'pi/2'", 7),
    (lambda t: t.integer("n", maximum=2), r"n must be <= 2, got 3", 6),
    (lambda t: t.number("flag"), r"flag must be a number, got a boolean", 8),
    (lambda t: t.number("e"), r"must be a number, got an expression in l1", 16),
    (lambda t: t.number("big"), r"must be a finite number of at most 1e300 in size", 17),
    (lambda t: t.number("n", positive=True, maximum=1), r"n must be <= 1, got 3", 6),
    (lambda t: t.boolean("n"), r"flag|n must be true or false, got an integer 3", 6),
    (lambda t: t.string("name", choices=["point", "barycenter"]),
     r"must be one of 'point', 'barycenter', got 'points' \(did you mean 'point'\?\)", 9),
    (lambda t: t.vector("v"), r"\[evaluate\] v\[2\] '3\*l9': unknown name 'l9'", 12),
    (lambda t: t.expr_vector("v"), r"v\[2\] '3\*l9': unknown name 'l9'", 12),
    (lambda t: t.vector("v", length=2), r"v must have 2 entries, got 3", 10),
    (lambda t: t.vector("m"), r"m must be an array of numbers, got an array", 13),
    (lambda t: t.matrix("m", shape=(3, 3)), r"m must be 3x3, got 2x2", 13),
    (lambda t: t.matrix("ragged"), r"rows of different lengths \(expected 2 entries in every "
     r"row, got 1 in row 1\)", 15),
    (lambda t: t.matrix("n"), r"n must be a matrix \(an array of rows", 6),
    (lambda t: t.gains("v", 2), r"v must have 2 entries, got 3", 10),
    (lambda t: t.raw("nothing"), r"missing required key 'nothing' in \[evaluate\]", 5),
    (lambda t: t.tables("v"), r"must be an array of tables \(\[\[...\]\] rows\), got an array",
     10),
    (lambda t: t.check_keys(["n", "x", "flag", "name", "v", "m", "ragged", "e", "big"]),
     r"unknown key 'k' in \[evaluate\] \(expected one of", 18),
    (lambda t: t.value("v"), r"v must be a number, got an array", 10),
])
def test_reader_errors_are_located(evaluate, call, message, line):
    with pytest.raises(SpecError, match=message) as info:
        call(evaluate)
    assert (info.value.source, info.value.line) == ("t.toml", line)


def test_value_reader_needs_every_symbol_valued():
    table = spec('symbols = ["m"]\n[evaluate]\nx = "m*2"\n').table("evaluate")
    with pytest.raises(SpecError, match="expression in m without a value in \\[params\\]"):
        table.value("x")


def test_physical_range_errors_are_physical(evaluate):
    table = spec("[evaluate]\nmass = -1\n").table("evaluate")
    with pytest.raises(PhysicalValueError, match=r"mass must be > 0, got -1"):
        table.number("mass", positive=True)
    with pytest.raises(PhysicalValueError, match=r"mass must be >= 0, got -1"):
        table.number("mass", nonnegative=True)


def test_row_tables_are_named_by_row():
    rows = spec('[[robot.planar]]\njoint = "R"\n[[robot.planar]]\njoint = 1\n').table(
        "robot").tables("planar")
    assert rows[1].name == "[[robot.planar]] row 2"
    with pytest.raises(SpecError, match=r"\[\[robot.planar\]\] row 2 joint must be a string, "
                       r"got an integer 1") as info:
        rows[1].string("joint")
    assert info.value.line == 6


def test_section_that_is_not_a_table():
    with pytest.raises(SpecError, match=r"\[evaluate\] must be a table, got an integer") as info:
        spec("evaluate = 3\n").table("evaluate")
    assert info.value.line == 3
    with pytest.raises(SpecError, match=r"missing required section \[evaluate\]"):
        spec("").table("evaluate", required=True)


# -------------------------------------------------------------------------------------------
# docs/spec-format.md lists every key the kind modules accept
# -------------------------------------------------------------------------------------------
KEY_CONSTANTS = {
    "armkit.spec.robot": ("ROBOT_KEYS", "PLANAR_KEYS", "DH_KEYS", "BODY_KEYS"),
    "armkit.kinds.dynamics.inputs": ("EVALUATE_KEYS", "REFERENCE_KEYS"),
    "armkit.kinds.cartesian_inertia.inputs": ("EVALUATE_KEYS", "KNOWN"),
    "armkit.kinds.constrained_dynamics.inputs": ("CONSTRAINT_KEYS", "DYNAMICS_KEYS",
                                                 "EVALUATE_KEYS", "SIMULATE_KEYS", "HYBRID_KEYS"),
    "armkit.kinds.constrained_dynamics.stated": ("REFERENCE_KEYS",),
    "armkit.kinds.tracking_comparison.inputs": ("SIMULATE_KEYS", "REFERENCE_KEYS", "LAW_KEYS"),
    "armkit.kinds.interaction_matrix.inputs": ("TOP_KEYS", "SERVO_KEYS", "POSE_KEYS",
                                                "REFERENCE_KEYS"),
    "armkit.kinds.obstacle_avoidance.inputs": ("TASK_KEYS", "OBSTACLE_KEYS", "SENSOR_KEYS",
                                               "CONTROLLER_KEYS", "SIMULATE_KEYS", "SWEEP_KEYS",
                                               "REFERENCE_KEYS"),
    "armkit.kinds.redundancy.inputs": ("TASK_KEYS", "LIMIT_KEYS", "EVALUATE_KEYS",
                                       "SIMULATE_KEYS", "REFERENCE_KEYS", "METHODS"),
    "armkit.kinds.regulation.inputs": ("CONTROL_KEYS", "MODEL_KEYS", "SIMULATE_KEYS"),
    "armkit.kinds.regulation.references": ("REFERENCE_KEYS",),
    "armkit.kinds.collision_detection.references": ("REFERENCE_KEYS",),
    "armkit.kinds.collision_detection.inputs": ("GAIN_KEYS", "CONTACT_KEYS", "OBSERVER_KEYS",
                                                "NOISE_KEYS", "SIMULATE_KEYS"),
}


def test_spec_format_doc_lists_every_key():
    import importlib
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "spec-format.md").read_text("utf-8")
    missing = []
    for module_name, constants in KEY_CONSTANTS.items():
        try:
            module = importlib.import_module(module_name)
        except ImportError:
            continue  # a kind not in this build
        for constant in constants:
            for key in getattr(module, constant, ()):
                if not any(form in doc for form in (f"`{key}`", f"[{key}]", f".{key}]")):
                    missing.append(f"{module_name}.{constant}: {key}")
    for kind, sections in KIND_SECTIONS.items():
        assert f'kind = "{kind}"' in doc
        missing += [f"section {s}" for s in sections if f"[{s}]" not in doc and s != "robot"]
    assert not missing, "docs/spec-format.md lacks: " + ", ".join(missing)
