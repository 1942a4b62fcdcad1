"""Kind ``obstacle-avoidance``: sensor-based avoidance for a redundant planar arm.

``solve`` simulates a representative case for every controller of the spec (recorded,
for the figures), checks tracking with the obstacle out of play, runs a moderate Monte
Carlo over the obstacle distribution (``[sweep] solve_episodes``; ``quick_episodes``,
at most 60, with ``--quick``), and checks the seed's qualitative claims (``[reference]``)
against the measured numbers. Large sweeps go through ``armkit sweep``
(:mod:`armkit.sweep_app`). See ``docs/obstacle-avoidance.md``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from armkit.kinds import ProgressTask, SolveContext
from armkit.kinds.animations import avoidance_animation
from armkit.kinds.obstacle_avoidance.figures import draw_figures, failure_figure
from armkit.kinds.obstacle_avoidance.inputs import AvoidanceInputs
from armkit.kinds.obstacle_avoidance.references import (
    TrackingCheck,
    compare_claims,
    measure_claims,
    reference_findings,
    unjudged_findings,
)
from armkit.kinds.obstacle_avoidance.steps import derivation_steps
from armkit.results import ProblemResult, Reference
from armkit.sim.avoidance import (
    STATUS_NAMES,
    EpisodeMetrics,
    Obstacles,
    Scenario,
    Trajectory,
    aggregate,
    format_table,
    representative_obstacle,
    sample_obstacles,
    simulate_batch,
    simulate_episode,
)
from armkit.sim.avoidance.ranking import failure_modes, format_ranking, rank

NAME = "obstacle-avoidance"
QUICK_EPISODES_CAP = 60
"""Most Monte Carlo episodes per controller with ``--quick``."""


@dataclass(frozen=True)
class RepresentativeCase:
    """Each controller on the representative obstacle.

    Attributes
    ----------
    obstacle : Obstacles
        The one obstacle (:func:`armkit.sim.avoidance.representative_obstacle`).
    trajectories : dict of str to Trajectory
        By controller name (absent when the obstacle is excluded).
    metrics : dict of str to dict
        By controller name: status, min_clearance, path_error_max, switches,
        max_dq_jump, completion_time.
    """

    obstacle: Obstacles
    trajectories: dict[str, Trajectory]
    metrics: dict[str, dict[str, Any]]


@dataclass(frozen=True)
class MonteCarlo:
    """The Monte Carlo of ``armkit solve``.

    Attributes
    ----------
    episodes : int
        Episodes per controller.
    centers : ndarray, shape (episodes, 2)
        Obstacle centres [m].
    summary : dict of str to dict
        :func:`armkit.sim.avoidance.aggregate` by controller name.
    statuses : dict of str to ndarray of int, shape (episodes,)
    unseen : dict of str to (int, int)
        Collisions and, of those, the ones where the obstacle was near a link but beyond
        the sensor's range.
    seconds : float
        Wall time [s].
    metrics : dict of str to EpisodeMetrics
        Per controller, every episode (for the ranking and the failure modes).
    """

    episodes: int
    centers: np.ndarray
    summary: dict[str, dict[str, Any]]
    statuses: dict[str, np.ndarray]
    unseen: dict[str, tuple[int, int]]
    seconds: float
    metrics: dict[str, EpisodeMetrics]


def solve(inputs: AvoidanceInputs, context: SolveContext) -> ProblemResult:
    """Simulate, sweep, compare with the seed's claims and draw the figures."""
    scenario = inputs.scenario
    progress = context.task("obstacle avoidance", 2 * len(scenario.controllers) + 3)
    case = run_representative_case(scenario, progress)
    tracking = check_tracking_far(scenario, half_dt=not context.quick)
    progress.advance()
    sweep = run_monte_carlo(scenario, monte_carlo_episodes(scenario, context.quick), progress)

    claims = measure_claims(scenario, sweep.summary, tracking)
    references = compare_claims(inputs.stated, claims)
    findings = (reference_findings(references) + unjudged_findings(inputs.stated, claims)
                + sweep_findings(sweep))
    ranking = rank(sweep.metrics)
    modes = {n: failure_modes(m, np.arange(sweep.episodes)) for n, m in sweep.metrics.items()}
    modes = {n: {**m, "mode": m["mode"] and m["mode"].replace("_", " ")}  # in words
             for n, m in modes.items()}
    results = record_results(scenario, case, sweep, tracking)
    results["ranking"], results["failure_modes"] = ranking, modes

    figures = draw_figures(context.figures_dir, context.problem_id, scenario,
                           case.trajectories, sweep.centers, sweep.statuses,
                           frames=12 if context.quick else 40)
    figures += failure_figure(context.figures_dir, context.problem_id, scenario,
                              typical_failures(scenario, modes))
    progress.advance()
    progress.close()
    steps = derivation_steps(scenario, format_table(sweep.summary), sweep.episodes,
                             sweep.seconds, format_ranking(ranking), modes)
    spec = inputs.spec
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         results=results, findings=findings, references=references,
                         steps=steps, figures=figures, statement=spec.statement,
                         summary=summary_line(scenario, sweep, references),
                         animations=tuple(avoidance_animation(scenario, trajectory, name)
                                          for name, trajectory in case.trajectories.items()))


