"""Straight-line kernel bodies emitted as LLVM IR inside numba kernels (fast first compile).

numba types and lowers every arithmetic operation of a kernel one by one through its
generic overload machinery, which costs milliseconds per operation: a 6-DOF arm's
``u(q, dq, ddq)`` (about 1,200 operations after CSE) took seconds to compile, almost all
of it there. The body of a generated kernel is plain arithmetic on float64 scalars, so
:func:`straight_body` emits it directly as LLVM instructions in one numba intrinsic:
numba types one call instead of a thousand, LLVM optimizes the same instructions as
before (numba's ``fastmath`` rewrite applies to them as to its own), and the kernel caches
on disk as before.

The body is given as the Python source that the code printer wrote (``name = value``
statements and the output values), parsed with :mod:`ast` and emitted in Python's own
evaluation order: ``+``, ``-``, ``*``, ``/``, unary minus, and ``**`` with an integer
exponent (by repeated squaring, as numba lowers a literal integer power). A body with
anything else is refused (:func:`supported` is false) and the kernel keeps numba's own
lowering of the Python source.
"""

from __future__ import annotations

import ast
from typing import Sequence

_BINARY = {ast.Add: "fadd", ast.Sub: "fsub", ast.Mult: "fmul", ast.Div: "fdiv"}


def _supported(node: ast.AST) -> bool:
    if isinstance(node, ast.BinOp):
        if isinstance(node.op, ast.Pow):
            exponent = node.right
            if isinstance(exponent, ast.UnaryOp) and isinstance(exponent.op, ast.USub):
                exponent = exponent.operand
            return (isinstance(exponent, ast.Constant) and type(exponent.value) is int
                    and _supported(node.left))
        return type(node.op) in _BINARY and _supported(node.left) and _supported(node.right)
    if isinstance(node, ast.UnaryOp):
        return isinstance(node.op, (ast.USub, ast.UAdd)) and _supported(node.operand)
    if isinstance(node, ast.Name):
        return True
    return isinstance(node, ast.Constant) and type(node.value) in (int, float)


def supported(statements: Sequence[tuple[str, str]], outputs: Sequence[str]) -> bool:
    """Whether every statement value and output is arithmetic :func:`straight_body` emits.

    Examples
    --------
    >>> supported([("_t0", "_a0_0**2 - 3*_a0_1")], ["_t0/2"])
    True
    >>> supported([], ["math.sqrt(_a0_0)"])
    False
    """
    try:
        trees = [ast.parse(v, mode="eval").body for _, v in statements]
        trees += [ast.parse(v, mode="eval").body for v in outputs]
    except SyntaxError:
        return False
    return all(_supported(t) for t in trees)


