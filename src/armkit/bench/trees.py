"""Numeric values of large SymPy expression trees over a batch, each distinct node once.

Used by :mod:`armkit.bench.symbolic` to evaluate every side's symbolic result at the same
states: a recursive Newton–Euler expansion or skidy's matrix products share subtrees, and
their printed size (millions of nodes, which ``lambdify`` would print and compile) is far
larger than their number of distinct nodes.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

_FUNCTIONS = {sp.sin: np.sin, sp.cos: np.cos, sp.tan: np.tan, sp.exp: np.exp,
              sp.Abs: np.abs, sp.sign: np.sign}


def evaluate(exprs, env: dict) -> tuple[list[np.ndarray], int]:
    """Evaluate SymPy expressions over a batch; return the values and the distinct nodes.

    Each distinct subexpression is computed once (memo keyed by the expression itself),
    so trees that share subtrees — a recursive Newton–Euler expansion, skidy's matrix
    products — cost their number of distinct nodes, not their printed size. ``env`` maps
    every free symbol to a number or a 1-D array (the batch).

    Raises
    ------
    ValueError
        For a free symbol missing from ``env``.
    TypeError
        For a node type it does not evaluate.
    """
    memo: dict[sp.Basic, np.ndarray | float] = {}
    results = []
    for expr in exprs:
        stack = [sp.sympify(expr)]
        while stack:
            node = stack[-1]
            if node in memo:
                stack.pop()
                continue
            pending = [arg for arg in node.args if arg not in memo]
            if pending and not node.is_Atom:
                stack.extend(pending)
                continue
            memo[node] = _node_value(node, memo, env)
            stack.pop()
        results.append(np.asarray(memo[sp.sympify(expr)], dtype=float))
    return results, len(memo)


def _node_value(node: sp.Basic, memo: dict, env: dict):
    if node.is_Symbol:
        if node not in env:
            raise ValueError(f"no value for the symbol {node}")
        return env[node]
    if node.is_Number or node.is_NumberSymbol:
        return float(node)
    args = [memo[arg] for arg in node.args]
    if node.is_Add:
        return sum(args[1:], args[0])
    if node.is_Mul:
        return math.prod(args[1:], start=args[0])
    if node.is_Pow:
        return np.power(args[0], args[1])
    function = _FUNCTIONS.get(type(node))
    if function is None:
        raise TypeError(f"cannot evaluate a {type(node).__name__} node numerically")
    return function(*args)


def state_env(q, dq, ddq, states: np.ndarray, values: dict[str, float], symbols) -> dict:
    """Map ``q``, ``dq``, ``ddq`` to the columns of ``states`` (k, 3 n), parameters by name.

    ``symbols`` are the free symbols to look up in ``values`` (name -> number).
    """
    env = {s: states[:, k] for k, s in enumerate((*q, *dq, *ddq))}
    env.update({s: values[s.name] for s in symbols if s.name in values})
    return env  # a symbol without a value makes evaluate() raise


def split_u_M_g(flat: list[np.ndarray], n: int, count: int) -> dict[str, np.ndarray]:
    """``[u_1..u_n, M_11..M_nn, g_1..g_n]`` (each a batch) -> u (k, n), M (k, n, n), g."""
    stacked = np.stack([np.broadcast_to(v, (count,)) for v in flat], axis=1)
    return dict(u=stacked[:, :n], M=stacked[:, n:n + n * n].reshape(count, n, n),
                g=stacked[:, n + n * n:])
