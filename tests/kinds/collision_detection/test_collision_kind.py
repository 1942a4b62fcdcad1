"""The ``collision-detection`` kind: reading errors located, the built-in specs end to end."""

from __future__ import annotations

import numpy as np
import pytest

from armkit.errors import SpecError
from armkit.kinds import SolveContext, get_kind
from armkit.kinds.collision_detection.inputs import read
from armkit.spec import load_spec, parse_spec

SPEC = """armkit = 1
kind = "collision-detection"
[[robot.planar]]
joint = "R"
length = 1
com = 0.5
mass = 1
inertia = 0.1
[[robot.planar]]
joint = "R"
length = 1
com = 0.5
mass = 1
inertia = 0.1
[trajectory]
qd = ["0.1*t", "0"]
[gains]
Kp = 100
Kd = 20
[contact]
t_start = {t_start}
t_end = 0.3
force = [0, -5]
point = {point}
[observer]
gain = 50
threshold = 1
[simulate]
T = 0.4
dt = 0.001
"""


def _error(**values) -> SpecError:
    text = SPEC.format(**{"t_start": 0.1, "point": '"tip"', **values})
    with pytest.raises(SpecError) as info:
        read(parse_spec(text, "bad.toml"))
    return info.value


def test_contact_errors_are_located():
    assert "multiple of" in _error(t_start=0.1005).message
    assert "link number" in _error(point="[3, 0.5]").message
    assert "no point" in _error(point='"elbow"').message
    inputs = read(parse_spec(SPEC.format(t_start=0.1, point="[1, 0.5]"), "ok.toml"))
    assert inputs.contact.link == 1


@pytest.mark.slow
@pytest.mark.parametrize("name", ["model-based/collision-3r"])  # the 2R: tests/sim
def test_builtins_solve(name, tmp_path):
    kind = get_kind("collision-detection")
    inputs = kind.read(load_spec(name))
    result = kind.solve(inputs, SolveContext("col", tmp_path))
    r = result.results
    assert r["isolated_link"] == r["contact_link"] == inputs.contact.link
    assert inputs.contact.t_start <= r["detected_at"] < inputs.contact.t_start + 0.02
    assert r["false_alarms"] == 0
    samples = r["samples"]
    assert np.allclose(np.diff(samples["t"]), 0.01)
    # 5 % model error and noise: the estimate is close, not exact
    error = np.subtract(r["force_estimate"], r["force_observable"])
    assert 0 < np.linalg.norm(error) < 0.2 * np.linalg.norm(r["force_true"])


def test_the_2r_builtin_reads():
    inputs = read(load_spec("model-based/collision-2r"))
    assert inputs.contact.link == 2 and inputs.scale.exact and inputs.q_std == 0


def test_stated_answers_are_compared():
    from armkit.kinds.collision_detection.references import Stated, compare_all

    results = {"detected_at": 0.503, "isolated_link": 2, "false_alarms": 0,
               "force_estimate": [0.0, -9.96]}
    stated = (Stated("detected_at", 0.5025), Stated("isolated_link", 1),
              Stated("false_alarms", 0), Stated("force_estimate", np.array([0.0, -9.95])))
    assert [r.agrees for r in compare_all(stated, results, 0.001)] == [True, False, True, True]
    text = SPEC.format(t_start=0.1, point='"tip"') + "[reference]\nisolated_link = 0\n"
    with pytest.raises(SpecError, match="isolated_link"):
        read(parse_spec(text, "bad.toml"))
