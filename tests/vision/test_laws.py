"""IBVS, PBVS and 2½-D from the same start: rates, camera paths, the field of view."""

import numpy as np
import pytest

from armkit.vision.camera import pose, rotation_from_rpy
from armkit.vision.laws import LAWS, simulate_law

POINTS = np.array([[-0.1, -0.1, 0], [0.1, -0.1, 0], [0.1, 0.1, 0], [-0.1, 0.1, 0]])
GOAL = pose([0, 0, -0.5], np.eye(3))
DT, GAIN = 0.02, 1.0
# the sampled law with the command held over a sample: e_{k+1} = (1 - k dt) e_k
SAMPLED_RATE = -np.log(1 - GAIN * DT) / DT


@pytest.fixture(scope="module")
def runs():
    """Return the three laws from a start turned 2.6 rad about the optical axis."""
    start = pose([0.0, 0.0, -0.9], rotation_from_rpy([0.0, 0.0, 2.6]))
    return {law: simulate_law(law, POINTS, start, GOAL, 1.0, GAIN, DT, 3.0,
                              bounds=(-0.21, 0.21, -0.21, 0.21)) for law in LAWS}


@pytest.mark.parametrize("law", LAWS)
def test_each_law_decays_at_its_commanded_rate(runs, law):
    """PBVS and 2½-D decay exactly at the sampled rate; IBVS close to it (J J⁺ ≠ I)."""
    run = runs[law]
    tolerance = 0.02 if law == "ibvs" else 1e-3
    assert run.decay_rate() == pytest.approx(SAMPLED_RATE, rel=tolerance)
    assert run.error_norm[-1] < 0.06 * run.error_norm[0]


def test_the_classical_comparison(runs):
    """PBVS goes straight; IBVS retreats along the optical axis (camera path far from straight)."""
    pbvs, ibvs = runs["pbvs"].summary(), runs["ibvs"].summary()
    assert pbvs["camera_path_straightness"] == pytest.approx(1.0, abs=1e-4)
    assert ibvs["camera_path_straightness"] < 0.3
    assert not ibvs["left_image"]
    assert pbvs["left_image"]          # the points swing out of the ±0.21 image


def test_qp_keeps_the_points_in_view():
    """With fov = "qp", PBVS keeps every point inside the image bounds and still converges."""
    start = pose([0.0, 0.0, -0.9], rotation_from_rpy([0.0, 0.0, 2.6]))
    run = simulate_law("pbvs", POINTS, start, GOAL, 1.0, GAIN, DT, 4.0,
                       bounds=(-0.21, 0.21, -0.21, 0.21), fov="qp")
    assert not run.outside.any()
    assert run.qp_active.any()
    assert run.error_norm[-1] < 0.1 * run.error_norm[0]
