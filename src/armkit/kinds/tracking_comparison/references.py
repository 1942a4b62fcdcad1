"""The ``[reference]`` answers of a ``tracking-comparison`` spec against armkit's results.

:func:`.inputs.read` parsed the stated answers; here each is compared (with
:mod:`armkit.kinds.compare`) to what was computed, giving one
:class:`~armkit.results.Reference` each, in the order of the spec.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from types import SimpleNamespace
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.control.tracking import FeedbackLinearization, PadenPanja, display_form
from armkit.kinds.compare import compare_claim, compare_expression
from armkit.kinds.tracking_comparison.analysis import Instant, small_enough
from armkit.kinds.tracking_comparison.inputs import (
    Stated,
    StatedBound,
    StatedClaim,
    StatedFormula,
    StatedLarger,
    StatedValue,
    matrix_symbols,
)
from armkit.model import Robot
from armkit.report.labels import label as key_label
from armkit.results import Reference
from armkit.symbolic.latex import latex
from armkit.symbolic.types import IM


@dataclass(frozen=True)
class Computed:
    """What the stated answers are compared with.

    Attributes
    ----------
    robot : Robot
    instant : Instant
        Everything at t*.
    larger : sequence of str
        The law with the larger torque, per joint.
    values : mapping of sympy.Symbol to float
        The given values of the coefficients (or link parameters).
    """

    robot: Robot
    instant: Instant
    larger: Sequence[str]
    values: Mapping[sp.Symbol, float]


def _fmt(values: Any) -> str:
    return "$(" + ", ".join(f"{v:.4g}" for v in values) + ")$"


def compare_references(stated: Sequence[Stated], computed: Computed) -> list[Reference]:
    """Compare every stated answer with the results, in the order they are stated."""
    return [_compare(answer, computed) for answer in stated]


def _compare(answer: Stated, computed: Computed) -> Reference:
    if isinstance(answer, StatedFormula):
        return _compare_formula(answer, computed)
    if isinstance(answer, StatedValue):
        return (_compare_c(answer, computed) if answer.key == "c"
                else _compare_value(answer, computed))
    if isinstance(answer, StatedClaim):
        return _compare_positive(answer, computed)
    if isinstance(answer, StatedBound):
        return _compare_bound(answer, computed)
    return _compare_larger(answer, computed)


def _compare_formula(answer: StatedFormula, computed: Computed) -> Reference:
    """``delta_u``: the stated general Δu against the two laws written out in full."""
    inst = computed.instant
    model = inst.model
    n = computed.robot.n
    q, dq = sp.Matrix(computed.robot.q), sp.Matrix(computed.robot.dq)
    qd, dqd, ddqd = (sp.Matrix([sp.Symbol(f"{p}{i}", real=True) for i in range(1, n + 1)])
                     for p in ("qd", "dqd", "ddqd"))
    values = {"M": model.M, "S": model.S, "c": model.c, "g": model.g, "q": q, "dq": dq,
              "qd": qd, "dqd": dqd, "ddqd": ddqd, "e": qd - q, "de": dqd - dq,
              "Kp": inst.Kp, "Kd": inst.Kd, "I": sp.eye(n)}
    subs = {symbol: IM(values[name]) for name, symbol in matrix_symbols(n).items()}
    stated = answer.value
    explicit = (sp.Matrix(stated.subs(subs).doit()) if isinstance(stated, sp.MatrixExpr)
                else sp.Matrix([stated]))
    laws = SimpleNamespace(M=model.M, c=model.c, g=model.g, S=model.S)
    direct = (FeedbackLinearization(inst.Kp, inst.Kd).symbolic(laws)
              - PadenPanja(inst.Kp, inst.Kd).symbolic(laws))
    form: Callable[[sp.Matrix], Any] = (
        (lambda m: display_form(m.applyfunc(sp.expand))) if small_enough(direct)
        else (lambda m: m))
    return compare_expression(answer.key, form(explicit), form(direct),
                              what=r"$\Delta u = u_{\mathrm{FBL}} - u_{\mathrm{GLB}}$ "
                                   "(general form)")


def _compare_value(answer: StatedValue, computed: Computed) -> Reference:
    """Compare a stated column or matrix at t*."""
    inst = computed.instant
    values = {"qd": inst.qd, "dqd": inst.dqd, "ddqd": inst.ddqd, "e": inst.e, "de": inst.de,
              "M": inst.M, "g": inst.g, "delta_u_value": inst.delta, "c_value": inst.c,
              "M_ddqd": sp.Matrix(inst.M) * inst.ddqd, "Kp_e": sp.Matrix(inst.Kp) * inst.e}
    return compare_expression(answer.key, answer.value, values[answer.key],
                              what=f"{key_label(answer.key)} at $t^*$")


def _compare_c(answer: StatedValue, computed: Computed) -> Reference:
    """``c(q, dq)`` in the coefficients; on a disagreement, whether it matters at t*."""
    inst, robot = computed.instant, computed.robot
    ref = compare_expression(answer.key, answer.value, inst.model.c,
                             what="c(q, q̇) in the coefficients")
    if ref.agrees:
        return ref
    state = {**dict(zip(robot.q, inst.q, strict=True)),
             **dict(zip(robot.dq, inst.dq, strict=True))}
    at_t = answer.value.subs(state).applyfunc(sp.expand)
    same = all(sp.expand(x) == 0 for x in (at_t - inst.c))
    return replace(ref, detail=ref.detail + f"; at t* the stated c evaluates to "
                   f"${latex(at_t)}$, armkit's to ${latex(inst.c)}$ — "
                   + ("the slip does not affect the answer at t*." if same else
                      "the slip changes the value at t*."))


def _compare_positive(answer: StatedClaim, computed: Computed) -> Reference:
    """``u_glb_positive`` / ``delta_u_positive``: a torque at t* positive componentwise."""
    num = computed.instant.numeric
    glb = answer.key == "u_glb_positive"
    vector = None if num is None else (num.u_glb if glb else num.delta)
    result: bool | str = bool((vector > 0).all()) if vector is not None else "undetermined"
    label = (r"$u_{\mathrm{GLB}}(t^*) > 0$ componentwise" if glb
             else r"$\Delta u(t^*) > 0$ componentwise")
    why = f"computed {_fmt(vector)} N m" if vector is not None else ""
    return compare_claim(answer.key, answer.value, result, what=label, why=why)


def _compare_bound(answer: StatedBound, computed: Computed) -> Reference:
    """``coefficients_above``: a coefficient stated to exceed a bound."""
    name, bound = answer.name, answer.bound
    value = computed.values.get(sp.Symbol(name, real=True))
    result: bool | str = bool(value > bound) if value is not None else "undetermined"
    symbol = latex(sp.Symbol(name))
    why = (f"${symbol} = {value:.4g}$ with the given parameters" if value is not None
           else f"${symbol}$ has no numeric value")
    return compare_claim(f"{answer.key}.{name}", True, result, what=f"${symbol} > {bound:g}$",
                         why=why)


def _compare_larger(answer: StatedLarger, computed: Computed) -> Reference:
    """``larger``: the stated law with the larger torque, per joint."""
    num = computed.instant.numeric
    why = (f"$|u_{{\\mathrm{{FBL}}}}|$ = {_fmt(np.abs(num.u_fbl))} N m, "
           f"$|u_{{\\mathrm{{GLB}}}}|$ = {_fmt(np.abs(num.u_glb))} N m"
           if num is not None else "")
    return compare_claim(answer.key, list(answer.value), list(computed.larger),
                         what="larger torque $|u|$ per joint", why=why)
