"""The safe expression parser (armkit.symbolic.parser): grammar, limits, and hypothesis properties.

Two routes to the same SymPy value: random trees of the grammar (docs/spec-format.md) are printed
as text and parsed, and the same trees are built directly with SymPy's operators; they
must agree. Random text must never raise anything but ExpressionError, never run Python,
and whatever it accepts stays inside the documented limits.
"""

from __future__ import annotations

import ast
import builtins
import contextlib
import math
import os
import re
import subprocess
import warnings
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import assume, given
from hypothesis import strategies as st

from armkit.errors import ExpressionError, SpecError
from armkit.symbolic import parser as E
from armkit.symbolic.parser import parse_expression

x, y, z = sp.symbols("x y z", real=True)
NAMES = {"x": x, "y": y, "z": z}


def parse(text: str, names=NAMES) -> sp.Expr:
    return parse_expression(text, names)


# -------------------------------------------------------------------------------------------
# the grammar, case by case
# -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("text, expected", [
    ("1 + 2*3", sp.Integer(7)),
    ("2^3^2", sp.Integer(512)),              # right-associative
    ("2**3**2", sp.Integer(512)),
    ("-x^2", -x**2),                         # unary minus binds looser than ^
    ("(-x)^2", x**2),
    ("2^-1", sp.Rational(1, 2)),
    ("x/y*z", x * z / y),                    # left-associative
    ("x - y - z", x - y - z),
    ("--x", x),
    ("+x", x),
    ("0.5", sp.Rational(1, 2)),
    (".25e1", sp.Rational(5, 2)),
    ("1E-3", sp.Rational(1, 1000)),
    ("pi/2", sp.pi / 2),
    ("atan2(y, x)", sp.atan2(y, x)),
    ("abs(x)", sp.Abs(x)),
    ("sqrt(x^2)", sp.Abs(x)),
    ("exp(0)", sp.Integer(1)),
    ("sin(x)^2 + cos(x)^2", sp.sin(x)**2 + sp.cos(x)**2),
    ("  x\t+\n1 ", x + 1),
])
def test_grammar(text, expected):
    assert parse(text) == expected


def test_declared_names_take_precedence_over_pi():
    p = sp.Symbol("p")
    assert parse_expression("pi", {"pi": p}) == p


def test_declared_numeric_name():
    assert parse_expression("g0*2", {"g0": sp.Float(9.81)}) == sp.Float(19.62)
    assert parse_expression("g0*2", {"g0": 9.81}) == sp.Float(19.62)
    assert parse_expression("n + 1", {"n": 3}) == 4
    with pytest.raises(ExpressionError, match="name 'f' is not a number or symbol"):
        parse_expression("f", {"f": sp.Function("f")})


@pytest.mark.parametrize("text, message", [
    ("", "empty expression"),
    ("x +", "unexpected end of expression"),
    ("(x", "expected '\\)', got end of expression"),
    ("x)", r"unexpected '\)'"),
    ("2x", r"write '\*' for a product"),
    ("x y", r"write '\*' for a product"),
    ("sin", "function 'sin' needs arguments"),
    ("sin(x, y)", r"sin\(\) takes 1 argument, got 2"),
    ("atan2(x)", r"atan2\(\) takes 2 arguments, got 1"),
    ("sinn(x)", "'sinn' is not a function \\(did you mean 'sin'\\?\\)"),
    ("xx", "unknown name 'xx' \\(did you mean 'x'\\?\\)"),
    ("w", "unknown name 'w'.*declare symbols in \\[params\\]"),
    ("x//y", "unexpected '/'"),
    ("x % y", "character '%' is not allowed"),
    ("x == y", "character '=' is not allowed"),
    ("x!", "character '!' is not allowed"),
    ("x;y", "character ';' is not allowed"),
    ("[x]", "character '\\[' is not allowed"),
    ("{x}", "character '\\{' is not allowed"),
    ("λ", "write Greek letters out: lambda"),
    ("١", "only ASCII text"),
    ("x\u00a0+ 1", "U\\+00A0"),
])
def test_outside_the_grammar(text, message):
    with pytest.raises(ExpressionError, match=message):
        parse(text)


