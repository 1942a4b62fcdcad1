"""Episodes with several and with moving obstacles (the built-in set avoidance/)."""

from dataclasses import replace

import numpy as np
import pytest

from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.sim.avoidance import (
    Obstacles,
    sample_obstacles,
    simulate_batch,
    simulate_episode,
)
from armkit.sim.avoidance.store import sweep_id
from armkit.spec import load_spec, parse_spec
from armkit.world.geometry import segment_circle_distance


@pytest.fixture(scope="module")
def several():
    """Return the built-in one-to-five-obstacle distribution, 2 s long (a short test)."""
    return replace(read_scenario(load_spec("avoidance/obstacles-5")), T=2.0)


@pytest.fixture(scope="module")
def moving():
    """Return the built-in moving-obstacle distribution, 2 s long."""
    return replace(read_scenario(load_spec("avoidance/moving-obstacle")), T=2.0)


def _same(batch, one, i):
    for name, column in batch._asdict().items():
        a, b = column[i], getattr(one, name)[0]
        assert a == b or (np.isnan(a) and np.isnan(b)), (name, a, b)


def _sensed_episodes(scenario, count):
    """Return the first ``count`` simulated episodes whose obstacles are sensed early."""
    index = np.arange(40)
    metrics = simulate_batch(scenario, scenario.controller("switching"), index)
    return index[(metrics.status != 4) & metrics.sensed][:count]


@pytest.mark.slow
@pytest.mark.parametrize("which", ["several", "moving"])
def test_batched_and_one_episode_metrics_are_identical(which, request):
    """Every law: the batched simulator gives each episode's one-episode metrics exactly."""
    scenario = request.getfixturevalue(which)
    episodes = _sensed_episodes(scenario, 2)
    assert episodes.size == 2
    for controller in scenario.controllers:
        batch = simulate_batch(scenario, controller, episodes)
        for i, episode in enumerate(episodes):
            _same(batch, simulate_episode(scenario, controller, int(episode))[0], i)


def test_the_draws_are_per_episode_and_count_between_one_and_five(several):
    """Obstacles are a pure function of (seed, episode), 1..5 of them.

    An episode is excluded when any intersects the start; the first obstacle is drawn as
    the one-obstacle spec draws it.
    """
    a = sample_obstacles(several, np.arange(200))
    b = sample_obstacles(several, np.arange(150, 200))
    np.testing.assert_array_equal(a.centers[150:], b.centers)
    count = a.present()
    assert count.min() == 1 and count.max() == 5
    assert set(np.unique(count)) == {1, 2, 3, 4, 5}
    exam = read_scenario(load_spec("exam-2020-09-11/ex1"))
    single = sample_obstacles(replace(exam, seed=several.seed), np.arange(200))
    np.testing.assert_array_equal(a.center, single.center)
    assert np.all(a.excluded >= single.excluded)          # more obstacles, more exclusions


TWO = """
armkit = 1
kind = "obstacle-avoidance"
title = "t"
[task]
A = [2.0, 1.5]
B = [0.2, 1.5]
{obstacles}
[sensor]
range = 1.5
rays = 90
[[controllers]]
name = "{law}"
[simulate]
T = 3.0
"""


def _scenario(obstacles, law="cbf-qp"):
    return read_scenario(parse_spec(TWO.format(obstacles=obstacles, law=law), "two.toml"))


@pytest.mark.parametrize("law", ["switching", "cbf-qp", "predictive"])
def test_an_obstacle_never_sensed_changes_nothing(law):
    """An obstacle far below the base, never sensed, leaves every metric unchanged.

    [[obstacles]] with one on the path and one far below give exactly the metrics of the
    one on the path alone (and of the same obstacle given by [obstacle]).
    """
    near = "center = [1.1, 1.45]\nradius = 0.2\n"
    alone = _scenario("[obstacle]\n" + near, law)
    pair = _scenario("[[obstacles]]\n" + near + "[[obstacles]]\ncenter = [0.0, -2.6]\n"
                     "radius = 0.2\n", law)
    one = _scenario("[[obstacles]]\n" + near, law)
    reference, _ = simulate_episode(alone, alone.controllers[0], 0)
    assert reference.sensed[0]
    for scenario in (pair, one):
        metrics, _ = simulate_episode(scenario, scenario.controllers[0], 0)
        _same(metrics, reference, 0)


