"""The 10,000-episode table of an obstacle-avoidance spec: every law, intervals, throughput.

    python benchmarks/avoidance_table.py exam-2020-09-11/ex1 [--episodes N] [--workers W]

Each law runs alone over the same episodes (chunks of 2,500 in W worker processes), so
its wall time and episode-steps per second are its own, measured in the same run as the
table (and per CPU-second of the workers, with the load average). Prints the ranking
(Wilson intervals for rates, bootstrap for means), the aggregates and the failure modes,
and saves the statuses (``--save FILE.npz``). Episodes whose goal is covered by the
obstacle (:func:`armkit.sim.avoidance.feasibility.goal_covered`, decided from the
geometry before simulating) are counted, and success and stuck are also given over the
feasible episodes only.
"""

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from armkit import load_spec
from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.sim.avoidance import EpisodeMetrics, aggregate, sample_obstacles, simulate_batch
from armkit.sim.avoidance.feasibility import goal_covered
from armkit.sim.avoidance.metrics import STUCK, SUCCESS
from armkit.sim.avoidance.ranking import failure_modes, format_ranking, rank

_SCENARIO = {}


def _chunk(args):
    spec, name, start, stop = args
    if spec not in _SCENARIO:
        _SCENARIO[spec] = read_scenario(load_spec(spec))
    scenario = _SCENARIO[spec]
    cpu = time.process_time()
    metrics = simulate_batch(scenario, scenario.controller(name), np.arange(start, stop))
    return metrics, time.process_time() - cpu


def _concat(parts):
    return EpisodeMetrics(*(np.concatenate(field) for field in zip(*parts, strict=True)))


def main():
    """Run the table."""
    parser = argparse.ArgumentParser()
    parser.add_argument("spec")
    parser.add_argument("--episodes", type=int, default=10_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--chunk", type=int, default=2_500)
    parser.add_argument("--only", default="")
    parser.add_argument("--save", default="")
    args = parser.parse_args()
    scenario = read_scenario(load_spec(args.spec))
    names = [c.name for c in scenario.controllers]
    if args.only:
        names = [n for n in names if n in args.only.split(",")]
    obstacles = sample_obstacles(scenario, np.arange(args.episodes))
    simulated = ~obstacles.excluded
    centers, radii, velocity = obstacles.every()
    static = ~np.any(velocity != 0.0, axis=(-2, -1))   # a moving obstacle may leave B free
    covered = goal_covered(np.array(scenario.task.B), scenario.task.tolerance,
                           centers, radii) & simulated & static
    feasible = simulated & ~covered
    print(f"{simulated.sum()} simulated, {(~simulated).sum()} excluded; {covered.sum()} of "
          f"the simulated are infeasible (the obstacle covers B's tolerance disc)")
    everything, lines = {}, []
    with ProcessPoolExecutor(args.workers) as pool:
        for name in names:   # warm up (imports, numba caches) outside the timed runs
            list(pool.map(_chunk, [(args.spec, name, 0, 2)] * args.workers))
        for name in names:
            tasks = [(args.spec, name, s, min(s + args.chunk, args.episodes))
                     for s in range(0, args.episodes, args.chunk)]
            load = os.getloadavg()[0]
            start = time.perf_counter()
            parts = list(pool.map(_chunk, tasks))
            wall = time.perf_counter() - start
            metrics = _concat([m for m, _ in parts])
            cpu = sum(c for _, c in parts)
            steps = float(np.nansum(metrics.end_time) / scenario.dt)
            everything[name] = metrics
            a = aggregate(metrics)
            ok = np.mean(metrics.status[feasible] == SUCCESS)
            stuck = np.mean(metrics.status[feasible] == STUCK)
            lines.append(f"| {name} | {a['success_rate']:.1%} | {ok:.1%} | "
                         f"{a['collision_rate']:.1%} | {a['stuck_rate']:.1%} | {stuck:.1%} | "
                         f"{a['path_error_rms']:.4f} | {a['max_dq_jump_mean']:.3f} | "
                         f"{wall:.0f} s | {steps:,.0f} | {steps / wall:,.0f} /s | "
                         f"{steps / cpu:,.0f} | {load:.1f}-{os.getloadavg()[0]:.1f} |")
            print(lines[-1], flush=True)
    print("\n| law | success | success (feasible) | collision | stuck | stuck (feasible) | "
          "path err rms [m] | mean largest dq jump [rad/s] | wall | episode-steps | "
          "episode-steps/s | per CPU-second | load |\n|" + "---|" * 13)
    print("\n".join(lines))
    table = format_ranking(rank(everything))
    print("\n| " + " | ".join(table[0]) + " |\n|" + "---|" * len(table[0]))
    for row in table[1:]:
        print("| " + " | ".join(row) + " |")
    print()
    for name, m in everything.items():
        print(name, failure_modes(m, np.arange(args.episodes)))
    if args.save:
        np.savez(args.save, **{f"{n}_status": m.status for n, m in everything.items()},
                 **{f"{n}_blind": m.blind_near for n, m in everything.items()})


if __name__ == "__main__":
    main()
