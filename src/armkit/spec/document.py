"""TOML problem specs: loading, line tracking and typed, located reading (``docs/spec-format.md``).

:func:`load_spec` parses a file (or a built-in name) into a frozen :class:`Spec`. Kind
modules read their sections through :class:`Table`, whose every accessor raises a
:class:`~armkit.errors.SpecError` located at ``FILE:LINE`` with what was expected and
what was received.
"""

from __future__ import annotations

import copy
import errno
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import sympy as sp

from armkit.errors import PhysicalValueError, SpecError
from armkit.spec.builtin import BUILTIN_DIR, resolve_builtin
from armkit.spec.lines import line_table, scan
from armkit.spec.messages import MAGNITUDE_LIMIT, clip, kind_of, short, shown, suggest
from armkit.spec.table import Key, Table
from armkit.symbolic.parser import FUNCTIONS, MAX_MAGNITUDE, parse_expression

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

SPEC_VERSION = 1
KINDS = (
    "dynamics",
    "cartesian-inertia",
    "constrained-dynamics",
    "tracking-comparison",
    "interaction-matrix",
    "obstacle-avoidance",
    "redundancy",
    "regulation",
    "collision-detection",
    "identification",
)
COMMON_KEYS = ("armkit", "kind", "title", "statement", "symbols", "positive", "params",
               "reference")
"""Top-level keys every kind accepts."""
KIND_SECTIONS: dict[str, tuple[str, ...]] = {
    "dynamics": ("robot", "evaluate"),
    "cartesian-inertia": ("robot", "evaluate"),
    "constrained-dynamics": ("robot", "constraints", "dynamics", "evaluate", "simulate"),
    "tracking-comparison": ("robot", "trajectory", "gains", "evaluate", "simulate",
                            "anthropometry"),
    "interaction-matrix": ("camera", "features", "evaluate", "servo", "robot", "limits"),
    "obstacle-avoidance": ("robot", "task", "obstacle", "obstacles", "sensor", "controllers",
                           "simulate", "sweep", "evaluate"),
    "redundancy": ("robot", "tasks", "limits", "evaluate", "simulate"),
    "regulation": ("robot", "control", "model", "simulate"),
    "collision-detection": ("robot", "trajectory", "gains", "contact", "observer", "model",
                            "noise", "simulate"),
    "identification": ("robot", "excitation", "noise", "validation"),
}
"""The top-level sections each kind reads besides :data:`COMMON_KEYS` (``docs/spec-format.md``)."""
TOP_LEVEL_KEYS = set(COMMON_KEYS).union(*KIND_SECTIONS.values())
"""Every top-level key some kind reads; anything else is refused with a did-you-mean."""
ROBOT_FORMS = ("planar", "dh", "bodies", "urdf")
"""The robot forms of ``docs/spec-format.md``; ``[robot]`` holds exactly one."""
MAX_SPEC_BYTES = 1_000_000
"""Largest spec file read [bytes]; real specs are a few kilobytes."""
MAX_NESTING = 12
"""Deepest nesting of tables and arrays in a spec (a 3x3 matrix in a row of a table is 5)."""
MAX_ENTRIES = 100_000
"""Most values (all arrays and tables together) in one spec."""



def _line_table(text: str) -> dict[Key, int]:
    """Map key paths to the 1-based line where they are defined (see :mod:`armkit.spec.lines`)."""
    return line_table(text)


