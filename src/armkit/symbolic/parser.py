"""armkit's own safe parser for math expressions in specs.

Users find what it accepts in ``docs/spec-format.md`` ("Expressions").

Text becomes a SymPy expression through a small recursive-descent parser; no
``eval``, ``sympify`` or ``parse_expr`` ever sees user text, and nothing in the text
can name a Python object: the only names are ``pi``, the functions of
:data:`FUNCTIONS` and the symbols the caller declares. The grammar::

    expr   := term (("+" | "-") term)*
    term   := unary (("*" | "/") unary)*
    unary  := ("+" | "-") unary | power
    power  := atom (("**" | "^") unary)?          # right-associative, -x^2 = -(x^2)
    atom   := NUMBER | NAME | NAME "(" expr ("," expr)* ")" | "(" expr ")"
    NUMBER := digits ["." digits] [("e" | "E") ["+" | "-"] digits]    (ASCII only)
    NAME   := letter (letter | digit | "_")*                          (ASCII only)

Limits
------
Every input is parsed in time and memory bounded by its length, and every expression
accepted stays cheap for what armkit later does with it (``expand``, ``diff``,
``evalf``, ``lambdify``). Each limit is a module constant:

:data:`MAX_LENGTH`
    characters of text; bounds the number of tokens and tree nodes.
:data:`MAX_DEPTH`
    nesting of parentheses, calls, signs and powers; keeps the recursion of this parser
    and of SymPy's tree walkers far from Python's recursion limit.
:data:`MAX_DIGITS`
    digits of one numeric literal.
:data:`MAX_MAGNITUDE`
    size of every constant: literals and every constant sub-expression stay within
    ``[1/MAX_MAGNITUDE, MAX_MAGNITUDE]`` in absolute value (or are 0), so they convert to
    float64 and SymPy never computes a gigantic exact integer (``9^64^64``).
:data:`MAX_EXPONENT`
    size of a constant exponent; with :data:`MAX_EXPANDED_TERMS` it bounds polynomial
    blow-up.
:data:`MAX_RATIONAL_DIGITS`
    digits of the numerator and denominator of an exact rational (``(2/3)^64*(5/7)^64*...``
    keeps a moderate value but ever longer integers).
:data:`MAX_EXPANDED_TERMS`
    terms that ``sympy.expand`` of the result would produce (``(a+b+c+d)^64`` has 47,905;
    ``(a+b)*(c+d)*...`` doubles per factor).
:data:`MAX_EXP_NESTING`
    a non-constant exponential (``exp(x)``, ``2^x``) may not sit inside another:
    ``exp(exp(exp(x)))`` at ``x = 10`` makes SymPy's arbitrary-precision ``evalf`` run for
    minutes (measured: ``exp(exp(22026))`` > 20 s), and a double exponential of any modest
    value is outside float64 anyway.

Constants are tracked by a float64 estimate computed beside the SymPy value, so that an
operation on constants is refused before SymPy evaluates it (``exp(1000)`` or ``10^400``),
and constants that are undefined (``log(0)``, ``tan(pi/2)``), infinite, or not real
(``sqrt(-1)``, ``(-8)^(1/3)``: SymPy's principal root is complex) are refused with their
column.

Examples
--------
>>> import sympy as sp
>>> q1, l1 = sp.symbols("q1 l1")
>>> parse_expression("l1*cos(q1) + 0.5^2", {"q1": q1, "l1": l1})
l1*cos(q1) + 1/4
"""

from __future__ import annotations

import cmath
import difflib
import math
import re
from dataclasses import dataclass
from typing import Callable, Mapping

import sympy as sp

from armkit.errors import ExpressionError