def straight_body(inputs: Sequence[str], statements: Sequence[tuple[str, str]],
                  outputs: Sequence[str], cells: Sequence[Sequence[int]],
                  trig: Sequence[tuple[int, int]] | None = None):
    """Return a numba intrinsic ``body(values, out, row)`` that runs the statements.

    Parameters
    ----------
    inputs : sequence of str
        The names the statements read, in the order of the ``values`` tuple.
    statements : sequence of (str, str)
        ``name = value`` assignments, each value Python arithmetic source.
    outputs : sequence of str
        The output values, stored in order.
    cells : sequence of sequence of int
        The index in ``out`` of each output after ``row`` (``(i,)`` for a batch's
        ``out[row, i]``; the matrix cell for a one-state kernel, ``row`` unused).

    trig : sequence of (int, int), optional
        Give it for the batch form: ``body(arrays, t, out, row, column)`` then reads input
        ``_a{k}_{i}`` itself as ``arrays[k][row, i]`` and ``_s{k}_{i}``/``_c{k}_{i}`` as
        ``t[2j, column]``/``t[2j + 1, column]``, ``(k, i)`` being ``trig[j]`` (so numba
        types one call per state, not one load per input).

    Returns
    -------
    numba intrinsic
        ``body(values, out, row)``: ``values`` a tuple of float64, ``out`` a float64
        array, ``row`` an integer; stores every output. With ``trig``, the batch form.
    """
    from numba import types
    from numba.core import cgutils
    from numba.extending import intrinsic

    parsed = [(name, ast.parse(value, mode="eval").body) for name, value in statements]
    results = [ast.parse(value, mode="eval").body for value in outputs]
    batch = all(len(c) == 1 for c in cells)
    arrays_form = trig is not None
    trig_rows = {pair: j for j, pair in enumerate(trig or ())}

    def emit(builder, node, names, double):
        if isinstance(node, ast.Name):
            return names[node.id]
        if isinstance(node, ast.Constant):
            return double(float(node.value))
        if isinstance(node, ast.UnaryOp):
            value = emit(builder, node.operand, names, double)
            return builder.fneg(value) if isinstance(node.op, ast.USub) else value
        if isinstance(node.op, ast.Pow):
            return _power(builder, emit(builder, node.left, names, double), node.right, double)
        left = emit(builder, node.left, names, double)
        right = emit(builder, node.right, names, double)
        return getattr(builder, _BINARY[type(node.op)])(left, right)

    @intrinsic
    def body(typingctx, values, out, row):
        signature = types.void(values, out, row)

        def codegen(context, builder, sig, args):
            tuple_value, out_value, row_value = args
            names = {name: builder.extract_value(tuple_value, i)
                     for i, name in enumerate(inputs)}
            _emit_all(context, builder, names, sig.args[1], out_value, row_value)
            return context.get_dummy_value()

        return signature, codegen

    @intrinsic
    def batch_body(typingctx, arrays, trig, out, row, column):
        signature = types.void(arrays, trig, out, row, column)

        def codegen(context, builder, sig, args):
            arrays_value, trig_value, out_value, row_value, column_value = args
            trig_type = sig.args[1]
            trig_array = context.make_array(trig_type)(context, builder, trig_value)
            names = {}
            for name in inputs:  # _a{k}_{i}: a{k}[row, i]; _s/_c{k}_{i}: trig[2j(+1), column]
                kind = name[1]
                k, i = (int(part) for part in name[2:].split("_"))
                if kind == "a":
                    array_type = sig.args[0][k]
                    array = context.make_array(array_type)(
                        context, builder, builder.extract_value(arrays_value, k))
                    pointer = cgutils.get_item_pointer(
                        context, builder, array_type, array,
                        [row_value, context.get_constant(types.intp, i)])
                else:
                    line = 2 * trig_rows[(k, i)] + (kind == "c")
                    pointer = cgutils.get_item_pointer(
                        context, builder, trig_type, trig_array,
                        [context.get_constant(types.intp, line), column_value])
                names[name] = builder.load(pointer)
            _emit_all(context, builder, names, sig.args[2], out_value, row_value)
            return context.get_dummy_value()

        return signature, codegen

    def _emit_all(context, builder, names, out_type, out_value, row_value):
        def double(x: float):
            return context.get_constant(types.float64, x)

        for name, tree in parsed:
            names[name] = emit(builder, tree, names, double)
        array = context.make_array(out_type)(context, builder, out_value)
        for tree, cell in zip(results, cells, strict=True):
            index = [row_value] if batch else []
            index += [context.get_constant(types.intp, c) for c in cell]
            pointer = cgutils.get_item_pointer(context, builder, out_type, array, index)
            builder.store(emit(builder, tree, names, double), pointer)

    if batch and arrays_form:
        return batch_body
    return body


def _power(builder, base, exponent_node: ast.AST, double):
    """Emit ``base ** n`` for an integer literal ``n``, by repeated squaring (as numba does)."""
    negative = isinstance(exponent_node, ast.UnaryOp)
    node = exponent_node.operand if isinstance(exponent_node, ast.UnaryOp) else exponent_node
    exponent = node.value if isinstance(node, ast.Constant) and type(node.value) is int else 0
    result = None
    square = base
    while exponent:
        if exponent & 1:
            result = square if result is None else builder.fmul(result, square)
        exponent >>= 1
        if exponent:
            square = builder.fmul(square, square)
    if result is None:
        result = double(1.0)
    return builder.fdiv(double(1.0), result) if negative else result


__all__ = ["straight_body", "supported"]