# ------------------------------------------------------------------------------------------
# compute
# ------------------------------------------------------------------------------------------
def monte_carlo_episodes(scenario: Scenario, quick: bool) -> int:
    """Episodes per controller of the Monte Carlo of ``armkit solve``."""
    if quick:
        return min(scenario.quick_episodes, QUICK_EPISODES_CAP)
    return scenario.solve_episodes


def run_representative_case(scenario: Scenario, progress: ProgressTask | None = None
                            ) -> RepresentativeCase:
    """Simulate and record every controller on the representative obstacle."""
    obstacle = representative_obstacle(scenario)
    trajectories, metrics = {}, {}
    for controller in scenario.controllers:
        m, trajectory = simulate_episode(scenario, controller, 0, obstacle, record=True)
        if trajectory is not None:
            trajectories[controller.name] = trajectory
        metrics[controller.name] = {
            "status": STATUS_NAMES[int(m.status[0])],
            "min_clearance": float(m.min_clearance[0]),
            "path_error_max": float(m.path_error_max[0]),
            "switches": int(m.switches[0]), "max_dq_jump": float(m.max_dq_jump[0]),
            "completion_time": float(m.completion_time[0])}
        if progress is not None:
            progress.advance()
    return RepresentativeCase(obstacle, trajectories, metrics)


def typical_failures(scenario: Scenario, modes: dict[str, dict[str, Any]]
                     ) -> dict[str, Trajectory]:
    """Record each law's typical failed episode (titled ``law: mode, episode i``)."""
    out = {}
    for controller in scenario.controllers:
        mode = modes[controller.name]
        if mode["typical_episode"] is None:
            continue
        episode = mode["typical_episode"]
        _, trajectory = simulate_episode(scenario, controller, episode, record=True)
        if trajectory is not None:
            label = mode["mode"].replace("_", " ")
            out[f"{controller.name}: {label}, episode {episode}"] = trajectory
    return out


def _far_obstacle(scenario: Scenario) -> Obstacles:
    """Return an obstacle far below the base: never sensed, never in play."""
    return Obstacles(np.array([[0.0, -1e3]]), np.array([scenario.obstacles.radius_bound]),
                     np.array([False]))


def check_tracking_far(scenario: Scenario, half_dt: bool = True) -> TrackingCheck:
    """Largest path error of the first controller with the obstacle out of play [m].

    Simulated for the path's duration plus 1 s, at ``dt`` and (``half_dt``) at ``dt/2``.
    """
    first = scenario.controllers[0]
    short = replace(scenario, T=scenario.task.duration + 1.0)
    far = simulate_episode(short, first, 0, _far_obstacle(short))[0].path_error_max[0]
    far_half = float("nan")
    if half_dt:
        half = replace(scenario, dt=scenario.dt / 2, T=scenario.task.duration + 1.0)
        far_half = simulate_episode(half, first, 0, _far_obstacle(half))[0].path_error_max[0]
    return TrackingCheck(float(far), float(far_half))