MAX_LENGTH = 4000
"""Longest expression text accepted [characters]."""
MAX_DEPTH = 60
"""Deepest nesting of parentheses, calls, unary signs and powers accepted."""
MAX_EXPONENT = 64
"""Largest absolute value of a constant exponent."""
MAX_DIGITS = 80
"""Longest numeric literal accepted [digits, mantissa and exponent together]."""
MAX_MAGNITUDE = 1e300
"""Largest absolute value of any constant (and 1/MAX_MAGNITUDE the smallest non-zero one)."""
MAX_RATIONAL_DIGITS = 400
"""Longest numerator or denominator of an exact rational constant [digits]."""
MAX_EXPANDED_TERMS = 10_000
"""Most terms ``sympy.expand`` of an accepted expression may produce."""
MAX_EXP_NESTING = 1
"""Deepest nesting of non-constant exponentials (``exp(x)``: 1, ``exp(exp(x))``: 2)."""

_RATIONAL_BITS = math.ceil(MAX_RATIONAL_DIGITS * math.log2(10))
_EXP_ARGUMENT = math.log(MAX_MAGNITUDE)  # exp(z) with Re z beyond this is too large
_MAGNITUDE_BITS = math.ceil(math.log2(MAX_MAGNITUDE)) + 1
_LIMIT_TEXT = f"1e{round(math.log10(MAX_MAGNITUDE))}"
_UNDEFINED = (sp.zoo, sp.nan, sp.oo, -sp.oo)


def _atan2(y: sp.Expr, x: sp.Expr) -> sp.Expr:
    return sp.atan2(y, x)


FUNCTIONS: dict[str, tuple[Callable[..., sp.Expr], int]] = {
    "sin": (sp.sin, 1),
    "cos": (sp.cos, 1),
    "tan": (sp.tan, 1),
    "asin": (sp.asin, 1),
    "acos": (sp.acos, 1),
    "atan": (sp.atan, 1),
    "atan2": (_atan2, 2),
    "sqrt": (sp.sqrt, 1),
    "exp": (sp.exp, 1),
    "log": (sp.log, 1),
    "abs": (sp.Abs, 1),
}
"""Functions an expression may call: name -> (SymPy function, number of arguments)."""

_ESTIMATES: dict[str, Callable[..., complex]] = {
    "sin": cmath.sin, "cos": cmath.cos, "tan": cmath.tan, "asin": cmath.asin,
    "acos": cmath.acos, "atan": cmath.atan, "sqrt": cmath.sqrt, "exp": cmath.exp,
    "log": cmath.log, "abs": lambda z: complex(abs(z)),
    "atan2": lambda y, x: complex(math.atan2(y.real, x.real)),
}

CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi}
"""Names with a fixed value."""

_TOKEN = re.compile(
    r"""
    (?P<space>[ \t\r\n]+)
  | (?P<number>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
  | (?P<name>[A-Za-z][A-Za-z0-9_]*)
  | (?P<op>\*\*|[-+*/^(),])
    """,
    re.VERBOSE | re.ASCII,
)
_GREEK_HINT = {
    "λ": "lambda", "ρ": "rho", "σ": "sigma", "α": "alpha", "β": "beta", "θ": "theta",
    "μ": "mu", "ω": "omega", "τ": "tau", "φ": "phi", "π": "pi", "ε": "epsilon",
}


@dataclass(frozen=True)
class _Token:
    kind: str  # "number" | "name" | "op" | "end"
    text: str
    column: int  # 1-based


@dataclass(frozen=True)
class _Node:
    """A parsed sub-expression.

    Its SymPy value, a float estimate when it is a constant (``None`` otherwise) and its
    nesting of non-constant exponentials.
    """

    value: sp.Expr
    estimate: complex | None
    growth: int = 0


def _why_not_allowed(text: str, position: int) -> str:
    char = text[position]
    if char == "_":
        return "names may not start with '_'"
    if char in "'\"":
        return "string literals are not allowed"
    if char == ".":
        return "attribute access is not allowed"
    if char in "[]{}":
        return f"character {char!r} is not allowed (lists, indexing and sets are not expressions)"
    if char == ":":
        return "character ':' is not allowed (no lambdas, slices or annotations)"
    if char in _GREEK_HINT:
        return f"character {char!r} is not allowed (write Greek letters out: {_GREEK_HINT[char]})"
    if not char.isascii():
        return f"character {char!r} (U+{ord(char):04X}) is not allowed (only ASCII text)"
    return f"character {char!r} is not allowed"


