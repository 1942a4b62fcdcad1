"""Obstacle-avoidance episodes: scenarios, batched simulation, metrics, sweeps and their store.

The public API of the simulation, for scripts and notebooks (a scenario comes from a
spec through :func:`armkit.kinds.obstacle_avoidance.read_scenario`)::

    from armkit import load_spec
    from armkit.kinds.obstacle_avoidance import read_scenario
    from armkit.sim.avoidance import simulate_batch, aggregate

    scenario = read_scenario(load_spec("exam-2020-09-11/ex1"))
    metrics = simulate_batch(scenario, scenario.controllers[0], range(100))
    summary = aggregate(metrics)                    # success_rate, path_error_rms, ...

Modules
-------
``scenario``
    :class:`Scenario` (robot, task, obstacle distribution, sensor, controllers) and the
    obstacles of each episode (:func:`sample_obstacles`, :func:`representative_obstacle`);
``episodes``
    the batched simulator :func:`simulate_batch` and the one-episode reference
    :func:`simulate_episode` (which can record a :class:`Trajectory`);
``metrics``
    the per-episode :class:`EpisodeMetrics`, :func:`aggregate` them and
    :func:`format_table` the aggregates;
``sweep``, ``store``
    resumable Monte Carlo sweeps (:func:`run_sweep`) into a :class:`SweepStore`.

See ``docs/obstacle-avoidance.md``.
"""

from armkit.sim.avoidance.episodes import Trajectory, simulate_batch, simulate_episode
from armkit.sim.avoidance.metrics import (
    METRICS,
    STATUS_NAMES,
    TABLE_COLUMNS,
    EpisodeMetrics,
    aggregate,
    empty_metrics,
    format_table,
)
from armkit.sim.avoidance.scenario import (
    MAX_EPISODES,
    MAX_QUICK_EPISODES,
    MAX_SOLVE_EPISODES,
    START_RULES,
    Obstacles,
    ObstacleSpace,
    Scenario,
    Task,
    representative_obstacle,
    sample_obstacles,
    start_configuration,
    uniform_bend,
)
from armkit.sim.avoidance.store import StoreBusyError, StoreError, SweepStore, sweep_id
from armkit.sim.avoidance.sweep import SweepError, SweepReport, run_sweep

__all__ = [
    "MAX_EPISODES", "MAX_QUICK_EPISODES", "MAX_SOLVE_EPISODES", "METRICS", "STATUS_NAMES",
    "TABLE_COLUMNS", "EpisodeMetrics", "ObstacleSpace", "Obstacles", "Scenario", "StoreError",
    "StoreBusyError", "SweepError", "SweepReport", "SweepStore", "Task", "Trajectory", "aggregate",
    "empty_metrics", "format_table", "representative_obstacle", "run_sweep", "sample_obstacles",
    "simulate_batch", "simulate_episode", "start_configuration", "sweep_id",
    "START_RULES", "uniform_bend",
]
