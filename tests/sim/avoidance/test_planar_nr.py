"""Planar nR arms (n = 3..7): start configuration, every law batched = one episode, 3R pinned."""

from dataclasses import replace

import numpy as np
import pytest
from obstacle_test_specs import write_small

from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.sim.avoidance import (
    METRICS,
    Obstacles,
    simulate_batch,
    simulate_episode,
    start_configuration,
    uniform_bend,
)
from armkit.spec import load_spec
from armkit.world.clearance import compute_clearance
from armkit.world.kinematics import chain_points


def nr_spec(path, n):
    """Read the small test spec with n links of 3L/n, a uniform-bend start, every default law."""
    links = "".join(f'[[robot.planar]]\njoint = "R"\nlength = "3*L/{n}"\n\n' for _ in range(n))
    path = write_small(path, **{"[task]\n": links + '[task]\nstart = "uniform"\n',
                                "T = 3.5": "T = 2.6"})
    head, tail = path.read_text().split("[[controllers]]", 1)
    path.write_text(head + "[simulate]" + tail.split("[simulate]", 1)[1])
    return read_scenario(load_spec(path))


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7])
def test_builtin_nr_start_reaches_A_last_link_radial_the_others_bent_uniformly(n):
    """avoidance/planar-<n>r: reach 3L, q0 at A, last link radial, q2 = ... = q(n-1) < 0."""
    scenario = read_scenario(load_spec(f"avoidance/planar-{n}r"))
    assert scenario.n == n and scenario.start == "uniform"
    np.testing.assert_allclose(sum(scenario.lengths), 3.0, rtol=1e-15)
    q0 = np.array(scenario.q0)
    tip = chain_points(q0, np.array(scenario.lengths))[-1]
    np.testing.assert_allclose(tip, scenario.task.A, atol=1e-12)
    np.testing.assert_allclose(q0.sum(), np.arctan2(*scenario.task.A[::-1]), atol=1e-12)
    assert np.all(q0[1:-1] == q0[1]) and q0[1] < 0  # elbow up: bent clockwise
    assert [c.name for c in scenario.controllers][:5] == [
        "switching", "task-priority", "cbf-qp", "predictive", "neo"]
    if n == 3:  # the exam's start
        exam = read_scenario(load_spec("exam-2020-09-11/ex1"))
        np.testing.assert_allclose(q0, exam.q0, atol=1e-12)


def test_uniform_bend_is_the_smallest_bend_and_mirrors_with_the_elbow():
    """Any lengths, with or without the last link's angle: the tip at A; 'down' mirrors 'up'."""
    rng = np.random.default_rng(21)
    for _ in range(12):
        n = int(rng.integers(3, 8))
        lengths = rng.uniform(0.3, 1.0, n)
        A = rng.normal(size=2)
        A *= rng.uniform(0.3, 0.95) * lengths.sum() / np.hypot(*A)
        up, down = uniform_bend(lengths, A, "up"), uniform_bend(lengths, A, "down")
        if up is None:  # |A| below what any bend in [0, pi] reaches
            continue
        phi = rng.uniform(-np.pi, np.pi)
        radial = uniform_bend(lengths, A, "up", phi)
        for q in (up, down) + ((radial,) if radial is not None else ()):
            np.testing.assert_allclose(chain_points(q, lengths)[-1], A, atol=1e-10)
        if radial is not None:
            np.testing.assert_allclose(radial.sum(), phi, atol=1e-12)
            np.testing.assert_allclose(radial[1:-1], radial[1], atol=0)
        np.testing.assert_allclose(down[1:], -up[1:], rtol=0, atol=0)
        # the smallest bend: a slightly smaller one reaches farther than |A|
        k = np.arange(n)
        assert abs(np.exp(0.999j * k * up[1]) @ lengths) > np.hypot(*A)
    assert uniform_bend([1.0, 1.0, 1.0], np.array([3.0, 0.1]), "up") is None


def test_ex1_start_is_still_the_radial_closed_form():
    """The exam's 3R start is unchanged: the 2R inverse kinematics of the wrist, elbow up."""
    scenario = read_scenario(load_spec("exam-2020-09-11/ex1"))
    assert scenario.start == "radial"
    A = np.array(scenario.task.A)
    phi = np.arctan2(A[1], A[0])
    W = A - np.array([np.cos(phi), np.sin(phi)])
    c2 = (W @ W - 2.0) / 2.0
    q2 = -np.arccos(c2)
    q1 = np.arctan2(W[1], W[0]) - np.arctan2(np.sin(q2), 1.0 + np.cos(q2))
    np.testing.assert_allclose(scenario.q0, [q1, q2, phi - q1 - q2], atol=1e-12)
    np.testing.assert_array_equal(scenario.q0, start_configuration((1.0,) * 3, A, phi, "up"))