def _tokenize(text: str, fail: Callable[[str, int], ExpressionError]) -> list[_Token]:
    tokens: list[_Token] = []
    position = 0
    while position < len(text):
        match = _TOKEN.match(text, position)
        if match is None:
            raise fail(f"{_why_not_allowed(text, position)} (allowed: numbers, names, "
                       "+ - * / ** ^ ( ) ,)", position + 1)
        kind = match.lastgroup or ""
        if kind != "space":
            tokens.append(_Token(kind, match.group(), position + 1))
        position = match.end()
        if kind in ("name", "number") and position < len(text) and text[position] == ".":
            raise fail("attribute access is not allowed", position + 1)
        if kind == "number" and match.group().endswith(".") and position < len(text) and (
                text[position].isalpha() or text[position] == "_"):
            raise fail("attribute access is not allowed", position)
    tokens.append(_Token("end", "", len(text) + 1))
    return tokens


def _number(token: _Token, fail: Callable[[str, int], ExpressionError]) -> _Node:
    """Return a literal as an exact rational, refusing the too long, large and small."""
    mantissa, _, exponent_text = token.text.lower().partition("e")
    whole, _, fraction = mantissa.partition(".")
    digits = (whole + fraction).lstrip("0")
    if len(whole + fraction) + len(exponent_text.lstrip("+-")) > MAX_DIGITS:
        raise fail(f"number longer than {MAX_DIGITS} digits", token.column)
    if not digits:
        return _Node(sp.Integer(0), 0j)
    exponent = (int(exponent_text) if exponent_text else 0) - len(fraction)
    order = len(digits) + exponent  # 10**(order-1) <= value < 10**order
    limit = int(math.log10(MAX_MAGNITUDE))
    if order - 1 >= limit or order <= -limit:
        raise fail(f"number out of range (expected a size between 1e-{limit} and "
                   f"1e{limit}, got {token.text})", token.column)
    integer = int(digits)
    value = sp.Integer(integer * 10**exponent) if exponent >= 0 else sp.Rational(
        integer, 10**-exponent)
    return _Node(value, complex(float(value)))


