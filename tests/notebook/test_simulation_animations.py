"""Animations of the kinds' simulations show the simulation's own states (spot checks)."""

from __future__ import annotations

import numpy as np
import pytest

import armkit
from armkit.kinds import SolveContext, get_kind
from armkit.kinds.redundancy.kinematics import task_models
from armkit.kinds.redundancy.simulation import simulate
from armkit.results import frame_indices

pytestmark = pytest.mark.slow


def _planar_points(q: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Joint positions of a planar chain of relative joint angles, by hand."""
    angles = np.cumsum(q, axis=-1)
    steps = lengths * np.stack([np.cos(angles), np.sin(angles)], axis=-1).transpose(0, 2, 1)
    tips = np.cumsum(steps.transpose(0, 2, 1), axis=1)
    return np.concatenate([np.zeros((len(q), 1, 2)), tips], axis=1)


def test_redundancy_animation_frames_are_the_simulated_configurations(tmp_path):
    spec = armkit.load_spec("redundancy/planar-4r")
    result = armkit.solve(spec)
    animation = result.animations[0]
    inputs = get_kind("redundancy").read(spec)
    runs = simulate(inputs, task_models(inputs), SolveContext("p", tmp_path))
    index = frame_indices(len(runs[0].t))
    assert np.allclose(animation.t, runs[0].t[index])
    for layer, run in zip(animation.layers, runs, strict=True):
        assert layer.label == run.method
        expected = _planar_points(run.q[index], np.ones(4))
        drawn = layer.points[:, [0, *range(2, 6)]]  # base, then joint1 (= base) .. tip
        assert np.allclose(drawn, expected, atol=1e-12)
    page = result._repr_html_()
    assert page.count('class="armkit-anim"') == len(result.animations)
