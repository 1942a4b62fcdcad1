"""The seed's qualitative claims, measured, and compared with the stated ``[reference]``.

Each claim of ``[reference]`` is a boolean; armkit measures it from the representative
case, the tracking check without an obstacle and the Monte Carlo summary, and reports
agree/disagree with the measured statement as the detail (``docs/obstacle-avoidance.md``,
"The seed's claims, measured"). The measured statement is the finding itself, so these
comparisons are written here rather than through :func:`armkit.kinds.compare.compare_claim`
(whose "stated X, armkit finds Y" text would say less).
"""

from __future__ import annotations

from typing import Mapping, NamedTuple

import numpy as np

from armkit.results import Reference
from armkit.sim.avoidance.scenario import Scenario

Summary = Mapping[str, Mapping[str, float]]
"""Aggregated metrics per controller name (:func:`armkit.sim.avoidance.aggregate`)."""


class Claim(NamedTuple):
    """One claim as measured: does it hold (``None``: not judged), the measured statement."""

    holds: bool | None
    detail: str


class TrackingCheck(NamedTuple):
    """Largest path error with the obstacle never in play [m], at dt and dt/2 (NaN: skipped)."""

    error: float
    error_half_dt: float


def measure_claims(scenario: Scenario, summary: Summary, tracking: TrackingCheck
                   ) -> dict[str, Claim]:
    """Return the seed's qualitative claims as measured statements, by ``[reference]`` key.

    The claims are about the seed's switching law: the first ``switching`` controller of
    the spec (or the first controller when there is none); the others are quoted beside it.
    """
    switching = [c.name for c in scenario.controllers if c.scheme == "switching"]
    name = switching[0] if switching else next(iter(summary))
    s, others = summary[name], {n: v for n, v in summary.items() if n != name}
    claims = {"tracks_exactly_when_far": _tracks_exactly_when_far(scenario, name, s, tracking)}
    if not s.get("simulated", 0):  # every episode excluded: the sweep shows nothing
        why = Claim(None, f"{name}: not judged: none of the {s.get('episodes', 0)} sweep "
                    "episodes was simulated (every obstacle intersected the start "
                    "configuration)")
        return claims | {key: why for key in ("path_abandoned_during_avoidance",
                                             "velocity_jumps_at_switches", "may_get_stuck")}
    return claims | {
        "path_abandoned_during_avoidance": _path_abandoned(scenario, name, s, others),
        "velocity_jumps_at_switches": _velocity_jumps(scenario, name, s, others),
        "may_get_stuck": _may_get_stuck(scenario, name, s, others),
    }


def unjudged_findings(stated: tuple[tuple[str, bool], ...], claims: Mapping[str, Claim]
                      ) -> list[str]:
    """One finding per stated claim the sweep could not judge (no reference is made)."""
    return [f"{key} (seed: {value}): {claims[key].detail}" for key, value in stated
            if claims[key].holds is None]


def _tracks_exactly_when_far(scenario: Scenario, name: str, s: Mapping[str, float],
                             tracking: TrackingCheck) -> Claim:
    far, far_half = tracking
    return Claim(
        far < 1e-3 * scenario.lengths[0],
        f"{name}: with the obstacle never in play the path error stays below {far:.2e} m "
        f"(dt = {scenario.dt:g} s" + (f"; {far_half:.2e} m with dt/2" if np.isfinite(far_half)
                                      else "") + "): exact up to the sampled-data "
        f"error of holding dq over one period; over the Monte Carlo the error before the "
        f"first avoidance action is at most {s['path_error_far_max']:.2e} m.")


def _path_abandoned(scenario: Scenario, name: str, s: Mapping[str, float], others: Summary
                    ) -> Claim:
    avoid = s["path_error_avoid_mean"]
    ratio = avoid / max(s["path_error_far_max"], 1e-12)
    better = ", ".join(f"{n} {v['path_error_avoid_mean']:.3f} m" for n, v in others.items())
    return Claim(
        bool(np.isfinite(avoid) and avoid > 0.01 * scenario.lengths[0] and ratio > 10),
        f"{name}: during avoidance the largest path error averages {avoid:.3f} m per episode "
        f"({ratio:.0f}x the error away from the obstacle); the other schemes: {better}.")


def _velocity_jumps(scenario: Scenario, name: str, s: Mapping[str, float], others: Summary
                    ) -> Claim:
    at_switch, smooth = s["max_dq_jump_at_switch"], s["max_dq_jump_smooth"]
    others_jump = ", ".join(f"{n} {v['max_dq_jump_mean']:.3f}" for n, v in others.items())
    return Claim(
        bool(at_switch >= 0.25 * max(scenario.dq_max)),
        f"{name}: the largest joint-velocity jump at a switch is {at_switch:.2f} rad/s "
        f"(a jump counts when it is at least a quarter of the limit {max(scenario.dq_max):g}) "
        f"(largest jump between samples without a switch {smooth:.2f} rad/s; "
        f"{s['switches']:.1f} switches per episode); mean per-episode largest jump "
        f"{s['max_dq_jump_mean']:.3f} rad/s vs {others_jump} for the other schemes.")


def _may_get_stuck(scenario: Scenario, name: str, s: Mapping[str, float], others: Summary
                   ) -> Claim:
    return Claim(
        s["stuck_rate"] > 0,
        f"{name}: {s['stuck_rate']:.1%} of the episodes got stuck (no progress towards B "
        f"for {scenario.stuck_window:g} s) and {s['timeout_rate']:.1%} timed out; the other "
        f"schemes: " + ", ".join(f"{n} {v['stuck_rate']:.1%}" for n, v in others.items())
        + ".")


def compare_claims(stated: tuple[tuple[str, bool], ...], claims: Mapping[str, Claim]
                   ) -> list[Reference]:
    """Compare each stated claim (``[reference]`` key, value) with the measured one.

    Returns
    -------
    list of Reference
        In the order of ``stated``; ``computed`` is whether the claim holds as measured.
    """
    references = []
    for key, value in stated:
        holds, detail = claims[key]
        if holds is None:  # not judged: a finding says so (unjudged_findings)
            continue
        agrees = bool(holds) == bool(value)
        references.append(Reference(key, agrees, detail, value, bool(holds)))
    return references


def reference_findings(references: list[Reference]) -> list[str]:
    """One finding per comparison: the stated value, agree/disagree and the measured detail."""
    return [f"{r.name} (seed: {r.stated}): {'agrees' if r.agrees else 'disagrees'} — "
            f"{r.detail}" for r in references]