class _Parser:
    def __init__(self, text: str, names: Mapping[str, sp.Basic], fail):
        self.names = names
        self.fail = fail
        self.tokens = _tokenize(text, fail)
        self.index = 0
        self.depth = 0

    # -- helpers -------------------------------------------------------------------------
    @property
    def token(self) -> _Token:
        return self.tokens[self.index]

    def take(self) -> _Token:
        token = self.tokens[self.index]
        self.index += 1
        return token

    def accept(self, *ops: str) -> _Token | None:
        if self.token.kind == "op" and self.token.text in ops:
            return self.take()
        return None

    def expect(self, op: str) -> None:
        if self.accept(op) is None:
            raise self.fail(f"expected {op!r}, got {_describe(self.token)}", self.token.column)

    def enter(self, column: int) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self.fail(f"nesting deeper than {MAX_DEPTH} levels", column)

    def checked(self, value: sp.Expr, estimate: complex | None, growth: int, column: int
                ) -> _Node:
        """Refuse undefined, infinite, complex, too large or too long constants."""
        if value in _UNDEFINED or (isinstance(value, (sp.Add, sp.Mul)) and any(
                arg in _UNDEFINED for arg in value.args)):
            raise self.fail("undefined value (division by zero or a function outside its "
                            "domain, e.g. log(0), tan(pi/2))", column)
        if estimate is not None:
            size = abs(estimate)
            if not math.isfinite(size) or size > MAX_MAGNITUDE:
                raise self.fail(f"number too large (expected constants within {_LIMIT_TEXT} in "
                                "size)", column)
            if abs(estimate.imag) > 1e-9 * max(1.0, abs(estimate.real)):
                raise self.fail("not a real number (e.g. sqrt of a negative constant, "
                                "or a fractional power of a negative base)", column)
        coefficient = value.as_coeff_Add()[0] if isinstance(value, sp.Add) else (
            value.as_coeff_Mul()[0] if isinstance(value, sp.Mul) else value)
        if isinstance(coefficient, sp.Rational) and coefficient != 0:
            bits_p, bits_q = abs(coefficient.p).bit_length(), coefficient.q.bit_length()
            if max(bits_p, bits_q) > _RATIONAL_BITS:
                raise self.fail(f"exact number too long (expected a numerator and denominator "
                                f"of at most {MAX_RATIONAL_DIGITS} digits)", column)
            if abs(bits_p - bits_q) > _MAGNITUDE_BITS:
                raise self.fail(f"number out of range (expected constants within {_LIMIT_TEXT}"
                                " in size)", column)
        if isinstance(coefficient, sp.Float) and not abs(coefficient) <= MAX_MAGNITUDE:
            raise self.fail(f"number too large (expected constants within {_LIMIT_TEXT} in "
                            "size)", column)
        return _Node(value, estimate, growth)

    # -- grammar -------------------------------------------------------------------------
    def parse(self) -> sp.Expr:
        if self.token.kind == "end":
            raise self.fail("empty expression (expected a number, a name or '(')", 1)
        node = self.expr()
        if self.token.kind != "end":
            hint = (" (write '*' for a product, e.g. 2*x)"
                    if self.token.kind in ("name", "number") or self.token.text == "(" else "")
            raise self.fail(f"unexpected {_describe(self.token)} (expected an operator or "
                            f"the end){hint}", self.token.column)
        _check_expansion(node.value, self.fail)
        check_shape(node.value, self.fail)
        return node.value

    def expr(self) -> _Node:
        nodes = [self.term()]
        column = self.token.column
        while (op := self.accept("+", "-")) is not None:
            right = self.term()
            nodes.append(right if op.text == "+" else _Node(
                -right.value, None if right.estimate is None else -right.estimate,
                right.growth))
        if len(nodes) == 1:
            return nodes[0]
        estimates = [n.estimate for n in nodes if n.estimate is not None]
        estimate = sum(estimates, 0j) if len(estimates) == len(nodes) else None
        return self.checked(sp.Add(*(n.value for n in nodes)), estimate,
                            max(n.growth for n in nodes), column)

    def term(self) -> _Node:
        first = self.unary()
        factors, estimate, growth = [first.value], first.estimate, first.growth
        column = self.token.column
        while (op := self.accept("*", "/")) is not None:
            right = self.unary()
            if op.text == "/":
                if right.value == 0 or right.estimate == 0 or _is_exact_zero(right):
                    raise self.fail("division by zero (the divisor is exactly 0, though "
                                    "written in another form)" if right.value != 0 else
                                    "division by zero", op.column)
                factors.append(sp.Pow(right.value, -1))
            else:
                factors.append(right.value)
            growth = max(growth, right.growth)
            if estimate is not None and right.estimate is not None:
                estimate = (estimate * right.estimate if op.text == "*"
                            else estimate / right.estimate)
                self.checked(sp.Integer(0), estimate, 0, op.column)  # magnitude so far
            else:
                estimate = None
        if len(factors) == 1:
            return first
        # one n-ary product: a binary chain would re-flatten SymPy's Mul at every factor
        return self.checked(sp.Mul(*factors), estimate, growth, column)

    def unary(self) -> _Node:
        op = self.accept("+", "-")
        if op is None:
            return self.power()
        self.enter(op.column)
        node = self.unary()
        self.depth -= 1
        if op.text == "+":
            return node
        return _Node(-node.value, None if node.estimate is None else -node.estimate,
                     node.growth)

    def power(self) -> _Node:
        base = self.atom()
        op = self.accept("**", "^")
        if op is None:
            return base
        self.enter(op.column)
        exponent = self.unary()
        self.depth -= 1
        return self._power(base, exponent, op.column)

    def _power(self, base: _Node, exponent: _Node, column: int) -> _Node:
        growth = max(base.growth, exponent.growth)
        if exponent.estimate is None:  # x^y, 2^t: an exponential
            growth = 1 + max(base.growth, exponent.growth)
            if growth > MAX_EXP_NESTING:
                raise self.fail(f"exponentials nested more than {MAX_EXP_NESTING} deep "
                                "(a power with a non-constant exponent inside another)", column)
            return self.checked(sp.Pow(base.value, exponent.value), None, growth, column)
        if not abs(exponent.estimate) <= MAX_EXPONENT:
            raise self.fail(f"exponent too large (expected at most {MAX_EXPONENT} in size, got "
                            f"{_short(exponent.estimate)})", column)
        estimate = None
        if base.estimate is not None:
            if exponent.estimate.real < 0 and (base.estimate == 0 or _is_exact_zero(base)):
                raise self.fail("division by zero (zero to a negative power)", column)
            try:
                estimate = self._estimate_power(base.estimate, exponent.estimate, column)
            except (OverflowError, ZeroDivisionError):
                raise self.fail(f"number too large (expected constants within {_LIMIT_TEXT} in "
                                "size)", column) from None
        return self.checked(sp.Pow(base.value, exponent.value), estimate, growth, column)

    def _estimate_power(self, base: complex, exponent: complex, column: int) -> complex:
        if base == 0:
            return 0j if exponent != 0 else 1 + 0j
        # refuse by logarithms first, so that no huge value is ever computed
        if exponent.real * math.log10(abs(base)) > math.log10(MAX_MAGNITUDE) + 1:
            raise OverflowError
        if exponent.imag == 0 and float(exponent.real).is_integer():
            return complex(base ** int(exponent.real))
        return complex(base**exponent)

    def atom(self) -> _Node:
        token = self.take()
        if token.kind == "number":
            return _number(token, self.fail)
        if token.kind == "name":
            return self.name(token)
        if token.kind == "op" and token.text == "(":
            self.enter(token.column)
            node = self.expr()
            self.expect(")")
            self.depth -= 1
            return node
        raise self.fail(f"unexpected {_describe(token)} (expected a number, a name or '(')",
                        token.column)

    def name(self, token: _Token) -> _Node:
        name = token.text
        if self.token.kind == "op" and self.token.text == "(":
            return self.call(token)
        if name in FUNCTIONS:
            raise self.fail(f"function {name!r} needs arguments: {name}(...)", token.column)
        if name in self.names:
            return self._declared(name, token.column)
        if name in CONSTANTS:
            return _Node(CONSTANTS[name], complex(float(CONSTANTS[name])))
        known = sorted(self.names)
        hint = _did_you_mean(name, list(known) + list(CONSTANTS) + list(FUNCTIONS))
        listed = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
        raise self.fail(
            f"unknown name {name!r}{hint} (expected a declared symbol: {listed or 'none'}; "
            "declare symbols in [params] or in the top-level 'symbols' list)",
            token.column,
        )

    def _declared(self, name: str, column: int) -> _Node:
        value = self.names[name]
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = sp.Integer(value) if isinstance(value, int) else sp.Float(value)
        if not isinstance(value, sp.Expr):
            raise self.fail(f"name {name!r} is not a number or symbol", column)
        if value.free_symbols:
            return _Node(value, None)
        try:
            estimate = complex(value.evalf(17))
        except (TypeError, ValueError):
            raise self.fail(f"name {name!r} has no numeric value", column) from None
        return self.checked(value, estimate, 0, column)

    def call(self, token: _Token) -> _Node:
        name = token.text
        if name not in FUNCTIONS:
            known = f"(functions: {', '.join(sorted(FUNCTIONS))})"
            raise self.fail(f"{name!r} is not a function{_did_you_mean(name, list(FUNCTIONS))} "
                            f"{known}", token.column)
        function, arity = FUNCTIONS[name]
        self.enter(self.take().column)
        args = [self.expr()]
        while self.accept(","):
            args.append(self.expr())
        self.expect(")")
        self.depth -= 1
        if len(args) != arity:
            raise self.fail(f"{name}() takes {arity} argument{'s' if arity > 1 else ''}, "
                            f"got {len(args)}", token.column)
        growth = max(a.growth for a in args)
        estimate = None
        values = [a.estimate for a in args if a.estimate is not None]
        if len(values) == len(args):
            if name == "exp" and values[0].real > _EXP_ARGUMENT:
                raise self.fail(f"number too large (expected exp(z) with z at most "
                                f"{_EXP_ARGUMENT:.0f}, got {_short(values[0])})", token.column)
            try:
                estimate = _ESTIMATES[name](*values)
            except (ValueError, ZeroDivisionError, OverflowError):
                raise self.fail(f"undefined value ({name} outside its domain)",
                                token.column) from None
        elif name == "exp":
            growth += 1
            if growth > MAX_EXP_NESTING:
                raise self.fail(f"exponentials nested more than {MAX_EXP_NESTING} deep "
                                "(exp of an expression that holds exp or x^y)", token.column)
        return self.checked(function(*(a.value for a in args)), estimate, growth, token.column)


