"""Benchmark of warm-start replanning (issue 20): a 1 m box dropped across the best route.

On nav2's depot map (../shared/maps/nav2/depot.yaml, robot radius 0.2 m, start (2, 2),
goal (28, 13), the paper's defaults: 80 x 100), per seed:

1. a cold plan on the map: its best-compromise route;
2. a 1 m x 1 m box centred on that route's midpoint (half its length) joins the obstacles:
   a new World of the grid's obstacles plus the box, as the node builds it
   (``moea_planner/ros/worker.py`` ``build_world``), prepared with ``prepare_world`` (the node
   does that on the map's arrival, before any request);
3. a cold replan and a warm replan seeded with the first plan's set
   (``Planner(..., initial_paths=first)``: re-anchored, repaired or dropped where they
   now collide), same seed, each stepped one generation at a time, each on its own copy of
   the new World (built and prepared alike), so that neither finds caches the other built.

Reported per seed: the cold replan's time and final hypervolume (HV), the time at which the
warm replan's repository first reaches that HV (time to the end of that generation,
including the warm start's repair and seeding) and that time as a share of the cold
replan's time (target <= 50 %), the warm replan's own final HV and full time, and both
replans' HV at half the cold replan's time (what a budget of that much would return). HV is
``benchmarks.metrics.hypervolume`` with the paper's reference points (§5) taken from the
union of every front of both replans, so both are measured on one scale. Only the planners'
``step()`` calls are timed (the per-generation HV bookkeeping is not).

    .venv/bin/python benchmarks/bench_replan.py [--seeds 10] [--map PATH] [--markdown]
        [--safety path|corridor]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from shapely.geometry import LineString, box

from moea_planner.core import Planner, PlannerConfig, World, plan, prepare_world
from moea_planner.maps import load_map

try:
    from benchmarks.metrics import hypervolume, paper_reference_points
except ImportError:      # run as a script from the repository root
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from benchmarks.metrics import hypervolume, paper_reference_points

ROOT = Path(__file__).resolve().parents[1]
DEPOT = ROOT.parent / "shared" / "maps" / "nav2" / "depot.yaml"
START, GOAL = (2.0, 2.0), (28.0, 13.0)
RADIUS = 0.2
BOX = 1.0


def box_across(route: np.ndarray, size: float = BOX):
    """A size x size square centred on the point half-way along ``route`` (N, 2)."""
    line = LineString(route)
    centre = line.interpolate(0.5, normalized=True)
    half = size / 2.0
    return box(centre.x - half, centre.y - half, centre.x + half, centre.y + half)


def stepped(planner: Planner) -> tuple[list[float], list[np.ndarray]]:
    """Run a planner to its end; after each generation the cumulative step time (s) and a
    copy of the repository's objectives."""
    times, fronts, spent = [], [], 0.0
    while planner.has_next():
        t0 = time.perf_counter()
        planner.step()
        spent += time.perf_counter() - t0
        times.append(spent)
        fronts.append(planner.result().objectives.copy())
    return times, fronts


def _front_at(t: float, build: float, times: list[float], fronts: list[np.ndarray]):
    """The repository's objectives after the last generation finished by time ``t`` (s, the
    planner's construction included), or None if none had."""
    done = [front for spent, front in zip(times, fronts) if build + spent <= t]
    return done[-1] if done else None


def run_seed(world: World, config: PlannerConfig, seed: int) -> dict:
    first = plan(world, START, GOAL, config, rng=seed)
    obstacle = box_across(first.best_path)

    def changed() -> World:
        new = World(world.original_border, list(world.original_obstacles) + [obstacle],
                    robot_radius=RADIUS)
        prepare_world(new, config)
        return new

    cold_world, warm_world = changed(), changed()
    t0 = time.perf_counter()
    cold_planner = Planner(cold_world, START, GOAL, config, rng=seed)
    build_cold = time.perf_counter() - t0
    cold_times, cold_fronts = stepped(cold_planner)
    t0 = time.perf_counter()
    warm_planner = Planner(warm_world, START, GOAL, config, rng=seed, initial_paths=first)
    build_warm = time.perf_counter() - t0
    warm_times, warm_fronts = stepped(warm_planner)
    ideal, nadir = paper_reference_points(cold_fronts + warm_fronts, START, GOAL)
    cold_hv = hypervolume(cold_fronts[-1], ideal, nadir)
    cold_total = build_cold + cold_times[-1]
    reached = reached_99 = None
    for k, front in enumerate(warm_fronts):
        hv = hypervolume(front, ideal, nadir)
        if reached_99 is None and hv >= 0.99 * cold_hv:
            reached_99 = build_warm + warm_times[k]
        if hv >= cold_hv:
            reached = (k + 1, build_warm + warm_times[k])
            break
    cold_99 = next(build_cold + t for t, f in zip(cold_times, cold_fronts)
                   if hypervolume(f, ideal, nadir) >= 0.99 * cold_hv)
    half = 0.5 * cold_total                 # the front each replan holds at half the cold time
    cold_half = _front_at(half, build_cold, cold_times, cold_fronts)
    warm_half = _front_at(half, build_warm, warm_times, warm_fronts)
    kept = warm_planner.result()
    return {"seed": seed, "first_paths": len(first), "first_best_length": first.objectives[first.best_index, 0],
            "cold_s": cold_total, "cold_hv": cold_hv, "cold_paths": len(cold_planner.result()),
            "warm_total_s": build_warm + warm_times[-1],
            "warm_hv": hypervolume(warm_fronts[-1], ideal, nadir), "warm_paths": len(kept),
            "reached_generation": None if reached is None else reached[0],
            "reached_s": None if reached is None else reached[1],
            "share": None if reached is None else reached[1] / cold_total,
            "cold_99_s": cold_99, "warm_99_s": reached_99,
            "cold_half_hv": None if cold_half is None else hypervolume(cold_half, ideal, nadir),
            "warm_half_hv": None if warm_half is None else hypervolume(warm_half, ideal, nadir),
            "warm_gen1_hv": hypervolume(warm_fronts[0], ideal, nadir),
            "cold_gen1_hv": hypervolume(cold_fronts[0], ideal, nadir)}