# -------------------------------------------------------------------------------------------
# the spec
# -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Spec:
    """A parsed problem spec. Treat ``data`` as read-only.

    Attributes
    ----------
    source : str
        The name errors use: the path as given, or ``builtin:SET/NAME``.
    kind, title : str
    data : dict
        The TOML document as plain dicts and lists.
    symbols : mapping of str to sympy.Symbol
        Declared user symbols: the keys of ``[params]`` and the top-level lists
        ``symbols`` (real) and ``positive`` (positive).
    params : mapping of sympy.Symbol to float
        Numeric values of the symbols given in ``[params]``.
    """

    source: str
    kind: str
    title: str
    data: dict
    lines: Mapping[Key, int] = field(repr=False)
    symbols: Mapping[str, sp.Symbol] = field(repr=False)
    params: Mapping[sp.Symbol, float] = field(repr=False)
    path: Path | None = None
    statement: str = ""

    def line_of(self, keys: Sequence) -> int | None:
        """Return the line of the longest known prefix of ``keys``."""
        keys = tuple(keys)
        while keys:
            if keys in self.lines:
                return self.lines[keys]
            keys = keys[:-1]
        return None

    def error(self, keys: Sequence, message: str, cls: type[SpecError] = SpecError) -> SpecError:
        """Return an error about the value at ``keys``, located at its line."""
        return cls(message, self.source, self.line_of(keys))

    def table(self, *keys: str, required: bool = False) -> "Table":
        """Return a reader for the table at ``keys`` (empty if absent and not required)."""
        value: Any = self.data
        for depth, key in enumerate(keys):
            if not isinstance(value, dict) or key not in value:
                if required:
                    raise self.error(keys[:depth], f"missing required section [{'.'.join(keys)}]")
                return Table(self, tuple(keys), {})
            value = value[key]
        if not isinstance(value, dict):
            raise self.error(keys, f"[{'.'.join(keys)}] must be a table, got {kind_of(value)}")
        return Table(self, tuple(keys), value)

    def names(self, **extra: sp.Basic) -> dict[str, sp.Basic]:
        """Return the declared symbols plus ``extra`` (e.g. joint variables) by name."""
        merged: dict[str, sp.Basic] = dict(self.symbols)
        merged.update(extra)
        return merged

    def numeric(self, value: Any) -> Any:
        """Substitute the ``[params]`` values into a SymPy expression or matrix."""
        if isinstance(value, (sp.Basic, sp.MatrixBase)) and self.params:
            return value.subs(dict(self.params))
        return value

    def with_values(self, changes: Mapping[str, Any]) -> "Spec":
        """Return a copy of the spec with some values replaced (the file is not touched).

        Parameters
        ----------
        changes : mapping of str to value
            Dotted keys to new values, as they would be written in the TOML file:
            ``{"params.m2": 1.0, "evaluate.q": [0, 3]}``. A missing table is created.

        Raises
        ------
        SpecError
            For a key that crosses a value that is not a table, or when the changed spec
            fails the checks :func:`parse_spec` makes (the kind's own checks run when it
            is read or solved).

        Examples
        --------
        >>> spec = load_spec("exam-2020-09-11/ex3")
        >>> heavier = spec.with_values({"params.m2": 1.0})
        >>> float(heavier.params[heavier.symbols["m2"]]), float(spec.params[spec.symbols["m2"]])
        (1.0, 0.5)
        """
        data = copy.deepcopy(self.data)
        for dotted, value in changes.items():
            keys = dotted.split(".")
            table = data
            for depth, key in enumerate(keys[:-1]):
                table = table.setdefault(key, {})
                if not isinstance(table, dict):
                    raise self.error(keys[: depth + 1], f"cannot set {dotted}: "
                                     f"{'.'.join(keys[: depth + 1])} is not a table")
            table[keys[-1]] = copy.deepcopy(value)
        source = f"{self.source} (with {', '.join(changes)} changed)"

        def fail(keys: Key, message: str) -> SpecError:
            return SpecError(message, source, _locate(self.lines, keys) or 1)

        _check_version(data, source, fail)
        kind = _check_kind(data, source, fail)
        _check_top_level(data, kind, fail)
        symbols, params = _declare_symbols(source, data, self.lines)
        return Spec(source=source, kind=kind, title=data.get("title", "") or kind, data=data,
                    lines=self.lines, symbols=symbols, params=params, path=self.path,
                    statement=data.get("statement", ""))