@pytest.mark.parametrize("text, message", [
    ("__import__('os').system('echo hacked')", "names may not start with '_'"),
    ("x.__class__", "attribute access is not allowed"),
    ("x.real", "attribute access is not allowed"),
    ("1.real", "attribute access is not allowed"),
    ("().__class__.__bases__", "attribute access is not allowed"),
    ("x.__class__.__bases__[0].__subclasses__()", "attribute access is not allowed"),
    ("lambda: 1", "character ':' is not allowed"),
    ("lambda x: x", "character ':' is not allowed"),
    ("'abc'", "string literals are not allowed"),
    ('"abc"', "string literals are not allowed"),
    ("eval('1')", "string literals are not allowed"),
    ("eval(x)", "'eval' is not a function"),
    ("getattr(x, y)", "'getattr' is not a function"),
    ("exec", "unknown name 'exec'"),
    ("open('/etc/passwd')", "string literals are not allowed"),
    ("open(x)", "'open' is not a function"),
    ("os.system", "attribute access is not allowed"),
    ("Symbol(x)", "'Symbol' is not a function"),
    ("Function(x)(y)", "'Function' is not a function"),
    ("x if y else z", "unexpected 'if'"),
    ("[c for c in ()]", "character '\\[' is not allowed"),
    ("x @ y", "character '@' is not allowed"),
    ("f`x`", "character '`' is not allowed"),
])
def test_code_execution_attempts_are_refused(text, message):
    with pytest.raises(ExpressionError, match=message):
        parse(text)


def test_error_names_the_column_source_line_and_what():
    with pytest.raises(ExpressionError) as info:
        parse_expression("l1*cos(q1) + $", {"l1": x, "q1": y}, source="arm.toml", line=7,
                         what="[[robot.bodies]] com[0]")
    error = info.value
    assert isinstance(error, SpecError) and isinstance(error, ValueError)
    assert (error.source, error.line) == ("arm.toml", 7)
    assert str(error).startswith("arm.toml:7: [[robot.bodies]] com[0] 'l1*cos(q1) + $': ")
    assert str(error).endswith("at column 14")


def test_non_string_input():
    with pytest.raises(ExpressionError, match="expected a string, got int"):
        parse_expression(3, {})  # type: ignore[arg-type]


# -------------------------------------------------------------------------------------------
# the limits, one by one
# -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("text, message", [
    ("x" + "+x" * (E.MAX_LENGTH // 2), "expression too long"),
    ("(" * (E.MAX_DEPTH + 1) + "x" + ")" * (E.MAX_DEPTH + 1), "nesting deeper than 60"),
    ("sin(" * (E.MAX_DEPTH + 1) + "x" + ")" * (E.MAX_DEPTH + 1), "nesting deeper than 60"),
    ("-" * (E.MAX_DEPTH + 1) + "x", "nesting deeper than 60"),
    ("x" + "^x" * (E.MAX_DEPTH + 1), "nesting deeper than 60|exponentials nested"),
    ("1" * (E.MAX_DIGITS + 1), "number longer than 80 digits"),
    ("1e999999", "number out of range"),
    ("1e-400", "number out of range"),
    ("x^65", "exponent too large"),
    ("x^-65", "exponent too large"),
    ("2^64^64", "exponent too large"),
    ("9^64^64^64", "exponent too large"),
    ("sin(10^400)", "exponent too large"),
    ("10^64*10^64*10^64*10^64*10^64", "number too large"),
    ("(2^64)^64", "number too large"),
    ("exp(1000)", "number too large"),
    ("exp(exp(exp(10)))", "number too large"),
    ("exp(690)*exp(690)", "number too large"),
    ("exp(exp(x))", "exponentials nested more than 1 deep"),
    ("2^(2^x)", "exponentials nested more than 1 deep"),
    ("x^(x^x)", "exponentials nested more than 1 deep"),
    ("exp(x)^y", "exponentials nested more than 1 deep"),
    ("(x+y+z+1)^64", "expanding it would give more than 10000 terms"),
    ("*".join(f"({v}+{k})" for v in "xyz" for k in range(1, 6)),
     "expanding it would give more than 10000 terms"),
    ("(2/3)^64*(5/7)^64*(11/13)^64*(17/19)^64*(23/29)^64*(31/37)^64*(41/43)^64",
     "exact number too long"),
    ("x*" + "*".join(["3^40"] * 30), "exact number too long|number out of range"),
    ("1/0", "division by zero"),
    ("1/(x-x)", "division by zero"),
    ("0^-1", "division by zero"),
    ("log(0)", "undefined value"),
    ("tan(pi/2)", "undefined value"),
    ("atan2(0, 0)", "undefined value"),
    ("sqrt(-1)", "not a real number"),
    ("(-8)^(1/3)", "not a real number"),
    ("asin(2)", "not a real number"),
    ("log(-1)", "not a real number"),
])
def test_limits(text, message):
    with pytest.raises(ExpressionError, match=message):
        parse(text)


