"""The predictive and NEO laws in the simulators: batched = one-episode, side selection."""

from dataclasses import replace

import numpy as np
import pytest
from obstacle_test_specs import write_small

from armkit.control.avoidance import AvoidanceController
from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.sim.avoidance import METRICS, Obstacles, simulate_batch, simulate_episode
from armkit.sim.avoidance.metrics import COLLISION, STUCK, SUCCESS
from armkit.spec import load_spec

NEW = """
[[controllers]]
name = "predictive"

[[controllers]]
name = "predictive"
label = "predictive-look"
side = "free"
look = 1.0

[[controllers]]
name = "neo"
manipulability = 0.05

[simulate]"""


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """Read the small test spec with the new schemes (and variants) only."""
    path = write_small(tmp_path_factory.mktemp("spec") / "new.toml")
    text = path.read_text()
    head, tail = text.split("[[controllers]]", 1)
    path.write_text(head + NEW + tail.split("[simulate]", 1)[1])
    return read_scenario(load_spec(path))


@pytest.fixture(scope="module")
def builtin():
    """Read the built-in ex1."""
    return read_scenario(load_spec("exam-2020-09-11/ex1"))


@pytest.mark.slow
def test_new_schemes_batched_and_one_episode_give_identical_metrics(small):
    """Every new scheme gives the same bits batched and one episode at a time."""
    assert [c.name for c in small.controllers] == ["predictive", "predictive-look", "neo"]
    episodes = np.array([0, 2, 5, 7])
    # obstacles on, beyond and below the short path (in play for every law), and one
    # next to B (the predictive law's goal-aware margins and its stall escape)
    near = Obstacles(np.array([[1.2, 1.45], [0.9, 1.75], [0.7, 1.2], [0.2, 1.45]]),
                     np.array([0.2, 0.2, 0.12, 0.15]), np.zeros(4, bool))
    for controller in small.controllers:
        batch = simulate_batch(small, controller, episodes, near)
        assert np.all(batch.sensed)
        for i, episode in enumerate(episodes):
            one = Obstacles(near.center[i:i + 1], near.radius[i:i + 1], near.excluded[i:i + 1])
            single = simulate_episode(small, controller, int(episode), one)[0]
            for name in METRICS:
                np.testing.assert_array_equal(getattr(single, name)[0],
                                              getattr(batch, name)[i], err_msg=name)
        assert np.all(batch.max_dq[np.isfinite(batch.max_dq)] <= max(small.dq_max) + 1e-12)


def test_defaults_compare_every_scheme(tmp_path):
    """Without [[controllers]] a spec compares the exam's law with every scheme."""
    path = write_small(tmp_path / "bare.toml")
    text = path.read_text()
    head, tail = text.split("[[controllers]]", 1)
    path.write_text(head + "[simulate]" + tail.split("[simulate]", 1)[1])
    names = [c.name for c in read_scenario(load_spec(path)).controllers]
    assert names == ["switching", "task-priority", "cbf-qp", "predictive", "neo"]


def obstacle(center, radius):
    """One obstacle override."""
    return Obstacles(np.array([center]), np.array([radius]), np.array([False]))


@pytest.mark.slow
def test_side_selection_changes_only_episodes_with_an_obstacle_to_pass(builtin):
    """Passing on the far side wraps the links; side = "base" changes only such episodes."""
    base = replace(builtin.controller("predictive"), side="base")
    free = replace(base, side="free", label="free")
    # episode 242: an obstacle below the path, between it and the base; the free law
    # lifts the end effector away from the base and the links, following, wrap around it
    # (episode 34 showed it before issue 21; the new defaults let the free law pass there)
    a = simulate_episode(builtin, base, 242)[0]
    b = simulate_episode(builtin, free, 242)[0]
    assert a.status[0] == SUCCESS and b.status[0] == COLLISION
    assert not b.blind_near[0]      # it was seen: the choice of side, not the sensor
    # an obstacle the sensor never sees (behind the base): the same outcome (the free
    # law's sideways offset drifts with the rollouts' model error and it arrives later)
    unseen = obstacle((-0.3, -2.6), 0.2)
    a = simulate_episode(builtin, base, 0, unseen)[0]
    b = simulate_episode(builtin, free, 0, unseen)[0]
    assert not a.sensed[0] and not b.sensed[0]
    assert a.status[0] == b.status[0] == SUCCESS
    assert a.path_error_max[0] < 1e-3 and a.end_time[0] <= builtin.task.duration