@pytest.mark.slow
@pytest.mark.parametrize("n", [5, 7])
def test_every_law_on_5r_and_7r_batched_and_one_episode_identical(n, tmp_path):
    """Every default law on an nR arm gives the same bits batched and one episode at a time."""
    scenario = nr_spec(tmp_path / f"planar{n}.toml", n)
    assert len(scenario.controllers) >= 5
    # obstacles ahead of the arm near the short path and below the arm (both seen)
    near = Obstacles(np.array([[0.5, 1.75], [1.3, 0.9]]), np.array([0.15, 0.15]),
                     np.zeros(2, bool))
    start = chain_points(np.array(scenario.q0), np.array(scenario.lengths))
    assert np.all(compute_clearance(np.broadcast_to(start, (2,) + start.shape), near.center,
                                    near.radius).H > 0.05)
    episodes = np.array([0, 5])
    for controller in scenario.controllers:
        batch = simulate_batch(scenario, controller, episodes, near)
        assert np.all(batch.sensed), controller.name
        # the episode with the obstacle ahead alone (the one every law has to act on)
        one = Obstacles(near.center[:1], near.radius[:1], near.excluded[:1])
        single = simulate_episode(scenario, controller, int(episodes[0]), one)[0]
        for name in METRICS:
            np.testing.assert_array_equal(getattr(single, name)[0], getattr(batch, name)[0],
                                          err_msg=f"{controller.name}: {name}")
        assert np.all(batch.max_dq[np.isfinite(batch.max_dq)] <= max(scenario.dq_max) + 1e-12)


# ex1 episodes 5 and 39 before the nR generalisation (commit 68325bc): status, end time [s],
# path error RMS [m], min true clearance [m]
EX1_BEFORE = {
    "switching": [(1, 2.47, 0.0001691285917, -0.001919607082),
                  (1, 0.07, 3.987318562e-05, -0.0005115607866)],
    "switching-points": [(1, 2.47, 0.0001691285917, -0.001919607082),
                         (1, 0.07, 3.987318562e-05, -0.0005115607866)],
    "task-priority": [(1, 2.47, 0.0001691285917, -0.001919607082),
                      (1, 0.07, 3.987318562e-05, -0.0005115607866)],
    "cbf-qp": [(1, 2.47, 0.0001691285917, -0.001919607082),
               (1, 0.07, 3.987318562e-05, -0.0005115607866)],
    "predictive": [(0, 7.97, 0.000250712898, 0.1537837027),
                   (1, 0.09, 3.501779009e-05, -0.001826656686)],
    "neo": [(1, 2.5, 0.008944598704, -0.001350000999),
            (1, 0.09, 0.002416275793, -0.001318031711)],
}


@pytest.mark.slow
def test_ex1_results_are_those_before_the_nr_generalisation():
    """The 3R exam's episodes give the numbers they gave before (every law).

    The predictive law's numbers are those of its settings then: without the rules of
    issue 21 (clearance-only samples, goal side, stop at B), the defaults since.
    """
    scenario = read_scenario(load_spec("exam-2020-09-11/ex1"))
    for name, rows in EX1_BEFORE.items():
        law = scenario.controller(name)
        if law.scheme == "predictive":
            law = replace(law, clearance_steps=0, goal_side=0.0, stop_at_goal=False)
        m = simulate_batch(scenario, law, [5, 39])
        got = np.column_stack((m.status, m.end_time, m.path_error_rms, m.min_clearance))
        np.testing.assert_array_equal(got[:, 0], [r[0] for r in rows], err_msg=name)
        np.testing.assert_allclose(got[:, 1:], np.array(rows)[:, 1:], rtol=1e-8, atol=1e-6,
                                   err_msg=name)


@pytest.mark.parametrize("task, message", [
    ('start = "arc"\nphi = 0.5\n', "phi"),
    ('start = "spiral"\n', "start"),
])
def test_start_rule_errors_are_located(tmp_path, task, message):
    """A bad start rule, or phi with the rule that fixes it, is one located spec error."""
    from armkit.errors import SpecError

    path = write_small(tmp_path / "bad.toml", **{"[task]\n": "[task]\n" + task})
    with pytest.raises(SpecError, match=message) as error:
        read_scenario(load_spec(path))
    assert "bad.toml:" in str(error.value)