def test_the_true_obstacle_moves_at_its_velocity():
    """The recorded true clearance is the skeleton's distance to the disc at c0 + v t."""
    scenario = _scenario("[obstacle]\ncenter = [0.6, 2.6]\nradius = 0.2\n"
                         "velocity = [0.0, -0.3]\n", "predictive")
    _, tr = simulate_episode(scenario, scenario.controllers[0], 0, record=True)
    assert tr is not None
    center = np.array([0.6, 2.6]) + np.outer(tr.t, [0.0, -0.3])
    brute = segment_circle_distance(tr.points[:, :-1], tr.points[:, 1:], center[:, None],
                                    0.2).min(axis=-1)
    np.testing.assert_allclose(tr.true_clearance, brute, atol=1e-12)
    assert np.ptp(center[:, 1]) > 0.5


def test_static_sweeps_keep_their_store_id():
    """The new obstacle keys enter the sweep id only when used; the laws' settings always do.

    The built-in ex1's id is pinned: it changed in 0.3, when the predictive law gained its
    goal margins and stall escape (its 0.2 rows would be stale), and again when it gained
    the clearance-only samples, the goal side rule and the stop at B (issue 21), and must
    not change by accident. A moving spec, another escape time or any of the new settings
    gets another id.
    """
    exam = read_scenario(load_spec("exam-2020-09-11/ex1"))
    assert sweep_id(exam) == "cf266a6fea59abed"
    assert sweep_id(read_scenario(load_spec("avoidance/moving-obstacle"))) != sweep_id(exam)
    laws = tuple(replace(c, escape=0.0) if c.scheme == "predictive" else c
                 for c in exam.controllers)
    assert sweep_id(replace(exam, controllers=laws)) != sweep_id(exam)
    for change in ({"clearance_steps": 0}, {"goal_side": 0.0}, {"stop_at_goal": False}):
        laws = tuple(replace(c, **change) if c.scheme == "predictive" else c
                     for c in exam.controllers)
        assert sweep_id(replace(exam, controllers=laws)) != sweep_id(exam)


def test_count_one_is_the_one_obstacle_distribution():
    """Writing count = 1 out draws and simulates exactly what the exam's spec does."""
    exam = replace(read_scenario(load_spec("exam-2020-09-11/ex1")), T=2.0)
    explicit = replace(exam, obstacles=replace(exam.obstacles, count=(1, 1)))
    index = np.arange(40)
    a, b = sample_obstacles(exam, index), sample_obstacles(explicit, index)
    assert isinstance(a, Obstacles) and a.centers is None
    np.testing.assert_array_equal(a.center, b.center)
    controller = exam.controller("switching")
    ma, mb = simulate_batch(exam, controller, index), simulate_batch(explicit, controller, index)
    for i in range(index.size):
        _same(ma, mb.__class__(*(np.asarray(c)[i:i + 1] for c in mb)), i)


def test_one_obstacle_numbers_are_those_of_armkit_0_2():
    """The exam's episodes 0-7 give, bit for bit, the numbers of the one-obstacle code.

    Recorded from the tree before several and moving obstacles were added.
    """
    exam = read_scenario(load_spec("exam-2020-09-11/ex1"))
    metrics = simulate_batch(exam, exam.controller("cbf-qp"), np.arange(8))
    assert metrics.status.tolist() == [0, 0, 0, 0, 4, 1, 0, 0]
    expected_clearance = [0.7291899458888395, 1.404162601319261, 0.21873945697156794,
                          2.8459248741248104, np.nan, -0.0019196070823988554,
                          2.288782345682291, 0.872460764133214]
    expected_rms = [0.00017561622445588814, 0.00017576222371412035, 0.00017262495592543185,
                    0.00017576222371412035, np.nan, 0.00016912859170666177,
                    0.00017576222371412035, 0.00017576222371412035]
    np.testing.assert_array_equal(metrics.min_clearance, expected_clearance)
    np.testing.assert_array_equal(metrics.path_error_rms, expected_rms)
