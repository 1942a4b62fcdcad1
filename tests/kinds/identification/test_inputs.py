"""Reading ``identification`` specs: every mistake is one located error."""

from __future__ import annotations

import pytest

from armkit.errors import SpecError
from armkit.kinds.identification.inputs import read
from armkit.spec.document import parse_spec

from .conftest import ARM2, EXCITATION, NOISELESS

FOURIER = """[excitation]
fourier = { harmonics = 2, base_frequency = 0.5 }
q_min = [-1, -1]
q_max = [1, 1]
"""


def _read(text: str):
    return read(parse_spec(text, "spec.toml"))


def test_a_good_spec_reads_and_the_fourier_defaults_apply():
    inputs = _read(ARM2 + FOURIER)
    assert inputs.excitation.fourier is not None
    assert inputs.excitation.T == pytest.approx(2.0)  # one period
    assert inputs.excitation.fourier.offset.tolist() == [0.0, 0.0]
    assert inputs.noise.runs == 200 and inputs.noise.level == 0.95
    assert _read(NOISELESS).excitation.trajectory is not None


@pytest.mark.parametrize("text, key, message", [
    (ARM2 + EXCITATION.replace("T = 6.0", "T = 6.0\nfourier = { harmonics = 2 }"),
     "excitation", "exactly one of qd"),
    (ARM2 + "[excitation]\nT = 1.0\n", "excitation", "exactly one of qd"),
    (ARM2 + FOURIER.replace("}", ", offset = [2, 0] }"), "offset", "strictly inside"),
    (ARM2 + FOURIER.replace("q_max = [1, 1]", "q_max = [1, -2]"), "q_max", "exceed q_min"),
    (ARM2 + EXCITATION.replace("dt = 0.02", "dt = 0.00001"), "dt", "too many"),
    (ARM2 + EXCITATION + "[noise]\ntorque_std = [0.1, 0]\n", "torque_std", "either zero"),
    (ARM2 + EXCITATION.replace('"0.9*', '"w*0.9*'), "qd", "w"),
    (ARM2 + FOURIER.replace("harmonics = 2", "harmonic = 2"), "harmonic", "harmonics"),
    (ARM2 + EXCITATION + "[validation]\nqd = [\"t\"]\n", "qd", "2"),
])
def test_mistakes_are_located(text, key, message):
    with pytest.raises(SpecError, match=message) as caught:
        _read(text)
    line = text.splitlines()[caught.value.line - 1]
    assert key in line or f"[{key}]" in line


def test_a_robot_without_symbols_has_nothing_to_identify():
    numeric = """armkit = 1
kind = "identification"
[[robot.planar]]
joint = "R"
length = 0.5
com = 0.25
mass = 2.0
inertia = 0.1
"""
    with pytest.raises(SpecError, match="as symbols"):
        _read(numeric + '[excitation]\nqd = ["sin(t)"]\nT = 1.0\n')


def test_a_parameter_without_a_value_is_refused_at_params():
    with pytest.raises(SpecError, match="needs numeric values for m2"):
        _read(ARM2.replace("m2 = 3.0\n", "") + EXCITATION)