def _hv_text(hv) -> str:
    return "-" if hv is None else f"{hv:.3f}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--map", default=str(DEPOT), help="map_server YAML (default: depot)")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    parser.add_argument("--safety", choices=("path", "corridor"), default="path",
                        help="safety measure (default: the library's, path; the node's is corridor)")
    args = parser.parse_args()
    if not Path(args.map).is_file():
        print(f"map not found: {args.map}", file=sys.stderr)
        return 2
    world = load_map(args.map, robot_radius=RADIUS).world
    config = PlannerConfig(safety=args.safety)
    prepare_world(world, config)
    rows = []
    for seed in range(args.seeds):
        row = run_seed(world, config, seed)
        rows.append(row)
        print(f"seed {seed}: cold {row['cold_s']:.2f} s HV {row['cold_hv']:.4f}; warm reaches it "
              + (f"at generation {row['reached_generation']}, {row['reached_s']:.2f} s "
                 f"({row['share'] * 100:.0f} %)" if row["share"] is not None else "never")
              + f"; warm final HV {row['warm_hv']:.4f} in {row['warm_total_s']:.2f} s",
              file=sys.stderr, flush=True)
    fmt = (lambda cells: "| " + " | ".join(cells) + " |") if args.markdown else \
        (lambda cells: "  ".join(f"{c:>12}" for c in cells))
    print(f"Warm vs cold replan, {Path(args.map).name} r={RADIUS} m, start {START} goal {GOAL}, "
          f"a {BOX:g} m box on the best route's midpoint, paper defaults (80 x 100), {args.safety} safety, "
          f"{args.seeds} seeds")
    header = ["seed", "cold s", "cold HV", "warm reaches", "warm s", "warm/cold",
              "warm HV (end)", "warm total s", "HV at ½ cold s c/w", "HV gen 1 c/w",
              "99 % HV c/w s"]
    print(fmt(header))
    if args.markdown:
        print("|" + "---|" * len(header))
    for r in rows:
        reached = "never" if r["share"] is None else f"gen {r['reached_generation']}"
        print(fmt([str(r["seed"]), f"{r['cold_s']:.2f}", f"{r['cold_hv']:.4f}", reached,
                   "-" if r["share"] is None else f"{r['reached_s']:.2f}",
                   "-" if r["share"] is None else f"{r['share'] * 100:.0f} %",
                   f"{r['warm_hv']:.4f}", f"{r['warm_total_s']:.2f}",
                   f"{_hv_text(r['cold_half_hv'])}/{_hv_text(r['warm_half_hv'])}",
                   f"{r['cold_gen1_hv']:.3f}/{r['warm_gen1_hv']:.3f}",
                   f"{r['cold_99_s']:.2f}/" + ("-" if r["warm_99_s"] is None
                                                else f"{r['warm_99_s']:.2f}")]))
    shares = [r["share"] for r in rows if r["share"] is not None]
    within = sum(1 for s in shares if s <= 0.5)
    median = statistics.median([s if s is not None else float("inf")
                                for s in (r["share"] for r in rows)])
    print(f"median warm/cold {median * 100:.0f} %; reached within 50 % on {within}/{len(rows)} "
          f"seeds (target: <= 50 %); median cold {statistics.median(r['cold_s'] for r in rows):.2f} s")
    print(f"full runs: warm {statistics.median(r['warm_total_s'] for r in rows):.2f} s against "
          f"cold {statistics.median(r['cold_s'] for r in rows):.2f} s (medians; the warm paths "
          f"carry more points, so its generations cost more)")
    w99 = [r["warm_99_s"] / r["cold_s"] for r in rows if r["warm_99_s"] is not None]
    print(f"99 % of the cold replan's final HV: cold after a median "
          f"{statistics.median(r['cold_99_s'] / r['cold_s'] for r in rows) * 100:.0f} % of its time; "
          f"warm on {len(w99)}/{len(rows)} seeds, after a median "
          + (f"{statistics.median(w99) * 100:.0f} %" if w99 else "-") + " of the cold time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