# -------------------------------------------------------------------------------------------
# loading
# -------------------------------------------------------------------------------------------
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")  # used with fullmatch: "$" would allow "pi\n"
RESERVED = {"pi", "t"} | set(FUNCTIONS)
"""Names a user symbol may not take (besides :data:`_RESERVED_PATTERN`)."""
_RESERVED_PATTERN = re.compile(r"(d{0,2}q\d+|[uvZ]\d+)")


def _locate(lines: Mapping[Key, int], keys: Key) -> int | None:
    while keys and keys not in lines:
        keys = keys[:-1]
    return lines.get(keys) if keys else None


def _declare_symbols(source: str, data: dict, lines: Mapping[Key, int]
                     ) -> tuple[dict[str, sp.Symbol], dict[sp.Symbol, float]]:
    symbols: dict[str, sp.Symbol] = {}
    params: dict[sp.Symbol, float] = {}

    def fail(keys: Key, message: str, cls: type[SpecError] = SpecError) -> SpecError:
        return cls(message, source, _locate(lines, keys))

    def check_name(keys: Key, name: Any) -> str:
        if not isinstance(name, str) or not _NAME.fullmatch(name):
            raise fail(keys, f"symbol name {clip(repr(name))} is not a valid name (expected "
                       "letters, digits and '_', starting with a letter)")
        if name in RESERVED or _RESERVED_PATTERN.fullmatch(name):
            raise fail(keys, f"symbol name {name!r} is reserved (joint variables q1.., dq1.., "
                       "ddq1.., image coordinates u1.., v1.., Z1.., time t, pi and function "
                       "names)")
        return name

    for key, assumption in (("symbols", {"real": True}), ("positive", {"positive": True})):
        names = data.get(key, [])
        if not isinstance(names, list):
            raise fail((key,), f"'{key}' must be an array of names (e.g. {key} = [\"m1\", "
                       f"\"l1\"]), got {kind_of(names)}")
        for i, name in enumerate(names):
            name = check_name((key, i), name)
            if name in symbols:
                raise fail((key, i), f"symbol {name!r} declared twice")
            symbols[name] = sp.Symbol(name, **assumption)
    raw_params = data.get("params", {})
    if not isinstance(raw_params, dict):
        raise fail(("params",), f"[params] must be a table, got {kind_of(raw_params)}")
    for name, value in raw_params.items():
        check_name(("params", name), name)
        label = f"[params] {name}"
        if isinstance(value, str):  # a constant expression such as "pi/6" or "sqrt(2)"
            expr = parse_expression(value, {}, source=source,
                                    line=_locate(lines, ("params", name)), what=label)
            try:
                value = float(expr)
            except (TypeError, ValueError, OverflowError):
                raise fail(("params", name), f"{label} must be a real number, got {expr}"
                           ) from None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise fail(("params", name), f"{label} must be a number (or a constant expression "
                       f"such as \"pi/6\"), got {kind_of(value)}")
        if not abs(value) <= MAX_MAGNITUDE:
            raise fail(("params", name), f"{label} must be a finite number of at most "
                       f"{MAGNITUDE_LIMIT} in size, got {short(value)}")
        symbol = symbols.setdefault(name, sp.Symbol(name, real=True))
        if symbol.is_positive and not value > 0:
            raise fail(("params", name), f"{label} is declared positive, got {value:g}",
                       PhysicalValueError)
        params[symbol] = float(value)
    return symbols, params


