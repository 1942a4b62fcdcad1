"""Solving an ``identification`` spec end to end: results, references, steps, figures."""

from __future__ import annotations

import json

import pytest

from armkit.kinds import SolveContext, get_kind
from armkit.spec.document import parse_spec

from .conftest import NOISY

pytestmark = pytest.mark.slow  # a whole problem with its figures


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    kind = get_kind("identification")
    inputs = kind.read(parse_spec(NOISY, "arm2.toml"))
    return kind.solve(inputs, SolveContext("id2", tmp_path_factory.mktemp("out")))


def test_results_name_the_identified_parameters_with_their_intervals(solved):
    r = solved.results
    assert r["identified"] == ["a1", "a2", "a3", "a4"] and r["rank"] == 4
    assert r["column_rank"] == r["full_regressor_rank"] == r["parameter_count"] == 5
    assert set(r["kinematic_relations"]) == {"a5"}
    assert set(r["known_parameters"]) == {"l1", "g0"}
    for name in r["identified"]:
        low, high = r["confidence_interval"][name]
        assert low < r["coefficients_estimated"][name] < high
        assert r["within_interval"][name] == (low <= r["coefficients_true"][name] <= high)
    assert 0.5 < r["chi2_ratio"] < 1.5
    assert r["validation_rms"][0] == pytest.approx(0.2, rel=0.3)  # the noise itself
    assert max(r["validation_rms_exact"]) < 0.1


def test_references_agree_and_the_report_is_complete(solved):
    assert [ref.name for ref in solved.references] == ["coefficients.a2", "coefficients.a5",
                                                       "rank"]
    assert all(ref.agrees for ref in solved.references)
    titles = [step.title for step in solved.steps]
    assert titles == ["Linear parametrization", "Base parameters", "Identifiable parameters",
                      "Excitation", "Least-squares estimate", "Validation"]
    assert any("a_{5} = " in eq for eq in solved.steps[2].equations)
    assert len(solved.figures) == 3
    json.dumps(solved.to_json())