@pytest.mark.parametrize("text", [
    "x^64", "(1+x)^64", "(x+y+z)^64", "2^x", "exp(-x^2)", "exp(exp(5))", "1e299*10",
    "1e-300", "9^64", "sqrt(2)^64", "sin(1e80)", "x^(1/3)^64", "exp(690)",
    "+".join(f"sqrt({i})" for i in range(2, 300)),
    "*".join(["(x+y)"] * 13),
])
def test_within_limits(text):
    value = parse(text)
    assert isinstance(value, sp.Expr)


def test_long_flat_input_is_fast_enough_to_build():
    """Sums and products are built n-ary (one flatten), not as binary chains."""
    names = {f"a{i}": sp.Symbol(f"a{i}") for i in range(700)}
    total = parse_expression("+".join(names)[: E.MAX_LENGTH], names)
    product = parse_expression("*".join(names)[: E.MAX_LENGTH - 4], names)
    assert len(total.args) > 500 and len(product.args) > 500


# -------------------------------------------------------------------------------------------
# property: text from the grammar parses to the independently built tree
# -------------------------------------------------------------------------------------------
ATOM, POWER, UNARY, TERM, EXPR = 5, 4, 3, 2, 1  # binding strength of each printed form
FUNCTION_NAMES = ["sin", "cos", "tan", "atan", "sqrt", "exp", "abs", "atan2"]


def _numbers():
    return st.one_of(
        st.integers(1, 12).map(str),
        st.sampled_from(["0.5", "2.5", "1e-1", "1.5E1", ".75", "3."]),
    ).map(lambda t: ("num", t))


def _leaves():
    return st.one_of(_numbers(), st.sampled_from(["x", "y", "z"]).map(lambda n: ("name", n)),
                     st.just(("pi",)))


def _exponents():
    small = st.sampled_from(["0", "1", "2", "3", "0.5"]).map(lambda t: ("num", t))
    name = st.sampled_from(["x", "y"]).map(lambda n: ("name", n))
    return st.one_of(small, small.map(lambda s: ("neg", s)), name,
                     st.tuples(small, small).map(lambda p: ("pow", p[0], p[1])))


def _extend(children):
    return st.one_of(
        st.tuples(st.sampled_from(["add", "sub", "mul", "div"]), children, children),
        st.tuples(st.just("neg"), children),
        st.tuples(st.just("pos"), children),
        st.tuples(st.just("pow"), children, _exponents()),
        st.tuples(st.just("call"), st.sampled_from(FUNCTION_NAMES[:-1]), children),
        st.tuples(st.just("call2"), st.just("atan2"), children, children),
    )


TREES = st.recursive(_leaves(), _extend, max_leaves=12)