def _describe(token: _Token) -> str:
    return "end of expression" if token.kind == "end" else repr(token.text)


def _short(value: complex) -> str:
    return f"{value.real:.6g}" if value.imag == 0 else f"{value:.3g}"


def _did_you_mean(word: str, candidates: list[str]) -> str:
    close = difflib.get_close_matches(word[:100], candidates, n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _is_exact_zero(node: _Node) -> bool:
    """Whether a constant that rounds near 0 is exactly 0 (``sin(3)^2 + cos(3)^2 - 1``)."""
    if node.estimate is None or abs(node.estimate) > 1e-9 or node.value.free_symbols:
        return False
    try:
        value = sp.N(node.value, 60)
    except (TypeError, ValueError, ArithmeticError):  # pragma: no cover - defensive
        return False
    return bool(value == 0) or bool(abs(value) < sp.Float("1e-45"))


def check_shape(value: sp.Basic, fail: Callable[[str, int], ExpressionError]) -> None:
    """Refuse an expression, as SymPy has rewritten it, beyond the shape budget.

    SymPy folds ``(x^64)^64`` to ``x^4096`` and keeps ``sin(sin(...))`` as written; what
    armkit then differentiates, expands and simplifies is this rewritten form, so the
    limits of :data:`armkit.symbolic.budgets.EXPRESSION_SHAPE` are applied to it.
    """
    from armkit.symbolic.budgets import EXPRESSION_SHAPE as budget

    functions: set[sp.Basic] = set()
    memo: dict[sp.Basic, tuple[int, int]] = {}

    def walk(expr: sp.Basic) -> tuple[int, int]:
        """Return (function nesting, polynomial degree in function atoms) of ``expr``."""
        if expr in memo:
            return memo[expr]
        if not expr.args or not expr.free_symbols:
            result = (0, 0)
        elif isinstance(expr, sp.Function):
            functions.add(expr)
            nesting = 1 + max(walk(a)[0] for a in expr.args)
            result = (nesting, 1)
        elif isinstance(expr, sp.Pow):
            nesting, degree = walk(expr.base)
            walk(expr.exp)
            n = abs(int(expr.exp)) if expr.exp.is_Integer else 1
            if n > budget.max_exponent:
                raise fail(f"exponent too large after simplification: {n} (expected at most "
                           f"{budget.max_exponent}; SymPy writes (x^a)^b as x^(a*b))", 1)
            result = (nesting, degree * n)
        else:
            parts = [walk(a) for a in expr.args]
            nesting = max(p[0] for p in parts)
            combine = sum if isinstance(expr, sp.Mul) else max
            result = (nesting, combine(p[1] for p in parts))
        if result[0] > budget.max_function_nesting:
            raise fail(f"functions nested {result[0]} deep (expected at most "
                       f"{budget.max_function_nesting}, e.g. sin(cos(q1)))", 1)
        if result[1] > budget.max_function_degree:
            raise fail(f"a product of {result[1]} sines, cosines or other functions (expected "
                       f"a degree of at most {budget.max_function_degree}: its derivatives "
                       "and simplification would take hours)", 1)
        memo[expr] = result
        return result

    walk(value)
    if len(functions) > budget.max_distinct_functions:
        raise fail(f"{len(functions)} different function terms such as sin(k*q1) (expected at "
                   f"most {budget.max_distinct_functions})", 1)


def _check_expansion(value: sp.Expr, fail: Callable[[str, int], ExpressionError]) -> None:
    """Refuse expressions whose ``expand`` would exceed :data:`MAX_EXPANDED_TERMS` terms."""
    memo: dict[sp.Basic, int] = {}

    def terms(expr: sp.Basic) -> int:
        if expr in memo:
            return memo[expr]
        if isinstance(expr, sp.Add):
            count = sum(terms(a) for a in expr.args)
        elif isinstance(expr, sp.Mul):
            count = 1
            for a in expr.args:
                count = min(count * terms(a), MAX_EXPANDED_TERMS + 1)
        elif isinstance(expr, sp.Pow) and expr.exp.is_Integer:
            k, n = terms(expr.base), abs(int(expr.exp))
            count = 1 if k == 1 else min(math.comb(n + k - 1, k - 1), MAX_EXPANDED_TERMS + 1)
        else:
            for a in expr.args:
                terms(a)
            count = 1
        if count > MAX_EXPANDED_TERMS:
            raise fail(f"expression too large: expanding it would give more than "
                       f"{MAX_EXPANDED_TERMS} terms", 1)
        memo[expr] = count
        return count

    terms(value)


def parse_expression(
    text: str,
    names: Mapping[str, sp.Basic],
    *,
    source: str | None = None,
    line: int | None = None,
    what: str = "expression",
) -> sp.Expr:
    """Parse ``text`` into a SymPy expression over the declared ``names``.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"l1*cos(q1) + l2*cos(q1 + q2)"``.
    names : mapping of str to sympy.Expr
        The symbols (or constants) the expression may use; ``pi`` and :data:`FUNCTIONS`
        are always known, a name given here takes precedence over ``pi``.
    source, line : optional
        Where the text came from, for the error message.
    what : str
        What the text is, for the error message (``"[constraints] h[1]"``).

    Returns
    -------
    sympy.Expr

    Raises
    ------
    armkit.errors.ExpressionError
        For anything outside the grammar or the limits of this module, naming the column.

    Examples
    --------
    >>> parse_expression("2^", {})
    Traceback (most recent call last):
    ...
    armkit.errors.ExpressionError: expression '2^': unexpected end of expression ... at column 3
    >>> parse_expression("__import__('os')", {})
    Traceback (most recent call last):
    ...
    armkit.errors.ExpressionError: expression "__import__('os')": names may not start with '_' ...
    """

    def fail(message: str, column: int) -> ExpressionError:
        shown = text if len(text) <= 60 else text[:57] + "..."
        return ExpressionError(f"{what} {shown!r}: {message} at column {column}", source, line)

    if not isinstance(text, str):
        raise ExpressionError(f"{what}: expected a string, got {type(text).__name__}",
                              source, line)
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"{what}: expression too long (expected at most {MAX_LENGTH} "
                              f"characters, got {len(text)})", source, line)
    try:
        return _Parser(text, names, fail).parse()
    except RecursionError:  # pragma: no cover - MAX_DEPTH keeps far from the limit
        raise fail(f"nesting too deep (at most {MAX_DEPTH} levels)", 1) from None
