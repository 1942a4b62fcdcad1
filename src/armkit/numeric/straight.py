"""Which generated kernel bodies are straight-line float64 arithmetic.

numba types and lowers every arithmetic operation of a kernel one by one through its
generic overload machinery, which costs milliseconds per operation: a 6-DOF arm's
``u(q, dq, ddq)`` (about 1,200 operations after CSE) took seconds to compile, almost all
of it there. A body that is plain arithmetic on float64 scalars (:func:`supported`) is
therefore compiled by LLVM directly (:mod:`armkit.numeric.native`, the whole batched loop
as one IR function; numba is not imported); a body with anything else keeps numba's own
lowering of the Python source.

The body is given as the Python source that the code printer wrote (``name = value``
statements and the output values), parsed with :mod:`ast`; supported are ``+``, ``-``,
``*``, ``/``, unary minus and plus, and ``**`` with an integer exponent.
"""

from __future__ import annotations

import ast
import functools
from typing import Sequence

BINARY = {ast.Add: "fadd", ast.Sub: "fsub", ast.Mult: "fmul", ast.Div: "fdiv"}
"""The binary operators a native body may hold, and their LLVM instructions."""


def _supported(node: ast.AST) -> bool:
    if isinstance(node, ast.BinOp):
        if isinstance(node.op, ast.Pow):
            exponent = node.right
            if isinstance(exponent, ast.UnaryOp) and isinstance(exponent.op, ast.USub):
                exponent = exponent.operand
            return (isinstance(exponent, ast.Constant) and type(exponent.value) is int
                    and _supported(node.left))
        return type(node.op) in BINARY and _supported(node.left) and _supported(node.right)
    if isinstance(node, ast.UnaryOp):
        return isinstance(node.op, (ast.USub, ast.UAdd)) and _supported(node.operand)
    if isinstance(node, ast.Name):
        return True
    return isinstance(node, ast.Constant) and type(node.value) in (int, float)


def supported(statements: Sequence[tuple[str, str]], outputs: Sequence[str]) -> bool:
    """Whether every statement value and output is arithmetic that the native emitter takes.

    Examples
    --------
    >>> supported([("_t0", "_a0_0**2 - 3*_a0_1")], ["_t0/2"])
    True
    >>> supported([], ["math.sqrt(_a0_0)"])
    False
    """
    trees = parse(tuple(v for _, v in statements) + tuple(outputs))
    return trees is not None and all(_supported(t) for t in trees)


@functools.lru_cache(maxsize=16)
def parse(values: tuple[str, ...]) -> tuple[ast.expr, ...] | None:
    """Return the expression trees of ``values`` (None: one is not a Python expression).

    One parse of all of them as lines of a module (a thousand separate parses cost ten
    times more); kept for the last few kernels, whose values are parsed again to emit them.
    """
    if not any("\n" in v or "\r" in v for v in values):
        try:
            module = ast.parse("\n".join(f"({v})" for v in values))
        except SyntaxError:
            pass
        else:
            if len(module.body) == len(values) and all(
                    isinstance(line, ast.Expr) for line in module.body):
                return tuple(line.value for line in module.body)  # type: ignore[attr-defined]
    try:
        return tuple(ast.parse(v, mode="eval").body for v in values)
    except SyntaxError:
        return None


__all__ = ["parse", "supported"]
