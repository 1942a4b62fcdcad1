"""The derivation steps of the ``obstacle-avoidance`` kind (task, clearance, laws, sweep)."""

from __future__ import annotations

from typing import Any

import numpy as np

from armkit.results import Step
from armkit.sim.avoidance.scenario import Scenario
from armkit.symbolic.latex import numbers_tex


def derivation_steps(scenario: Scenario, table: list[list[str]], episodes: int,
                     seconds: float, ranking: list[list[str]] | None = None,
                     modes: dict[str, dict[str, Any]] | None = None) -> list[Step]:
    """Return the steps of the solution sheet.

    Parameters
    ----------
    scenario : Scenario
    table : list of list of str
        The Monte Carlo summary (:func:`armkit.sim.avoidance.format_table`, header first).
    episodes : int
        Monte Carlo episodes per controller.
    seconds : float
        Wall time of the Monte Carlo [s].
    ranking : list of list of str, optional
        :func:`armkit.sim.avoidance.ranking.format_ranking` (header first).
    modes : dict, optional
        :func:`armkit.sim.avoidance.ranking.failure_modes` by law.
    """
    steps = [_task_step(scenario), _clearance_step(), _controllers_step(),
             Step("Monte Carlo", f"{episodes} obstacles per controller in {seconds:.1f} s.\n\n"
                  + _markdown_table(table))]
    if ranking is not None and modes is not None:
        steps.append(_ranking_step(ranking, modes))
    return steps


def _ranking_step(ranking: list[list[str]], modes: dict[str, dict[str, Any]]) -> Step:
    failures = [["law", "collision, never seen", "collision, seen", "stuck", "timeout",
                 "typical failure (episode)"]]
    for name, m in modes.items():
        typical = ("none" if m["mode"] is None
                   else f"{m['mode'].replace('_', ' ')} ({m['typical_episode']})")
        failures.append([name, str(m["blind_collision"]), str(m["seen_collision"]),
                         str(m["stuck"]), str(m["timeout"]), typical])
    return Step(
        "Ranking and failure modes",
        "The laws ranked by success rate (then fewer collisions, fewer stuck episodes), "
        "with 95 % intervals: Wilson score intervals for the rates, a percentile bootstrap "
        "over episodes (1,000 resamples) for the means.\n\n" + _markdown_table(ranking)
        + "\nFailures by mode (a collision is *never seen* when the obstacle came within "
        "epsilon of a link while beyond the sensor's range from the end effector):\n\n"
        + _markdown_table(failures))


def _markdown_table(table: list[list[str]]) -> str:
    header = "| " + " | ".join(table[0]) + " |\n|" + "---|" * len(table[0]) + "\n"
    return header + "".join("| " + " | ".join(row) + " |\n" for row in table[1:])


def _task_step(scenario: Scenario) -> Step:
    A, B = scenario.task.A, scenario.task.B
    return Step(
        "Task and start configuration",
        f"Path from $A = {numbers_tex(np.asarray(A, float).reshape(1, -1))}$ m to "
        f"$B = {numbers_tex(np.asarray(B, float).reshape(1, -1))}$ m at "
        f"$v = {scenario.task.speed:g}$ m/s ({scenario.task.duration:g} s). The exam's "
        "Fig. 1 (the path and the arm) is not part of the text, so its geometry was "
        "reconstructed from the statement: a straight path that is reachable everywhere "
        "(away from the stretched-arm singularity) and crosses the annulus where the "
        "obstacle may sit, so that obstacles can lie on it, beyond it or between it and "
        f"the base. The start configuration is "
        f"{_START_TEXT[scenario.start].format(elbow=scenario.elbow)}: "
        f"$q_0 = {numbers_tex(np.asarray(scenario.q0).reshape(1, -1))}$ rad.")


_START_TEXT = {
    "radial": "the inverse kinematics at $A$ with elbow {elbow}",
    "uniform": "the inverse kinematics at $A$ with the last link radial and the links "
               "before it bent uniformly ($q_2 = \\dots = q_{{n-1}}$), elbow {elbow}",
    "arc": "the inverse kinematics at $A$ with every relative angle after the first "
           "equal ($q_2 = \\dots = q_n$, a uniform bend), elbow {elbow}",
    "q0": "the spec's",
}
"""How the report names each rule of ``[task] start``."""


def _clearance_step() -> Step:
    return Step(
        "Clearance and its gradient",
        "Skeleton clearance (1) and control-point clearance (2); with c the critical "
        "point on link k and n the unit vector from the obstacle centre to c:",
        (r"H(\mathbf{q}) = \min_{k} \operatorname{dist}(\overline{p_k p_{k+1}}, O), \qquad"
         r" \frac{\partial H}{\partial q_j} = (c - p_j) \times n \ (j \le k)",))


def _controllers_step() -> Step:
    return Step(
        "Controllers",
        "The seed's switching law (3), a task-priority law (footnote 1: 1-D avoidance "
        "task, tracking in its null space, smooth activation), a CBF quadratic program, a "
        "short-horizon predictive law (the cheapest of 25 candidate joint velocities rolled "
        "out on the obstacle estimate, clearance as a constraint, deviations only to the "
        "base's side of the path, margins lowered to what arriving needs when the obstacle "
        "is next to B, a wider search on either side when progress stalls) and the NEO QP "
        "of Haviland & Corke (slack on the path, velocity dampers on the links).",
        (r"\dot{\mathbf{q}} = \begin{cases} \mathbf{J}^\# (\dot{\mathbf{p}}_d + \mathbf{K}_P"
         r" (\mathbf{p}_d - \mathbf{p})) + (\mathbf{I} - \mathbf{J}^\#\mathbf{J}) \alpha "
         r"\nabla_{\mathbf{q}} H & H > \epsilon \\ \alpha \nabla_{\mathbf{q}} H & H \le "
         r"\epsilon \end{cases}",
         r"\min_{\dot{\mathbf{q}}} \|\mathbf{J}\dot{\mathbf{q}} - \dot{\mathbf{r}}\|^2 + "
         r"\mu \|\dot{\mathbf{q}} - \dot{\mathbf{q}}_0\|^2 \ \text{s.t.}\ \nabla H_k^T "
         r"\dot{\mathbf{q}} \ge -\gamma (H_k - \epsilon)"))
