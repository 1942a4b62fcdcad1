"""Honest numbers (issue 20): claims about a sweep are judged on simulated episodes only."""

from __future__ import annotations

from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.kinds.obstacle_avoidance.references import (
    TrackingCheck,
    compare_claims,
    measure_claims,
    unjudged_findings,
)
from armkit.sim.avoidance import aggregate, empty_metrics
from armkit.spec import load_spec

STATED = (("tracks_exactly_when_far", True), ("path_abandoned_during_avoidance", True),
          ("velocity_jumps_at_switches", True), ("may_get_stuck", True))


def test_a_sweep_with_every_episode_excluded_judges_no_claim_about_it():
    scenario = read_scenario(load_spec("exam-2020-09-11/ex1"))
    excluded = aggregate(empty_metrics(50))  # 50 episodes, none simulated
    assert excluded["simulated"] == 0
    summary = {c.name: excluded for c in scenario.controllers}
    claims = measure_claims(scenario, summary, TrackingCheck(1e-9, float("nan")))
    references = compare_claims(STATED, claims)
    assert [r.name for r in references] == ["tracks_exactly_when_far"]  # not from the sweep
    findings = unjudged_findings(STATED, claims)
    assert len(findings) == 3 and all("not judged" in f for f in findings)
    assert not any("nan" in f for f in findings)