def run_monte_carlo(scenario: Scenario, episodes: int, progress: ProgressTask | None = None
                    ) -> MonteCarlo:
    """Simulate episodes ``0 .. episodes - 1`` with every controller and aggregate them."""
    start = time.perf_counter()
    index = np.arange(episodes)
    obstacles = sample_obstacles(scenario, index)
    summary, statuses, unseen, every = {}, {}, {}, {}
    for controller in scenario.controllers:
        metrics = simulate_batch(scenario, controller, index, obstacles)
        every[controller.name] = metrics
        summary[controller.name] = aggregate(metrics)
        statuses[controller.name] = metrics.status
        collided = metrics.status == 1
        unseen[controller.name] = (int(collided.sum()),
                                   int((collided & metrics.blind_near).sum()))
        if progress is not None:
            progress.advance()
    return MonteCarlo(episodes, obstacles.center, summary, statuses, unseen,
                      time.perf_counter() - start, every)


# ------------------------------------------------------------------------------------------
# record
# ------------------------------------------------------------------------------------------
def _best(sweep: MonteCarlo) -> str:
    """Return the controller with the highest success rate (the first of equals)."""
    return max(sweep.summary, key=lambda n: sweep.summary[n]["success_rate"])


def sweep_findings(sweep: MonteCarlo) -> list[str]:
    """Return the Monte Carlo's findings: the best success rate and the unseen collisions."""
    best, summary = _best(sweep), sweep.summary
    first = next(iter(summary.values()))
    return [
        f"Monte Carlo over {sweep.episodes} obstacles ({first['excluded']} excluded: they "
        f"intersect the start configuration): highest success rate "
        f"{summary[best]['success_rate']:.1%} ({best}).",
        "Obstacle within epsilon of a link while beyond the sensor's range from the end "
        "effector (per controller): "
        + ", ".join(f"{n} {v['blind_near']}" for n, v in summary.items())
        + " episodes. Collisions, and how many of them were such unseen cases: "
        + ", ".join(f"{n} {c} ({b})" for n, (c, b) in sweep.unseen.items()) + ".",
    ]


def record_results(scenario: Scenario, case: RepresentativeCase, sweep: MonteCarlo,
                   tracking: TrackingCheck) -> dict[str, Any]:
    """Return the ``results`` of ``results.json`` (names: ``docs/obstacle-avoidance.md``)."""
    summary = sweep.summary
    representative = {"center": case.obstacle.center[0].tolist(),
                      "radius": float(case.obstacle.radius[0]), "controllers": case.metrics}
    if case.obstacle.centers is not None:   # several or moving obstacles: every one of them
        centers, radii, velocity = case.obstacle.every()
        representative["obstacles"] = [
            {"center": c.tolist(), "radius": float(r), "velocity": v.tolist()}
            for c, r, v in zip(centers[0], radii[0], velocity[0], strict=True) if r > 0]
    return {
        "controllers": summary,
        "stuck_rate": {n: v["stuck_rate"] for n, v in summary.items()},
        "excluded_cases": next(iter(summary.values()))["excluded"],
        "blind_near_cases": {n: v["blind_near"] for n, v in summary.items()},
        "collisions_unseen": {n: {"collisions": c, "unseen": b}
                              for n, (c, b) in sweep.unseen.items()},
        "episodes": sweep.episodes,
        "representative_case": representative,
        "A": list(scenario.task.A), "B": list(scenario.task.B), "q0": list(scenario.q0),
        "tracking_error_no_obstacle": tracking.error,
    }


def summary_line(scenario: Scenario, sweep: MonteCarlo, references: list[Reference]) -> str:
    """One line for the terminal: episodes, best success rate, references agreeing."""
    best = _best(sweep)
    agree = sum(r.agrees for r in references)
    return (f"{sweep.episodes} episodes x {len(scenario.controllers)} controllers; best "
            f"success {sweep.summary[best]['success_rate']:.0%} ({best}); references "
            f"{agree}/{len(references)} agree")