def render(tree, need: int = EXPR) -> str:
    """Print ``tree`` with the fewest parentheses the grammar needs."""
    kind = tree[0]
    if kind == "num":
        text, own = tree[1], ATOM
    elif kind == "name":
        text, own = tree[1], ATOM
    elif kind == "pi":
        text, own = "pi", ATOM
    elif kind in ("add", "sub"):
        op = " + " if kind == "add" else " - "
        text, own = render(tree[1], EXPR) + op + render(tree[2], TERM), EXPR
    elif kind in ("mul", "div"):
        op = "*" if kind == "mul" else "/"
        text, own = render(tree[1], TERM) + op + render(tree[2], UNARY), TERM
    elif kind in ("neg", "pos"):
        text, own = ("-" if kind == "neg" else "+") + render(tree[1], UNARY), UNARY
    elif kind == "pow":
        text, own = render(tree[1], ATOM) + "^" + render(tree[2], UNARY), POWER
    elif kind == "call":
        text, own = f"{tree[1]}({render(tree[2])})", ATOM
    else:  # call2
        text, own = f"{tree[1]}({render(tree[2])}, {render(tree[3])})", ATOM
    return text if own >= need else f"({text})"


def build(tree) -> sp.Expr:
    """Build ``tree`` with SymPy's own operators (the independent route)."""
    kind = tree[0]
    if kind == "num":
        return sp.Rational(tree[1])
    if kind == "name":
        return NAMES[tree[1]]
    if kind == "pi":
        return sp.pi
    if kind in ("add", "sub", "mul", "div"):
        a, b = build(tree[1]), build(tree[2])
        return {"add": a + b, "sub": a - b, "mul": a * b}[kind] if kind != "div" else a / b
    if kind == "neg":
        return -build(tree[1])
    if kind == "pos":
        return build(tree[1])
    if kind == "pow":
        return build(tree[1]) ** build(tree[2])
    functions = {"sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "atan": sp.atan,
                 "sqrt": sp.sqrt, "exp": sp.exp, "abs": sp.Abs, "atan2": sp.atan2}
    return functions[tree[1]](*(build(t) for t in tree[2:]))


def _same(a: sp.Expr, b: sp.Expr) -> bool:
    if a == b:
        return True
    for point in ({x: sp.Rational(3, 7), y: sp.Rational(-5, 3), z: sp.Rational(11, 13)},
                  {x: sp.Rational(-2, 9), y: sp.Rational(7, 5), z: sp.Rational(1, 3)}):
        va, vb = complex(a.subs(point).evalf(30)), complex(b.subs(point).evalf(30))
        if not (math.isfinite(abs(va)) and math.isfinite(abs(vb))):
            continue
        if abs(va - vb) > 1e-9 * max(1.0, abs(va)):
            return False
    return True


LIMIT_MESSAGES = re.compile(
    "division by zero|undefined value|not a real number|number too large|number out of "
    "range|exponent too large|exact number too long|exponentials nested|expanding it")


@given(TREES)
def test_grammar_trees_parse_to_the_independently_built_value(tree):
    text = render(tree)
    try:
        parsed = parse(text)
    except ExpressionError as exc:
        # only a documented limit may refuse text of the grammar
        assert LIMIT_MESSAGES.search(str(exc)), (text, str(exc))
        assume(False)
        return
    try:
        built = build(tree)
    except (ZeroDivisionError, ValueError):  # pragma: no cover - sympy does not raise here
        assume(False)
        return
    assert _same(parsed, built), (text, parsed, built)


@given(TREES, st.randoms(use_true_random=False))
def test_spacing_and_redundant_parentheses_do_not_matter(tree, rng):
    text = render(tree)
    spaced = "".join(  # spaces after operators, but not inside a number's exponent (1e-3)
        c + (" " * rng.randint(0, 2) if c in "+-*/(),^" and text[i - 1:i] not in "eE" else "")
        for i, c in enumerate(text))
    try:
        a = parse(text)
    except ExpressionError:
        assume(False)
        return
    assert parse(spaced) == a
    assert parse(f"(({text}))") == a


# -------------------------------------------------------------------------------------------
# property: random text never crashes, never executes, stays within the limits
# -------------------------------------------------------------------------------------------
class Executed(BaseException):
    """Raised by the patched eval/exec/system: something tried to run code."""


@contextlib.contextmanager
def no_execution():
    """Make every way of running code (or of parsing text as SymPy) raise :class:`Executed`."""
    import sympy.parsing.sympy_parser as sympy_parser

    def refuse(*args, **kwargs):
        raise Executed(args)

    with pytest.MonkeyPatch.context() as patch:
        for target, name in ((builtins, "eval"), (builtins, "exec"), (builtins, "compile"),
                             (os, "system"), (os, "popen"), (subprocess, "Popen"),
                             (sp, "sympify"), (sp, "parse_expr"), (sympy_parser, "parse_expr"),
                             (sympy_parser, "eval_expr")):
            patch.setattr(target, name, refuse, raising=False)
        yield


