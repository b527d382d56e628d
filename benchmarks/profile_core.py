"""Where a full default run's time goes: wall time per stage of the planning core.

Wraps the operator stages, evaluation, settling, the repository update and the GEOS queries
with timers (by replacing the module attributes the planner calls through, restored
afterwards), warms the map's caches with seed 0, then runs seeds 1..S and prints each stage's
mean time per run and its share of the run. Stages nest (the safety operator's time includes
its nearest-point queries, evaluation includes ``covers``), so the shares do not add up to
100 %. The timers cost a few per cent themselves: use ``bench_core.py`` for run times.

    .venv/bin/python benchmarks/profile_core.py [--scenario potholes-E] [--seeds 3]
        [--maps-dir ../shared/maps]

Exit codes: 0 ok, 2 bad arguments or a missing map (the message says which).
"""
from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.scenarios import SCENARIO_NAMES, load_scenario  # noqa: E402
from moea_planner.core import PlannerConfig, algorithm, batch, operators, plan, repository, world  # noqa: E402

#: (owner, attribute, label) of every timed function; an operator's ``refine`` (label None) is
#: labelled with the operator's name.
_TIMED = [
    *((cls, "refine", None) for cls in (operators.SafetyOperator, operators.ShortestOperator,
                                        operators.MutationOperator, operators.SmoothnessOperator,
                                        operators.ShortnessOperator,
                                        operators.PositionUpdateOperator)),
    (algorithm, "evaluate", "evaluation"),
    (algorithm, "settle_safety", "settling"),
    (repository.Repository, "update", "repository update"),
    (algorithm.PathBatch, "take", "row copies: take"),
    (algorithm.PathBatch, "put", "row copies: put"),
    (algorithm.PathBatch, "stack", "row copies: stack"),
    (operators, "splice", "splice (operators)"),
    (operators, "split_points", "split_points (smoothness)"),
    (operators, "_shortcut_within_clearance", "within-clearance test (shortest)"),
    (operators.SafetyGrid, "best_neighbour", "safety grid neighbours"),
    (batch, "batch_length_smoothness", "length and smoothness"),
    (batch, "dominated_by", "dominated_by (settling)"),
    (world.World, "critical_points", "GEOS nearest points"),
    (world.World, "segments_free", "GEOS covers (new segments)"),
    (world.World, "chords_free", "GEOS chords (shortcuts)"),
]


@contextmanager
def _timers(totals: dict):
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in _TIMED]
    for (owner, name, label), (_, _, original) in zip(_TIMED, saved):
        def timed(*args, _original=original, _label=label, **kwargs):
            key = _label or args[0].name                 # operator.refine(...): its name
            t0 = time.perf_counter()
            try:
                return _original(*args, **kwargs)
            finally:
                totals[key] += time.perf_counter() - t0
        setattr(owner, name, timed)
    try:
        yield
    finally:
        for owner, name, original in saved:
            setattr(owner, name, original)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="potholes-E", help=f"one of {', '.join(SCENARIO_NAMES)}, a real-map "
                        "case (depot-3, depot-3-r0, tb3_world-0, ...) or random-N")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--maps-dir", type=Path, default=None,
                        help="folder holding potholes.txt (default: $MOEA_PLANNER_SHARED_MAPS or "
                             "../shared/maps)")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be >= 1, got {args.seeds}")
    try:
        sc = load_scenario(args.scenario, args.maps_dir)
    except ValueError as exc:
        print(f"profile_core.py: {exc}", file=sys.stderr)
        return 2
    totals: dict = defaultdict(float)
    with _timers(totals):
        plan(sc.world, sc.start, sc.goal, PlannerConfig(), rng=0)     # warm the map's caches
        totals.clear()
        t0 = time.perf_counter()
        for seed in range(1, args.seeds + 1):
            plan(sc.world, sc.start, sc.goal, PlannerConfig(), rng=seed)
        run = (time.perf_counter() - t0) / args.seeds
    print(f"{args.scenario}: {run:.3f} s per run (mean of seeds 1-{args.seeds}, timers included)")
    for key, total in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {key:34s} {total / args.seeds * 1e3:7.1f} ms  {total / args.seeds / run:6.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
