"""Located, typed reading of one TOML table of a spec: :class:`Table`.

Every reader raises a :class:`~armkit.errors.SpecError` located at the line of the key
(or of the array entry) with what was expected and what was received. Tables are made
by :meth:`armkit.spec.Spec.table`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Protocol, Sequence

import numpy as np
import sympy as sp

from armkit.errors import PhysicalValueError, SpecError
from armkit.spec.messages import MAGNITUDE_LIMIT, MISSING, clip, kind_of, short, shown, suggest
from armkit.symbolic.parser import MAX_MAGNITUDE, parse_expression

Key = tuple  # a key path such as ("robot", "planar", 0, "mass")


class Located(Protocol):
    """What a :class:`Table` needs of its document (:class:`armkit.spec.Spec` is one)."""

    @property
    def source(self) -> str:
        """The file (or built-in name) the spec came from."""
        ...

    @property
    def symbols(self) -> Mapping[str, sp.Symbol]:
        """The declared symbols by name."""
        ...

    def names(self, **extra: sp.Basic) -> dict[str, sp.Basic]:
        """Return the declared symbols plus ``extra`` (e.g. joint variables) by name."""
        ...

    def line_of(self, keys: Sequence) -> int | None:
        """Return the line of the longest known prefix of ``keys``."""
        ...

    def error(self, keys: Sequence, message: str, cls: type[SpecError] = SpecError
              ) -> SpecError:
        """Return an error about the value at ``keys``, located at its line."""
        ...

    def table(self, *keys: str, required: bool = False) -> "Table":
        """Return a reader for the table at ``keys``."""
        ...

    def numeric(self, value: Any) -> Any:
        """Substitute the ``[params]`` values into a SymPy expression or matrix."""
        ...


def _expected_length(length: int | None) -> str:
    return f" of {length} entries" if length is not None else ""


# -------------------------------------------------------------------------------------------
# typed readers
# -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Table:
    """A located, typed view of one TOML table of a spec."""

    spec: Located
    keys: Key
    data: dict

    # -- structure ---------------------------------------------------------------------------
    def __contains__(self, key: str) -> bool:
        return key in self.data

    def error(self, key: Any, message: str, cls: type[SpecError] = SpecError) -> SpecError:
        """Return an error located at ``key`` of this table.

        ``key`` is a key, a path tuple such as ``("q", 2)`` for an array entry, or ``None``
        for the table itself.
        """
        path = key if isinstance(key, tuple) else ((key,) if key is not None else ())
        return self.spec.error(self.keys + path, message, cls)

    @property
    def name(self) -> str:
        """The table's name as written in TOML, e.g. ``[robot.planar]``."""
        parts = [str(k) for k in self.keys if not isinstance(k, int)]
        if not parts:
            return "top level"
        rows = [k for k in self.keys if isinstance(k, int)]
        if rows and isinstance(self.keys[-1], int):
            return f"[[{'.'.join(parts)}]] row {rows[-1] + 1}"
        return "[" + ".".join(parts) + "]"

    def where(self, key: str) -> str:
        """Human name of a key, ``[evaluate] q``."""
        return f"{self.name} {key}"

    def check_keys(self, allowed: Iterable[str]) -> None:
        """Raise on any key not in ``allowed``, with a did-you-mean suggestion."""
        allowed = list(allowed)
        for key in self.data:
            if key not in allowed:
                raise self.error(
                    key,
                    f"unknown key {key!r} in {self.name}{suggest(key, allowed)} "
                    f"(expected one of: {', '.join(sorted(allowed))})",
                )

    def raw(self, key: str, default: Any = MISSING) -> Any:
        """Return the raw TOML value, raising if it is required and missing."""
        if key in self.data:
            return self.data[key]
        if default is MISSING:
            raise self.error(None, f"missing required key {key!r} in {self.name}")
        return default

    def is_matrix(self, key: str) -> bool:
        """Whether the value at ``key`` is an array of arrays (a matrix, not a vector or number)."""
        raw = self.raw(key)
        return isinstance(raw, list) and bool(raw) and isinstance(raw[0], list)

    def table(self, key: str, required: bool = False) -> "Table":
        """Return the sub-table ``key``."""
        return self.spec.table(*(self.keys + (key,)), required=required) if not any(
            isinstance(k, int) for k in self.keys) else self._nested_table(key, required)

    def _nested_table(self, key: str, required: bool) -> "Table":
        value = self.raw(key, None if not required else MISSING)
        if value is None:
            return Table(self.spec, self.keys + (key,), {})
        if not isinstance(value, dict):
            raise self.error(key, f"{self.where(key)} must be a table, got {kind_of(value)}")
        return Table(self.spec, self.keys + (key,), value)

    def tables(self, key: str, required: bool = False) -> list["Table"]:
        """Return the rows of an array of tables (``[[robot.planar]]``)."""
        value = self.raw(key, MISSING if required else [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            got = kind_of(value) if not isinstance(value, list) else "an array of other values"
            raise self.error(key, f"{self.where(key)} must be an array of tables ([[...]] rows),"
                             f" got {got}")
        return [Table(self.spec, self.keys + (key, i), row) for i, row in enumerate(value)]

    # -- scalars ------------------------------------------------------------------------------
    def number(self, key: str, default: Any = MISSING, *, positive: bool = False,
               nonnegative: bool = False, minimum: float | None = None,
               maximum: float | None = None) -> float:
        """Return a finite float; expressions of constants (``"pi/2"``) are accepted."""
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        number = self._to_float((key,), value)
        self._check_range(key, number, positive, nonnegative, minimum, maximum)
        return number

    def value(self, key: str, default: Any = MISSING, *, positive: bool = False,
              nonnegative: bool = False, minimum: float | None = None,
              maximum: float | None = None) -> float:
        """Return a float from a number or an expression in the declared symbols.

        The ``[params]`` values are substituted (``"l1/2"``); symbols without a value are
        an error.
        """
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        number = self._to_float((key,), value, numeric=True)
        self._check_range(key, number, positive, nonnegative, minimum, maximum)
        return number

    def _to_float(self, path: tuple, value: Any, label: str | None = None,
                  numeric: bool = False) -> float:
        label = label or self.where(str(path[0]))
        if isinstance(value, bool):
            raise self.error(path, f"{label} must be a number, got a boolean")
        if isinstance(value, (int, float)):
            if not abs(value) <= MAX_MAGNITUDE:
                raise self.error(path, f"{label} must be a finite number of at most "
                                 f"{MAGNITUDE_LIMIT} in size, got {short(value)}")
            number = float(value)
        elif isinstance(value, str):
            expr = self._parse(path, value, self.spec.symbols, label)
            if numeric:
                expr = self.spec.numeric(expr)
            if expr.free_symbols:
                names = ", ".join(sorted(map(str, expr.free_symbols)))
                why = (" without a value in [params]" if numeric else
                       " (expected a number or an expression of constants such as \"pi/2\")")
                raise self.error(path, f"{label} must be a number, got an expression in "
                                 f"{names}{why}")
            try:
                number = float(expr)
            except (TypeError, ValueError, OverflowError):
                raise self.error(path, f"{label} must be a real number, got {expr}") from None
            if number != 0 and abs(number) < 1e-12 and _zero_in_high_precision(expr):
                number = 0.0  # an exact 0 that double-precision rounding made -1e-122
        else:
            raise self.error(path, f"{label} must be a number, got {kind_of(value)}")
        if not math.isfinite(number):
            raise self.error(path, f"{label} must be finite, got {number}")
        return number

    def _check_range(self, key, number, positive, nonnegative, minimum, maximum, label=None):
        where = key if isinstance(key, tuple) else (key,)
        label = label or self.where(str(where[0]))
        if positive and not number > 0:
            raise self.error(where, f"{label} must be > 0, got {number:g}", PhysicalValueError)
        if nonnegative and not number >= 0:
            raise self.error(where, f"{label} must be >= 0, got {number:g}", PhysicalValueError)
        if minimum is not None and number < minimum:
            raise self.error(where, f"{label} must be >= {minimum:g}, got {number:g}")
        if maximum is not None and number > maximum:
            raise self.error(where, f"{label} must be <= {maximum:g}, got {number:g}")

    def integer(self, key: str, default: Any = MISSING, *, minimum: int | None = None,
                maximum: int | None = None) -> int:
        """Return an integer within ``[minimum, maximum]``."""
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        if isinstance(value, float) and value.is_integer() and abs(value) < 2**53:
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"{self.where(key)} must be an integer, got {kind_of(value)}"
                             f"{shown(value)}")
        if abs(value) > 2**63:
            raise self.error(key, f"{self.where(key)} must be an integer of at most 2^63 in "
                             f"size, got {short(value)}")
        self._check_range(key, value, False, False, minimum, maximum)
        return value

    def boolean(self, key: str, default: Any = MISSING) -> bool:
        """Return a boolean."""
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, bool):
            raise self.error(key, f"{self.where(key)} must be true or false, got "
                             f"{kind_of(value)}{shown(value)}")
        return value

    def string(self, key: str, default: Any = MISSING, *, choices: Iterable[str] | None = None
               ) -> str:
        """Return a string, optionally one of ``choices``."""
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, str):
            raise self.error(key, f"{self.where(key)} must be a string, got {kind_of(value)}"
                             f"{shown(value)}")
        if choices is not None:
            choices = list(choices)
            if value not in choices:
                raise self.error(key, f"{self.where(key)} must be one of "
                                 f"{', '.join(map(repr, choices))}, got {clip(value)!r}"
                                 f"{suggest(value, choices)}")
        return value

    # -- arrays -------------------------------------------------------------------------------
    def vector(self, key: str, default: Any = MISSING, *, length: int | None = None) -> np.ndarray:
        """Return a 1-D float array (entries may be constant expressions)."""
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, list) or any(isinstance(v, (list, dict)) for v in value):
            raise self.error(key, f"{self.where(key)} must be an array of numbers"
                             f"{_expected_length(length)}, got {kind_of(value)}")
        self._check_length(key, value, length)
        return np.array([self._to_float((key, i), v, f"{self.where(key)}[{i}]")
                         for i, v in enumerate(value)], dtype=float)

    def _check_length(self, key: str, value: list, length: int | None) -> None:
        if length is not None and len(value) != length:
            raise self.error(key, f"{self.where(key)} must have {length} "
                             f"entr{'y' if length == 1 else 'ies'}, got {len(value)}")

    def matrix(self, key: str, default: Any = MISSING, *, shape: tuple[int, int] | None = None
               ) -> np.ndarray:
        """Return a 2-D float array given as an array of rows."""
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        rows = self._rows(key, value, shape)
        return np.array([[self._to_float((key, i, j), v, f"{self.where(key)}[{i}][{j}]")
                          for j, v in enumerate(row)] for i, row in enumerate(rows)], dtype=float)

    def _rows(self, key: str, value: Any, shape: tuple[int, int] | None) -> list[list]:
        expected = f" of {shape[0]}x{shape[1]}" if shape is not None else ""
        if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
            got = kind_of(value) if not isinstance(value, list) or not value else (
                "an array that is not all rows")
            raise self.error(key, f"{self.where(key)} must be a matrix{expected} (an array of "
                             f"rows, e.g. [[1, 0], [0, 1]]), got {got}")
        widths = [len(r) for r in value]
        if len(set(widths)) != 1:
            bad = next(i for i, w in enumerate(widths) if w != widths[0])
            raise self.error((key, bad), f"{self.where(key)}: rows of different lengths "
                             f"(expected {widths[0]} entries in every row, got {widths[bad]} "
                             f"in row {bad})")
        if shape is not None and (len(value), len(value[0])) != tuple(shape):
            raise self.error(key, f"{self.where(key)} must be {shape[0]}x{shape[1]}, got "
                             f"{len(value)}x{len(value[0])}")
        return value

    def gains(self, key: str, n: int, default: Any = MISSING) -> np.ndarray:
        """Return an ``(n, n)`` gain matrix from a scalar (times I), a diagonal or a matrix."""
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        if isinstance(value, list) and value and isinstance(value[0], list):
            return self.matrix(key, shape=(n, n))
        if isinstance(value, list):
            return np.diag(self.vector(key, length=n))
        return self._to_float((key,), value) * np.eye(n)

    # -- expressions --------------------------------------------------------------------------
    def _parse(self, path: tuple, text: str, names: Mapping[str, sp.Basic], label: str
               ) -> sp.Expr:
        return parse_expression(text, names, source=self.spec.source,
                                line=self.spec.line_of(self.keys + path), what=label)

    def value_expr(self, path: Any, value: Any, names: Mapping[str, sp.Basic], label: str
                   ) -> sp.Expr:
        """Read ``value`` (a number or an expression string) found at ``path`` of this table.

        ``label`` names the value in messages (``"[reference] D[1]"``); errors are located
        at ``path``.
        """
        path = path if isinstance(path, tuple) else (path,)
        if isinstance(value, bool):
            raise self.error(path, f"{label} must be a number or an expression, got a boolean")
        if isinstance(value, (int, float)) and not abs(value) <= MAX_MAGNITUDE:
            raise self.error(path, f"{label} must be a finite number of at most "
                             f"{MAGNITUDE_LIMIT} in size, got {short(value)}")
        if isinstance(value, int):
            return sp.Integer(value)
        if isinstance(value, float):
            return sp.Rational(repr(value)) if abs(value) < 1e15 else sp.Float(value)
        if isinstance(value, str):
            return self._parse(path, value, names, label)
        raise self.error(path, f"{label} must be a number or an expression string, "
                         f"got {kind_of(value)}")

    def expr(self, key: str, names: Mapping[str, sp.Basic] | None = None,
             default: Any = MISSING) -> sp.Expr:
        """Return a SymPy expression from a number or an expression string.

        ``names`` defaults to the spec's declared symbols; pass ``spec.names(q1=...)``
        to allow more.
        """
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        return self.value_expr((key,), value, self.spec.symbols if names is None else names,
                             self.where(key))

    def expr_vector(self, key: str, names: Mapping[str, sp.Basic] | None = None,
                    default: Any = MISSING, *, length: int | None = None) -> list[sp.Expr]:
        """Return a list of SymPy expressions."""
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, list):
            raise self.error(key, f"{self.where(key)} must be an array{_expected_length(length)}"
                             f", got {kind_of(value)}")
        self._check_length(key, value, length)
        names = self.spec.symbols if names is None else names
        return [self.value_expr((key, i), v, names, f"{self.where(key)}[{i}]")
                for i, v in enumerate(value)]

    def expr_matrix(self, key: str, names: Mapping[str, sp.Basic] | None = None,
                    default: Any = MISSING, *, shape: tuple[int, int] | None = None
                    ) -> sp.Matrix:
        """Return a SymPy matrix given as an array of rows."""
        value = self.raw(key, default)
        if value is default and key not in self.data:
            return value
        rows = self._rows(key, value, shape)
        names = self.spec.symbols if names is None else names
        return sp.Matrix([[self.value_expr((key, i, j), v, names, f"{self.where(key)}[{i}][{j}]")
                           for j, v in enumerate(row)] for i, row in enumerate(rows)])


def _zero_in_high_precision(expr) -> bool:
    """Whether a constant expression that rounds to a tiny float is 0 at 60 digits."""
    import sympy as sp

    try:
        value = sp.N(expr, 60)
    except (TypeError, ValueError, ArithmeticError):  # pragma: no cover - defensive
        return False
    return bool(value == 0) or bool(abs(value) < sp.Float("1e-45"))
