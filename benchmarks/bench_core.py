"""Benchmark of the planning core (issue 2): full default runs (80 × 100) per scenario.

Prints, per scenario and over >= 5 seeds: median/min/max wall time, generations per second,
seeding time, Pareto-set size, the best length against the exact shortest path, the best
clearance against the largest clearance any path can keep and, where the paper gives reference
points (potholes B/C/E), the median hypervolume as in docs/benchmarks.md.

The achievable clearance is the largest c for which start and goal stay connected in the free
space eroded by c (``free.buffer(-c)``, fine arcs), found by bisection to 1e-5 relative: an
upper bound for every path's safety.

The times come from ``--rounds`` rounds (default 3), each running every scenario with every
seed, so that the same (scenario, seed) runs minutes apart: this shared VM has slow stretches
of several seconds, which in a single round can land on one scenario's five runs and move its
median by a third. The median, min and max are over all rounds' runs; each round's median is
printed too, so one slow round stays visible. The quality columns come from the first round;
every later round must reproduce its objectives exactly (the planner is deterministic per
seed), or the script says which run differed and exits 1.

    .venv/bin/python benchmarks/bench_core.py [--seeds 5] [--rounds 3] [--maps-dir ../shared/maps]
        [--safest-seed grid|widest] [--bottleneck-only]
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import shapely

from moea_planner.core import PlannerConfig, evaluate_path, plan, shortest_path
from moea_planner.core.seeding import clearance_bottleneck

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))   # run as a script: make the benchmarks package importable
from benchmarks.metrics import hypervolume  # noqa: E402
from benchmarks.scenarios import SCENARIO_NAMES, load_scenario  # noqa: E402


def achievable_clearance(world, start, goal) -> float:
    """Largest clearance any start→goal path can keep: bisection on the eroded free space
    with fine arcs (64 segments per quarter circle) to 1e-5 relative."""
    return clearance_bottleneck(world, start, goal, rel_tol=1e-5, quad_segs=64)[0]


def reference_loop_s() -> float:
    """Seconds for a fixed pure-Python workload (10^7 integer additions), best of 3: how fast
    the machine runs right now. This VM's speed changes by tens of percent from minute to
    minute; printing it before and after the runs lets figures from different runs be
    compared."""
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        total = 0
        for i in range(10_000_000):
            total += i
        best = min(best, time.perf_counter() - t0)
    return best


def scenarios(maps_dir: Path):
    """The evaluation's scenarios (benchmarks/scenarios.py); potholes ones are skipped with a
    note when the shared map is absent."""
    for name in SCENARIO_NAMES:
        try:
            yield load_scenario(name, maps_dir)
        except ValueError as exc:
            print(f"# {name} skipped: {exc}", file=sys.stderr)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=_positive, default=5)
    parser.add_argument("--rounds", type=_positive, default=3,
                        help="rounds over all scenarios and seeds (default: %(default)s)")
    parser.add_argument("--maps-dir", type=Path, default=None,
                        help="folder holding potholes.txt (default: $MOEA_PLANNER_SHARED_MAPS or "
                             "../shared/maps)")
    parser.add_argument("--bottleneck-only", action="store_true",
                        help="run with PlannerConfig(safety_bottleneck_only=True)")
    parser.add_argument("--safest-seed", choices=("grid", "widest"), default=PlannerConfig.safest_seed,
                        help="PlannerConfig.safest_seed (default: %(default)s)")
    args = parser.parse_args(argv)
    config = PlannerConfig(safety_bottleneck_only=args.bottleneck_only, safest_seed=args.safest_seed)
    print(f"# machine: {platform.node()} {platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}, shapely {shapely.__version__}")
    print(f"# config: population {config.population_size} x generations {config.generations}, "
          f"safest_seed={config.safest_seed}, safety_bottleneck_only={config.safety_bottleneck_only}; "
          f"seeds 0..{args.seeds - 1}, {args.rounds} round(s)")
    loops = [reference_loop_s()]
    runs = [_ScenarioRuns(sc) for sc in scenarios(args.maps_dir)]
    for round_ in range(args.rounds):
        for scenario in runs:
            for seed in range(args.seeds):
                if not scenario.run(config, seed, round_):
                    print(f"error: {scenario.sc.name} seed {seed} gave other objectives in round "
                          f"{round_ + 1} than in round 1: the planner is not deterministic",
                          file=sys.stderr)
                    return 1
        loops.append(reference_loop_s())
        print(f"# round {round_ + 1} of {args.rounds} done", file=sys.stderr, flush=True)
    print("# machine speed: reference loop " + " / ".join(f"{t:.3f}" for t in loops)
          + " s before the first round and after each")
    header = (f"{'scenario':<16}{'median s':>9}{'min s':>8}{'max s':>8}{'gen/s':>7}{'seed ms':>9}"
              f"{'set':>6}{'len/exact':>11}{'clear/achv':>11}{'HV':>8}  round medians s")
    print(header)
    print("-" * len(header))
    for scenario in runs:
        print(scenario.row())
    print("-" * len(header))
    print("# times: median / min / max over all rounds' runs; reference loop: 10^7 CPython integer "
          "additions, best of 3 (lower is faster)")
    print("# len/exact: worst seed's best length over the exact shortest path (target <= 1.005)")
    print("# clear/achv: worst seed's best clearance over the achievable clearance (target >= 0.95)")
    print("# HV: median hypervolume, paper Table 4 reference points (as docs/benchmarks.md); "
          "- where the paper gives none")
    return 0


def _positive(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


class _ScenarioRuns:
    """One scenario's references (exact shortest length, achievable clearance) and its runs:
    wall times per round, and the first round's results per seed."""

    def __init__(self, sc):
        self.sc = sc
        self.exact = evaluate_path(sc.world, shortest_path(sc.world, sc.start, sc.goal))[0]
        self.best_clear = achievable_clearance(sc.world, sc.start, sc.goal)
        self.times: list[list[float]] = []     # [round][seed] seconds
        self.first: list = []                  # round 1's PlanResult per seed

    def run(self, config: PlannerConfig, seed: int, round_: int) -> bool:
        """Time one plan; False when a later round's objectives differ from round 1's."""
        if len(self.times) == round_:
            self.times.append([])
        t0 = time.perf_counter()
        result = plan(self.sc.world, self.sc.start, self.sc.goal, config, rng=seed)
        self.times[round_].append(time.perf_counter() - t0)
        if round_ == 0:
            self.first.append(result)
            return True
        return np.array_equal(result.objectives, self.first[seed].objectives)

    def row(self) -> str:
        """The scenario's line of the table."""
        times = [t for round_times in self.times for t in round_times]
        med = statistics.median(times)
        first = self.first
        lens = max(r.objectives[:, 0].min() / self.exact for r in first)
        clears = min(-r.objectives[:, 1].min() / self.best_clear for r in first)
        hvs = ([hypervolume(r.objectives, self.sc.ideal, self.sc.nadir) for r in first]
               if self.sc.ideal is not None else [])
        hv = f"{statistics.median(hvs):>8.4f}" if hvs else f"{'-':>8}"
        rounds = " ".join(f"{statistics.median(t):.3f}" for t in self.times)
        return (f"{self.sc.name:<16}{med:>9.3f}{min(times):>8.3f}{max(times):>8.3f}"
                f"{first[0].generations / med:>7.0f}{1e3 * statistics.median(r.seed_time_s for r in first):>9.1f}"
                f"{statistics.median(len(r) for r in first):>6.0f}"
                f"{lens:>11.5f}{clears:>11.4f}{hv}  {rounds}")


if __name__ == "__main__":
    sys.exit(main())