def test_predictive_needs_the_arm_state():
    """compute_command refuses the model-based laws without a Context."""
    from armkit.control.avoidance import compute_command
    from armkit.errors import ModelError
    from armkit.world.clearance import link_clearances
    from armkit.world.kinematics import chain_points, end_effector_jacobian

    P = chain_points(np.array([[0.3, -0.5, 0.4]]), np.ones(3))
    links = link_clearances(P, np.array([[5.0, 5.0]]), 0.2)
    with pytest.raises(ModelError, match="Context"):
        compute_command(AvoidanceController("predictive"), end_effector_jacobian(P),
                        P[:, -1], P[:, -1], np.zeros((1, 2)), links, 2.0)


@pytest.mark.slow
def test_escape_changes_nothing_when_no_obstacle_is_known(builtin):
    """The stall escape acts only with an obstacle known: unseen, the bits are identical."""
    law = builtin.controller("predictive")
    assert law.escape > 0.0
    unseen = obstacle((-0.3, -2.6), 0.2)
    a = simulate_episode(builtin, law, 3, unseen)[0]
    b = simulate_episode(builtin, replace(law, escape=0.0), 3, unseen)[0]
    assert not a.sensed[0]
    for name in METRICS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_goal_margins_shrink_only_next_to_the_goal():
    """The margins drop to what arriving at B needs only when the estimate is near B."""
    from armkit.control.predictive import goal_margins

    B = np.array([-2.0, 1.5])
    eps, d_safe, floor = 0.05, 0.15, 0.01
    far = goal_margins(B, np.array([0.0, 1.5]), 0.2, True, eps, d_safe, floor)
    assert far == (eps, d_safe)
    unknown = goal_margins(B, B + [0.1, 0.0], 0.07, False, eps, d_safe, floor)
    assert unknown == (eps, d_safe)
    # gap 0.04 m: epsilon 0.02 m (half the gap), d_safe the gap
    near = goal_margins(B, B + [0.3, 0.0], 0.26, True, eps, d_safe, floor)
    np.testing.assert_allclose(near, (0.02, 0.04))
    # B inside the estimate (gap < 2 floor): approaching would not help, unchanged
    inside = goal_margins(B, B + [0.1, 0.0], 0.2, True, eps, d_safe, floor)
    assert inside == (eps, d_safe)


def test_goal_covered_is_decided_from_the_geometry():
    """An obstacle covering B's tolerance disc makes an episode infeasible (k obstacles too)."""
    from armkit.sim.avoidance.feasibility import goal_covered

    B = np.array([-2.0, 1.5])
    centers = np.array([B + [0.05, 0.0], B + [0.19, 0.0], B + [0.5, 0.0]])
    covered = goal_covered(B, 0.02, centers, np.full(3, 0.2))
    assert covered.tolist() == [True, False, False]   # 0.19 + 0.02 > 0.2: a sliver is free
    several = goal_covered(B, 0.02, np.stack([centers, centers[::-1]], 1), np.full((3, 2), 0.2))
    assert several.tolist() == [True, False, True]


