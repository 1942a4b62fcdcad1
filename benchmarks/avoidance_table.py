"""The 10,000-episode table of an obstacle-avoidance spec: every law, intervals, throughput.

    python benchmarks/avoidance_table.py exam-2020-09-11/ex1 [--episodes N] [--workers W]

Each law runs alone over the same episodes (chunks of 2,500 in W worker processes), so
its wall time and episode-steps per second are its own, measured in the same run as the
table. Prints the ranking (Wilson intervals for rates, bootstrap for means), the
aggregates and the failure modes, and saves the statuses (``--save FILE.npz``).
"""

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from armkit import load_spec
from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.sim.avoidance import EpisodeMetrics, aggregate, simulate_batch
from armkit.sim.avoidance.ranking import failure_modes, format_ranking, rank

_SCENARIO = {}


def _chunk(args):
    spec, name, start, stop = args
    if spec not in _SCENARIO:
        _SCENARIO[spec] = read_scenario(load_spec(spec))
    scenario = _SCENARIO[spec]
    return simulate_batch(scenario, scenario.controller(name), np.arange(start, stop))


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
    everything, lines = {}, []
    with ProcessPoolExecutor(args.workers) as pool:
        list(pool.map(_chunk, [(args.spec, names[0], 0, 2)] * args.workers))  # warm up
        for name in names:
            tasks = [(args.spec, name, s, min(s + args.chunk, args.episodes))
                     for s in range(0, args.episodes, args.chunk)]
            start = time.perf_counter()
            metrics = _concat(list(pool.map(_chunk, tasks)))
            wall = time.perf_counter() - start
            steps = float(np.nansum(metrics.end_time) / scenario.dt)
            everything[name] = metrics
            a = aggregate(metrics)
            lines.append(f"| {name} | {a['success_rate']:.1%} | {a['collision_rate']:.1%} | "
                         f"{a['stuck_rate']:.1%} | {a['path_error_rms']:.4f} | "
                         f"{a['max_dq_jump_mean']:.3f} | {wall:.0f} s | {steps:,.0f} | "
                         f"{steps / wall:,.0f} /s |")
            print(lines[-1], flush=True)
    print("\n| law | success | collision | stuck | path err rms [m] | mean largest dq jump "
          "[rad/s] | wall | episode-steps | episode-steps/s |\n|" + "---|" * 9)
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