ALPHABET = st.sampled_from(
    list("xyz0123456789.eE+-*/^(),  _'\"[]{}:;=<>!@#$%&|~`\\?") +
    ["**", "pi", "sin(", "atan2(", "exp(", "sqrt(", "__import__", "lambda", "os.system",
     "1e400", "^64", "9^9^9", "exp(exp(", "((((((", "\n", "λ", "\u00a0", "\x00"])
GRAMMARISH = st.lists(ALPHABET, max_size=40).map("".join)


def _check_structure(value: sp.Expr) -> None:
    """Check what the limits promise of any accepted expression."""
    assert isinstance(value, sp.Expr)
    for atom in value.atoms(sp.Number):
        if isinstance(atom, sp.Rational):
            assert max(abs(atom.p).bit_length(), atom.q.bit_length()) <= E._RATIONAL_BITS
        assert abs(complex(atom)) <= E.MAX_MAGNITUDE
    assert not value.has(sp.zoo, sp.nan, sp.oo, -sp.oo)
    for power in value.atoms(sp.Pow):
        if power.exp.is_number and power.base.free_symbols:
            assert abs(complex(power.exp)) <= E.MAX_EXPONENT * E.MAX_EXPONENT
    assert _tree_depth(value) <= 3 * E.MAX_DEPTH + 5


def _tree_depth(value: sp.Basic) -> int:
    return 1 + max((_tree_depth(a) for a in value.args), default=0)


@given(GRAMMARISH)
def test_grammarish_text_only_raises_expression_error(text):
    try:
        with no_execution():
            value = parse(text)
    except ExpressionError as exc:
        assert str(exc).count("\n") == 0 or "\n" in text
        return
    _check_structure(value)


@given(st.text(max_size=60))
def test_arbitrary_text_only_raises_expression_error(text):
    try:
        with no_execution():
            value = parse(text)
    except ExpressionError:
        return
    _check_structure(value)


@given(st.integers(0, E.MAX_DEPTH + 20), st.sampled_from(["(", "sin(", "-", "exp(", "sqrt("]))
def test_deep_nesting_is_refused_or_bounded(depth, opener):
    closer = ")" if opener.endswith("(") else ""
    text = opener * depth + "x" + closer * depth
    try:
        value = parse(text)
    except ExpressionError as exc:
        if "functions nested" in str(exc):  # the shape budget after SymPy's rewriting
            from armkit.symbolic.budgets import EXPRESSION_SHAPE

            assert depth > EXPRESSION_SHAPE.max_function_nesting
            return
        assert "nesting deeper" in str(exc) or "exponentials nested" in str(exc)
        assert depth > E.MAX_DEPTH or opener == "exp("
        return
    assert depth <= E.MAX_DEPTH
    _check_structure(value)


def test_no_eval_exec_or_parse_expr_in_src():
    """Python's evaluators and SymPy's text parser are called nowhere in src/.

    sympify on user text is caught at run time by the bad-input tests, which refuse it.
    """
    forbidden = {"eval", "exec", "parse_expr", "literal_eval", "__import__", "eval_expr"}
    src = Path(__file__).resolve().parents[2] / "src" / "armkit"
    offenders = []
    for path in src.rglob("*.py"):
        with warnings.catch_warnings():  # another module's invalid escape is not our business
            warnings.simplefilter("ignore")
            tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                name = getattr(node.func, "id", None) or getattr(node.func, "attr", None)
                if name in forbidden:
                    offenders.append(f"{path.relative_to(src)}:{node.lineno}: {name}(...)")
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for alias in node.names:
                    if alias.name in forbidden or alias.name == "sympy_parser":
                        offenders.append(f"{path.relative_to(src)}:{node.lineno}: import "
                                         f"{alias.name}")
    assert not offenders, "\n".join(offenders)