@pytest.mark.slow
def test_escape_changes_the_commands_only_from_the_first_stall(small):
    """Next to B the arm stalls; the escape changes nothing before the stall, then acts."""
    law = small.controller("predictive")
    beside_b = obstacle((0.2, 1.45), 0.15)
    _, on = simulate_episode(small, law, 7, beside_b, record=True)
    _, off = simulate_episode(small, replace(law, escape=0.0), 7, beside_b, record=True)
    # the stall timer recomputed from the recorded end-effector positions (no escape)
    distance = np.hypot(*(off.points[:, -1] - np.array(small.task.B)).T)
    best, idle, stalled = distance[0], 0.0, [False]
    for d in distance[1:]:
        best, idle = (d, 0.0) if d < best - 0.01 else (best, idle + small.dt)
        stalled.append(idle >= law.escape)
    first_stall = stalled.index(True)
    differ = np.nonzero(np.any(on.dq[:len(off.dq)] != off.dq[:len(on.dq)], axis=-1))[0]
    assert differ.size and differ[0] == first_stall


@pytest.mark.slow
def test_the_escape_turns_a_stall_next_to_b_into_an_arrival(builtin):
    """Episode 1575 (obstacle beyond B, 0.2 L from it): stuck without the escape, done with it.

    Shown on the law before issue 21: with its rules (the defaults since) the law arrives
    there without the escape, and the escape changes none of the 113 episodes that were
    stuck before.
    """
    law = replace(builtin.controller("predictive"), clearance_steps=0, goal_side=0.0,
                  stop_at_goal=False)
    with_escape = simulate_episode(builtin, law, 1575)[0]
    without = simulate_episode(builtin, replace(law, escape=0.0), 1575)[0]
    assert with_escape.sensed[0] and without.sensed[0]
    assert without.status[0] == STUCK and with_escape.status[0] == SUCCESS


@pytest.mark.slow
def test_the_issue_21_rules_change_nothing_when_no_obstacle_is_known(builtin):
    """Clearance-only samples and the goal side act only with an obstacle known."""
    law = builtin.controller("predictive")
    assert law.clearance_steps > 0 and law.goal_side > 0.0 and law.stop_at_goal
    unseen = obstacle((-0.3, -2.6), 0.2)
    a = simulate_episode(builtin, law, 3, unseen)[0]
    b = simulate_episode(builtin, replace(law, clearance_steps=0, goal_side=0.0), 3, unseen)[0]
    assert not a.sensed[0] and a.status[0] == SUCCESS
    for name in METRICS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.slow
def test_the_stop_at_b_changes_the_commands_only_in_the_last_rollout(builtin):
    """The rollouts stop at B: the commands change only once B is within one rollout."""
    law = builtin.controller("predictive")
    unseen = obstacle((-0.3, -2.6), 0.2)
    _, on = simulate_episode(builtin, law, 3, unseen, record=True)
    _, off = simulate_episode(builtin, replace(law, stop_at_goal=False), 3, unseen,
                              record=True)
    rollout = law.horizon / law.horizon_steps * (law.horizon_steps + law.clearance_steps)
    n = min(len(on.dq), len(off.dq))
    differ = np.nonzero(np.any(on.dq[:n] != off.dq[:n], axis=-1))[0]
    assert differ.size
    # the reference reaches B at the duration: before that minus one rollout, the same bits
    assert on.t[differ[0]] >= builtin.task.duration - rollout - 1e-9


@pytest.mark.slow
def test_each_issue_21_rule_turns_its_failure_into_an_arrival(builtin):
    """Built-in episodes where each rule, taken out of the defaults, brings the failure back.

    74: a small obstacle below the path (link 2 sweeps into it; the clearance-only samples
    see it); 6240: an obstacle 0.17 L below B (the goal side); 2211: an obstacle 0.2 L
    below and beyond B (the rollouts that stop at B).
    """
    law = builtin.controller("predictive")
    for episode, change, failure in ((74, {"clearance_steps": 0}, COLLISION),
                                     (6240, {"goal_side": 0.0}, STUCK),
                                     (2211, {"stop_at_goal": False}, STUCK)):
        with_rule = simulate_episode(builtin, law, episode)[0]
        without = simulate_episode(builtin, replace(law, **change), episode)[0]
        assert with_rule.sensed[0] and without.sensed[0]
        assert with_rule.status[0] == SUCCESS and without.status[0] == failure, episode
        assert not without.blind_near[0]