def _check_structure(data: Any, source: str, text: str) -> None:
    """Refuse documents too deep or too large.

    Nested deeper than :data:`MAX_NESTING`, or with more than :data:`MAX_ENTRIES` values;
    walked iteratively (no recursion on user data).
    """
    stack: list[tuple[Any, Key]] = [(data, ())]
    count = 0
    while stack:
        value, path = stack.pop()
        count += 1
        if count > MAX_ENTRIES:
            raise SpecError(f"spec too large (expected at most {MAX_ENTRIES} values)", source)
        if len(path) > MAX_NESTING:
            raise SpecError(f"nesting too deep (expected at most {MAX_NESTING} levels of "
                            "tables and arrays)", source, _locate(_line_table(text), path))
        if isinstance(value, dict):
            stack.extend((v, path + (k,)) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((v, path + (i,)) for i, v in enumerate(value))


def _toml_error(exc: Exception, text: str, source: str) -> SpecError:
    message = str(exc)
    match = re.search(r"\(at line (\d+), column (\d+)\)", message)
    line = int(match.group(1)) if match else None
    message = re.sub(r"\s*\(at (line \d+, column \d+|end of document)\)", "", message)
    if match:
        message += f" at column {match.group(2)}"
    if "overwrite" in message.lower():  # name the key: tomllib does not
        duplicates = scan(text)[1]
        if duplicates:
            path, duplicate_line = duplicates[0]
            message = (message.split(" at column")[0] +
                       f" ({'.'.join(map(str, path))} is defined twice)")
            line = line or duplicate_line
    if line is None and "unterminated" in message.lower():
        line = _unterminated_line(text)
    if message.startswith("Illegal character '\\n'"):
        message = ("unterminated string (a \"...\" string must end on its line; use "
                   "\"\"\"...\"\"\" for text over several lines)")
    if "integer string conversion" in message:
        long_number = re.search(r"\d{4000,}", text)
        line = text.count("\n", 0, long_number.start()) + 1 if long_number else None
        message = "number with too many digits (expected at most 4300)"
    if "(expected" not in message and "(a " not in message:
        message += " (expected key = value lines and [section] headers)"
    return SpecError(f"invalid TOML: {message}", source, line)


def _unterminated_line(text: str) -> int | None:
    """Return the line of the last quote opening a string never closed (best effort)."""
    for number, raw in reversed(list(enumerate(text.splitlines(), start=1))):
        code = re.sub(r'"(?:[^"\\]|\\.)*"|\'[^\']*\'', "", raw)
        if '"' in code or "'" in code:
            return number
    return None


def robot_form(spec: "Spec") -> str:
    r"""Return which robot form ``spec`` uses: ``"planar"``, ``"dh"``, ``"bodies"`` or ``"urdf"``.

    Raises
    ------
    SpecError
        Unless ``[robot]`` exists and holds exactly one of :data:`ROBOT_FORMS`, located at
        the second form (when two are given) or at ``[robot]``.

    Examples
    --------
    >>> robot_form(parse_spec('armkit = 1\nkind = "dynamics"\n[[robot.planar]]\nlength = 1\n'
    ...                       '[[robot.dh]]\na = 1\n', "two.toml"))
    Traceback (most recent call last):
    ...
    armkit.errors.SpecError: two.toml:5: [robot] needs exactly one of ... (expected one robot
    form, got [[robot.planar]] and [[robot.dh]])
    """
    value = spec.data.get("robot")
    if not isinstance(value, dict):
        got = "none" if value is None else kind_of(value)
        raise spec.error(("robot",), f"[robot] must be a table holding one robot form "
                         f"(expected [[robot.planar]], [[robot.dh]] or [[robot.bodies]] rows, "
                         f"or urdf = \"FILE.urdf\", got {got})")
    forms = [form for form in ROBOT_FORMS if form in value]
    if len(forms) != 1:
        got = " and ".join("urdf" if f == "urdf" else f"[[robot.{f}]]" for f in forms) or "none"
        where = ("robot", forms[1]) if len(forms) > 1 else ("robot",)
        raise spec.error(where, "[robot] needs exactly one of [[robot.planar]], [[robot.dh]], "
                         f"[[robot.bodies]], urdf (expected one robot form, got {got})")
    return forms[0]


def parse_spec(text: str, source: str, path: Path | None = None) -> Spec:
    """Parse spec text; ``source`` names it in error messages.

    Checks what every kind shares: the TOML syntax, ``armkit``, ``kind``, ``title``,
    ``statement``, the top-level sections (unknown ones get a did-you-mean), symbol
    declarations and ``[params]``. The kind-specific sections are checked by the kind
    module's ``validate`` (:func:`robot_form` for ``[robot]``).
    """
    if text.startswith("\ufeff"):  # a byte-order mark, as some editors write
        text = text[1:]
    data = _load_toml(text, source)
    _check_structure(data, source, text)  # before the line table: a huge array is refused fast
    lines = _line_table(text)

    def fail(keys: Key, message: str) -> SpecError:
        return SpecError(message, source, _locate(lines, keys) or 1)

    _check_version(data, source, fail)
    kind = _check_kind(data, source, fail)
    _check_top_level(data, kind, fail)
    symbols, params = _declare_symbols(source, data, lines)
    spec = Spec(source=source, kind=kind, title=data.get("title", "") or kind, data=data,
                lines=lines, symbols=symbols, params=params, path=path,
                statement=data.get("statement", ""))
    return spec


def _load_toml(text: str, source: str) -> dict[str, Any]:
    """Return the TOML document of ``text``, refusing bad syntax with a located error."""
    try:
        return tomllib.loads(text)
    except (tomllib.TOMLDecodeError, ValueError) as exc:  # ValueError: a 5000-digit integer
        raise _toml_error(exc, text, source) from None
    except RecursionError:
        raise SpecError(f"nesting too deep (expected at most {MAX_NESTING} levels of tables "
                        "and arrays)", source) from None


def _check_version(data: dict[str, Any], source: str,
                   fail: Callable[[Key, str], SpecError]) -> None:
    """Refuse an empty document and a missing or unsupported ``armkit`` version."""
    if not data:
        raise SpecError("empty spec (expected at least 'armkit = 1' and 'kind = \"...\"')",
                        source, 1)
    version = data.get("armkit")
    if version is None:
        raise SpecError(f"missing 'armkit = {SPEC_VERSION}' (the spec format version, "
                        "expected as the first line)", source, 1)
    if isinstance(version, bool) or not isinstance(version, int) or version != SPEC_VERSION:
        raise fail(("armkit",), f"unsupported spec format version (expected armkit = "
                   f"{SPEC_VERSION}, got {kind_of(version)}{shown(version)})")


def _check_kind(data: dict[str, Any], source: str,
                fail: Callable[[Key, str], SpecError]) -> str:
    """Return the spec's ``kind``, refusing a missing, misspelt or unknown one."""
    kind = data.get("kind")
    if kind is None:
        typo = [k for k in data if k not in TOP_LEVEL_KEYS and suggest(k, ["kind"])]
        if typo:
            raise fail((typo[0],), f"unknown top-level key {clip(repr(typo[0]))} (did you "
                       f"mean 'kind'?) (expected kind = one of: {', '.join(KINDS)})")
        raise SpecError(f"missing 'kind' (expected one of: {', '.join(KINDS)})", source, 1)
    if not isinstance(kind, str):
        raise fail(("kind",), f"kind must be a string (expected one of: {', '.join(KINDS)}), "
                   f"got {kind_of(kind)}{shown(kind)}")
    if kind not in KINDS:
        raise fail(("kind",), f"unknown kind {clip(kind)!r}{suggest(kind, KINDS)} "
                   f"(expected one of: {', '.join(KINDS)})")
    return kind


def _check_top_level(data: dict[str, Any], kind: str,
                     fail: Callable[[Key, str], SpecError]) -> None:
    """Refuse top-level sections that ``kind`` does not read, and non-string texts."""
    allowed = COMMON_KEYS + KIND_SECTIONS[kind]
    for key in data:
        if key in allowed:
            continue
        if key in TOP_LEVEL_KEYS:
            users = [k for k, sections in KIND_SECTIONS.items() if key in sections]
            raise fail((key,), f"[{key}] is not read by kind {kind!r} (it belongs to "
                       f"{', '.join(users)}; expected only: {', '.join(allowed)})")
        raise fail((key,), f"unknown top-level key {clip(repr(key))}"
                   f"{suggest(key, allowed)} (expected one of: {', '.join(allowed)})")
    for key in ("title", "statement"):
        if not isinstance(data.get(key, ""), str):
            raise fail((key,), f"'{key}' must be a string, got {kind_of(data[key])}")


def _broken_link(path: Path) -> str:
    """Describe a symbolic link that leads nowhere: a loop, or a missing target."""
    try:
        path.resolve(strict=True)
    except RuntimeError:
        return "is a symbolic link in a loop (expected a TOML spec file)"
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "is a symbolic link in a loop (expected a TOML spec file)"
    return (f"is a symbolic link to {os.readlink(path)!r}, which does not exist (expected "
            "a TOML spec file)")
def urdf_spec(path: Path, source: str) -> Spec:
    """Return the spec ``armkit solve ROBOT.urdf`` solves: kind ``dynamics`` on the URDF.

    The robot form ``urdf`` with its defaults (the URDF's root as base, the default tip,
    gravity ``(0, 0, -9.81)``); errors name the URDF file, without a line.
    """
    import json
    from dataclasses import replace

    text = (f"armkit = {SPEC_VERSION}\nkind = \"dynamics\"\n"
            f"title = {json.dumps(path.stem + ' (URDF)')}\n[robot]\n"
            f"urdf = {json.dumps(path.name)}\n")
    return replace(parse_spec(text, source, path), lines={})


def load_spec(path_or_name: str | Path) -> Spec:
    """Load a spec file, or a built-in problem such as ``exam-2020-09-11/ex3``.

    Raises
    ------
    armkit.errors.SpecError
        On any unreadable, malformed or invalid input: a missing file, a directory, a
        file over :data:`MAX_SPEC_BYTES`, text that is not UTF-8 or holds NUL bytes, and
        everything :func:`parse_spec` refuses.
    """
    path = Path(path_or_name)
    source = str(path_or_name)
    if "\x00" in source:
        raise SpecError("file name contains a NUL byte", source.replace("\x00", "\\0"))
    if path.suffix.lower() == ".urdf" and path.is_file():
        return urdf_spec(path, source)
    if not path.is_file():
        builtin = resolve_builtin(source)
        if builtin is not None and len(builtin) == 1:
            path = builtin[0]
            source = f"builtin:{path.relative_to(BUILTIN_DIR).with_suffix('')}"
        elif builtin is not None:
            raise SpecError(f"{source!r} is a problem set, not one problem (expected a spec "
                            "file or a problem name, see 'armkit list')", source)
        elif path.is_symlink() and not path.exists():
            raise SpecError(_broken_link(path), source)
        elif path.is_dir():
            raise SpecError("is a directory (expected a TOML spec file)", source)
        elif path.exists():
            raise SpecError("not a regular file (expected a TOML spec file)", source)
        else:
            raise SpecError("no such file or built-in problem (expected a spec file or a "
                            "name from 'armkit list')", source)
    try:
        with path.open("rb") as handle:
            raw = handle.read(MAX_SPEC_BYTES + 1)
    except OSError as exc:
        raise SpecError(f"cannot read file: {exc.strerror or exc}", source) from None
    if len(raw) > MAX_SPEC_BYTES:
        raise SpecError(f"file too large (expected a spec of at most {MAX_SPEC_BYTES} bytes)",
                        source)
    if raw.startswith((b"\xff\xfe\x00\x00", b"\x00\x00\xfe\xff")):
        raise SpecError("file is UTF-32 text (expected UTF-8)", source, 1)
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise SpecError("file is UTF-16 text (expected UTF-8)", source, 1)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        column = exc.start - raw.rfind(b"\n", 0, exc.start)
        raise SpecError(f"file is not UTF-8 text (expected UTF-8, got byte "
                        f"0x{raw[exc.start]:02x} at column {column})", source, line) from None
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise SpecError("file contains NUL bytes (expected a text file)", source, line)
    return parse_spec(text, source, path)
