"""The plain-language findings of the ``tracking-comparison`` kind (before the simulation's).

Each function returns its sentences; :func:`.solve.solve` puts them in order.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import sympy as sp

from armkit.kinds.tracking_comparison.analysis import GeneralDifference, Instant
from armkit.symbolic.latex import equation, latex, number_tex


def identity_finding(general: GeneralDifference) -> str:
    """Whether the general Δu formula equals the two laws' difference written out."""
    if general.method.startswith("numeric, at t*"):  # a numeric model: see .numeric
        return ("Δu = (M − I)(K_D ė + K_P e) − S(q, q̇) ė "
                + ("equals" if general.identity else "DIFFERS from")
                + " u_FBL − u_GLB at t*, both laws computed numerically from the compiled "
                "model (a numeric model is not written out symbolically).")
    return ("Δu = (M − I)(K_D ė + K_P e) − S(q, q̇) ė "
            + ("equals" if general.identity else "DIFFERS from")
            + f" u_FBL − u_GLB written out in full ({general.method} check).")


def instant_findings(instant: Instant) -> list[str]:
    """Warn when the general Δu formula differs from ``u_FBL − u_GLB`` at t*."""
    if instant.formula_differs:
        return ["Warning: the general Δu formula differs from u_FBL − u_GLB at t*."]
    return []


def cross_check_finding(gap: float, ok: bool, numeric: bool = False) -> str:
    """State the independent route: both laws numerically on the link-parameter model.

    ``numeric``: the model is numeric, both forms use the compiled terms at t*.
    """
    if numeric:
        return (f"Check: both laws evaluated numerically from the compiled M, c, g, S "
                f"{'agree' if ok else 'DISAGREE'} with the torques written out at t* "
                f"(largest difference {gap:.2e} N m).")
    return (f"Independent route: both laws evaluated numerically on the "
            f"link-parameter model {'agree' if ok else 'DISAGREE'} with the "
            f"dynamic-coefficient form (largest difference {gap:.2e} N m).")


def larger_findings(instant: Instant, larger: Sequence[str],
                    values: Mapping[sp.Symbol, float]) -> list[str]:
    """One finding per joint on which law uses the larger torque, and when."""
    num = instant.numeric
    out = []
    for i, (cond, who) in enumerate(zip(instant.conditions, larger, strict=True), start=1):
        u_f, u_g, du = (rf"u_{{\mathrm{{FBL}},{i}}}", rf"u_{{\mathrm{{GLB}},{i}}}",
                        rf"\Delta u_{{{i}}}")
        text = (f"Joint {i}: $|{u_f}| > |{u_g}|$ exactly when "
                f"${du} \\, ({u_f} + {u_g}) > 0$, i.e. {equation(cond, 0, '>')}")
        if num is not None:
            value = float(cond.subs(values))
            signs = [f"${latex(f)} = {number_tex(float(f.subs(values)))}$"
                     for f in sp.Mul.make_args(cond) if f.free_symbols]
            text += (f"; with the given parameters it is ${number_tex(value)}$ (factors: "
                     f"{'; '.join(signs)}), so {who} uses the larger "
                     f"torque (${u_f} = {number_tex(num.u_fbl[i - 1])}$ N m, "
                     f"${u_g} = {number_tex(num.u_glb[i - 1])}$ N m, "
                     f"${du} = {number_tex(num.delta[i - 1])}$ N m).")
        else:
            text += "; it depends on parameters that have no numeric value."
        out.append(text)
    return out


def break_even_findings(flips: Mapping[str, Mapping[str, list[float]]],
                        values: Mapping[sp.Symbol, float]) -> list[str]:
    """One finding per joint on the coefficient values where the larger-torque law changes."""
    out = []
    for joint, per in flips.items():
        parts = []
        for name, roots in per.items():
            value = values[sp.Symbol(name, real=True)]
            parts.append(f"{name} = {', '.join(f'{r:.4g}' for r in roots)} (given: {value:.4g})")
        out.append(f"{joint.capitalize()}: the larger-torque law changes when one "
                   "coefficient alone crosses " + "; ".join(parts) + ".")
    return out
