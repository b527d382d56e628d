"""Benchmark of the trade-off set on real ROS maps (issue 19): does the corridor safety
measure give sets that keep the best clearance and the worthwhile routes?

Maps, cases and the raw-grid check are bench_realmaps' (imported, not copied): nav2's depot
and TurtleBot3's tb3_world (../shared/maps/nav2/), ``--cases`` (default 5) seeded far-apart
start/goal pairs per map (``make_cases``, the same pairs as bench_realmaps'), robot radius
0.2 m. Per case and seed 0..S-1 it plans with
``PlannerConfig(safety="corridor", endpoint_zone=1.0)`` (the paper's defaults otherwise) and,
for comparison, with ``safety="path"`` (paper eq. 3). Each measure plans on a World of its
own, loaded and prepared (``prepare_world``, not timed) the same way, so that neither
inherits what the other's plans taught a shared world's caches; the two measures' plans of a
case and seed run one after the other, so both see the same machine load.

Per set it measures:

1. Clearance. The set's best corridor clearance (max over its paths of
   ``CorridorMeasure(start, goal, 1.0).path_clearance``) over the corridor bottleneck limit
   (``clearance_bottleneck(..., rel_tol, quad_segs, measure=CorridorMeasure(...))``), and the
   set's best path clearance (eq. 3: max over its paths of the least clearance) over the plain
   bottleneck limit. Both clearances and both limits are measured on the reference world: a
   World built separately from the raw grid with the robot radius and *no* simplification
   (``bench_realmaps.reference_world(grid, 0.2, simplify=False)``: the exactly inflated
   cells; the planner's world may grow them by up to a quarter cell), never the planner's.
   A case's ratio is the worst seed's.
2. Routes: the distinct ``result.routes`` of the set (homotopy classes by H-signature).
3. The blocking check. Take the route of the set's best compromise (``best_index``) and a path
   of it: its taut path when the route is among those of the exact shortest path and of the
   ROUTE_SEARCH shortest paths of other routes that ``seeding.route_seeds`` finds by blocking
   corridors in turn (computed per case and world, the same for every seed); otherwise the
   set's shortest path of the route. Put a barrier across its corridor:
   ``route_barriers.barrier_across`` on that path (from its bend nearest the middle to the
   boundary along the outer bisector), with the first end moved to the boundary point nearest
   to it: a taut path bends at obstacle corners, so nothing moves; the set's paths bend in
   free space, and the visibility graph,
   whose vertices are obstacle corners, cannot bend round a barrier end there, so the search
   would not be exact (it rounds the nearest corners instead, with turns of up to 180 deg) and
   the corridor could leak past the barrier. Then find the exact shortest path avoiding the
   barrier (``VisibilityGraph.of(world).shortest_path(..., barriers=)`` on the planner's
   world). When that path still follows the blocked route, the barrier across that path (an
   exact shortest path, taut) is added and the search repeated, up to MAX_BARRIERS barriers.
   The path found, of another route, is the alternative; its objectives are
   ``evaluate_path(world, path, measure)`` with the run's own safety measure (corridor for the
   corridor runs, eq. 3 for the path runs: the set is Pareto-optimal in its own objectives).
   It is non-dominated when no set member dominates it (``pareto.dominated_by``), and its
   route is in the set when a set path has its signature (``RouteSignature`` on the planner's
   world, over the set's paths plus the alternative). The target: every non-dominated
   alternative's route is in the set.
4. Raw-grid violations of every returned path (``RawGridChecker``, bench_realmaps').
5. Plan time (``elapsed_s``), the median over seeds, so the corridor measure's cost shows.

Targets, printed with PASS/FAIL and the measured figure. Quality (sets the exit status), on the
corridor runs: best corridor clearance >= 0.95 x the corridor limit in every case; every
non-dominated alternative's route in the set; and on every run of both measures: 0 paths
violating the raw grid, every plan returns. Comparison (reported only), on the path runs: best
path clearance >= 0.95 x the plain limit (bench_realmaps enforces it), and the blocking check.
Exit status: 0 when all quality targets pass, 1 when one fails, 2 for bad arguments or missing
maps.

The default (2 maps x 5 cases x 3 seeds x 2 measures = 60 full plans) takes about 3 minutes
on the project's 2-core VM (182 s on 2026-12-17; 5 minutes while other jobs loaded it), three
fifths of it depot's plans; ``--quick`` takes a few seconds.

    .venv/bin/python benchmarks/bench_tradeoff.py [--maps depot tb3_world] [--seeds 3]
        [--cases 5] [--rel-tol 1e-3] [--quad-segs 16] [--maps-dir ../shared/maps/nav2]
        [--json OUT] [--markdown] [--quick]
"""
from __future__ import annotations

import math
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))   # run as a script: make the benchmarks package importable
from benchmarks.bench_core import reference_loop_s  # noqa: E402
from benchmarks.bench_realmaps import (CASE_RADIUS, CASE_SEED, CLEARANCE_TARGET,  # noqa: E402
                                       MAP_NAMES, Case, RawGridChecker,
                                       _f, _table, map_arguments, map_cases, missing_maps,
                                       print_header, print_targets, reference_world,
                                       write_json)
from moea_planner.core import (NoValidPathError, PlannerConfig, PlannerError,  # noqa: E402
                               PlanResult, evaluate_path, plan, prepare_world)
from moea_planner.core.corridor import CorridorMeasure  # noqa: E402
from moea_planner.core.pareto import dominated_by  # noqa: E402
from moea_planner.core.routes import RouteSignature  # noqa: E402
from moea_planner.core.route_barriers import barrier_across  # noqa: E402
from moea_planner.core.seeding import clearance_bottleneck, route_seeds  # noqa: E402
from moea_planner.core.visibility import VisibilityGraph  # noqa: E402
from moea_planner.maps import load_map  # noqa: E402

#: Robot radius of every plan, metres (bench_realmaps' cases are connected at this radius).
ROBOT_RADIUS = CASE_RADIUS
#: The corridor measure's endpoint zone, metres (at most a quarter of the start-goal distance).
ENDPOINT_ZONE = 1.0
#: Safety measures compared: the one under test first.
MEASURES = ("corridor", "path")
#: Barriers the blocking check puts up at most before it gives up on a leaking corridor.
MAX_BARRIERS = 3
#: Other routes whose taut paths the blocking check looks for (``route_seeds``' count; the
#: search stops earlier when no path avoids the barriers so far).
ROUTE_SEARCH = 8
#: Generations of a --quick run.
QUICK_GENERATIONS = 5


# --------------------------------------------------------------------------- measurements
def set_clearances(world, paths: list, measure: CorridorMeasure) -> tuple[np.ndarray, np.ndarray]:
    """Corridor clearance (``measure``) and path clearance (eq. 3: the least over the whole
    path) of each of ``paths`` ((N_k >= 2, 2) metres each) in ``world``: ((M,), (M,)) metres,
    computed in one batch over all segments."""
    if not paths:
        return np.zeros(0), np.zeros(0)
    a = np.concatenate([p[:-1] for p in paths])
    b = np.concatenate([p[1:] for p in paths])
    first = np.cumsum([0] + [len(p) - 1 for p in paths[:-1]])
    corridor = np.minimum.reduceat(measure.clearance(world, a, b)[0], first)
    whole = np.minimum.reduceat(world.segment_clearance(a, b), first)
    return corridor, whole


def route_paths(world, start, goal, count: int = ROUTE_SEARCH) -> dict[bytes, np.ndarray]:
    """Taut paths of the first routes: the exact shortest path and up to ``count`` shortest
    paths of other routes (``seeding.route_seeds``, corridors blocked in turn), keyed by their
    ``RouteSignature`` (bytes). (N, 2) metres each."""
    first = VisibilityGraph.of(world).shortest_path(start, goal)
    signature = RouteSignature(world, start, goal)
    paths = [first] + route_seeds(world, start, goal, first, count)
    return {key.tobytes(): path for key, path in zip(signature.of_paths(paths), paths)}


def _barrier(world, path: np.ndarray) -> tuple[np.ndarray, float] | None:
    """``route_barriers.barrier_across(world, path)`` with its first end moved to the boundary
    point nearest to it, and how far it moved (metres); None when there is no barrier. On a taut
    path the first end is an obstacle corner already (it moves 0); on any other path it is a
    bend in free space, which the visibility graph cannot bend at: the search would not be
    exact (paths round the nearest corners instead) and the corridor could leak past it."""
    barrier = barrier_across(world, path)
    if barrier is None:
        return None
    line = shapely.shortest_line(shapely.Point(barrier[0]), world.boundary)
    nearest = shapely.get_coordinates(line)[1]
    return np.array([nearest, barrier[1]]), float(np.hypot(*(nearest - barrier[0])))


def blocking_check(world, result: PlanResult, measure: CorridorMeasure | None,
                   taut: dict[bytes, np.ndarray] | None = None,
                   max_barriers: int = MAX_BARRIERS) -> dict:
    """Block the route of the set's best compromise and look at the best way round (module
    docstring, item 3).

    Args:
        world: the planner's world.
        result: the set (its paths, objectives, best_index, start, goal).
        measure: the safety measure of the set's objectives (None: eq. 3).
        taut: :func:`route_paths` of the plan (computed here when None).

    Returns:
        {"found": bool, "reason": why not found or None, "source": "taut" (the route's path
        from :func:`route_paths`) or "set" (the set's shortest path of the route), "barriers":
        (Q, 2, 2) list, "snap_m": how far the first barrier's end moved to the boundary,
        "blocked_length": length of the path blocked, "alternative": (N, 2) list,
        "objectives": (3,) list, "nondominated": bool, "contained": bool, "route": the set's
        route id of the alternative's route or None}.
    """
    out = {"found": False, "reason": None, "source": None, "barriers": [], "snap_m": math.nan,
           "blocked_length": math.nan, "alternative": None, "objectives": None,
           "nondominated": False, "contained": False, "route": None}
    if len(result) == 0:
        out["reason"] = "empty set"
        return out
    paths = [np.asarray(p, float) for p in result.paths]
    objectives = np.asarray(result.objectives, float).reshape(-1, 3)
    if taut is None:
        taut = route_paths(world, result.start, result.goal)
    signature = RouteSignature(world, result.start, result.goal)
    signatures = signature.of_paths(paths)
    blocked = signatures[result.best_index]
    path = taut.get(blocked.tobytes())
    out["source"] = "set" if path is None else "taut"
    if path is None:
        members = np.flatnonzero((signatures == blocked).all(axis=1))
        path = paths[int(members[np.argmin(objectives[members, 0])])]
    out["blocked_length"] = float(np.hypot(*np.diff(path, axis=0).T).sum())
    graph = VisibilityGraph.of(world)
    barriers = []
    while True:
        if len(barriers) == max_barriers:
            out["reason"] = f"the corridor leaks: still the blocked route after {max_barriers} barriers"
            return out
        made = _barrier(world, path)
        if made is None:
            out["reason"] = "no barrier across the corridor"
            return out
        barriers.append(made[0])
        if len(barriers) == 1:
            out["snap_m"] = made[1]
        out["barriers"] = np.array(barriers).tolist()
        try:
            path = graph.shortest_path(result.start, result.goal, barriers=np.array(barriers))
        except NoValidPathError:
            out["reason"] = "no path avoids the barrier(s)"
            return out
        route = signature.of_paths([path])[0]
        if not np.array_equal(route, blocked):
            break
        # Still the blocked route: the barrier did not span the corridor. ``path`` is an
        # exact shortest path (taut), so the barrier across it does.
    values = evaluate_path(world, path, measure)
    same = np.flatnonzero((signatures == route).all(axis=1))
    out.update(found=True, alternative=path.tolist(), objectives=values.tolist(),
               nondominated=not bool(dominated_by(values[None], objectives)[0]),
               contained=bool(len(same)),
               route=int(np.asarray(result.routes)[same[0]]) if len(same) and len(result.routes) else None)
    return out


def case_limits(reference, case: Case, rel_tol: float, quad_segs: int) -> dict:
    """The case's two bottleneck limits on the reference world: {"corridor": m, "path": m,
    "zone": m, "seconds": {"corridor": s, "path": s}}."""
    measure = CorridorMeasure(case.start, case.goal, ENDPOINT_ZONE)
    t0 = time.perf_counter()
    corridor = clearance_bottleneck(reference, case.start, case.goal, rel_tol=rel_tol,
                                    quad_segs=quad_segs, measure=measure)[0]
    t1 = time.perf_counter()
    whole = clearance_bottleneck(reference, case.start, case.goal, rel_tol=rel_tol,
                                 quad_segs=quad_segs)[0]
    t2 = time.perf_counter()
    return {"corridor": float(corridor), "path": float(whole), "zone": measure.zone,
            "seconds": {"corridor": t1 - t0, "path": t2 - t1}}


# --------------------------------------------------------------------------- runs
def _ratio(clearance: float, limit: float) -> float:
    """Clearance over its limit (1 when the limit is 0: nothing better is possible)."""
    return clearance / limit if limit > 0 else 1.0


@dataclass
class CaseRun:
    """Everything measured for one (map, case, safety measure) over the seeds."""

    map: str
    case: Case
    measure: str
    limits: dict
    plans: list = field(default_factory=list)        # per seed: dict of figures
    violations: list = field(default_factory=list)   # (seed, path index, reason)
    errors: list = field(default_factory=list)
    route_paths_s: float = math.nan                  # the blocking check's route_paths

    @property
    def plan_s(self) -> float:
        """Median plan time over the seeds, seconds."""
        return statistics.median(p["elapsed_s"] for p in self.plans) if self.plans else math.nan

    @property
    def size(self) -> float:
        return statistics.median(p["size"] for p in self.plans) if self.plans else 0

    @property
    def routes(self) -> tuple[int, int]:
        """Fewest and most routes of a seed's set."""
        counts = [p["routes"] for p in self.plans] or [0]
        return min(counts), max(counts)

    def clearance(self, kind: str) -> float:
        """Worst seed's best ``kind`` ("corridor" or "path") clearance, metres."""
        return min((p[f"best_{kind}_clearance"] for p in self.plans), default=math.nan)

    def ratio(self, kind: str) -> float:
        """Worst seed's best ``kind`` clearance over its limit (0 without a plan)."""
        return min((_ratio(p[f"best_{kind}_clearance"], self.limits[kind]) for p in self.plans),
                   default=0.0)

    def blocking(self) -> dict:
        """Seeds whose blocked path was the route's taut path (not the set's), whose
        alternative was found, non-dominated, non-dominated with its route in the set, and
        non-dominated with its route missing."""
        checks = [p["blocking"] for p in self.plans]
        nd = [c for c in checks if c["found"] and c["nondominated"]]
        return {"taut": sum(c["source"] == "taut" for c in checks),
                "found": sum(c["found"] for c in checks), "nondominated": len(nd),
                "contained": sum(c["contained"] for c in nd),
                "missing": sum(not c["contained"] for c in nd)}

    def flags(self) -> list[str]:
        out = []
        if self.errors:
            out.append("error")
        if self.violations:
            out.append("violation")
        if self.ratio(self.measure) < CLEARANCE_TARGET:
            out.append("clearance")
        if self.blocking()["missing"]:
            out.append("missing-route")
        if self.plans and self.routes[0] < 2:
            out.append("1-route")
        return out


def _run_plan(world, reference, case: Case, config: PlannerConfig, seed: int,
              checker: RawGridChecker, taut: dict, run: CaseRun) -> None:
    """One plan and everything measured of its set, appended to ``run`` (``taut``: the
    case's :func:`route_paths` on ``world``)."""
    try:
        result = plan(world, case.start, case.goal, config, rng=seed)
    except PlannerError as exc:
        run.errors.append(f"seed {seed}: {type(exc).__name__}: {exc}")
        return
    for k, path in enumerate(result.paths):
        reason = checker.violation(path, ROBOT_RADIUS)
        if reason is not None:
            run.violations.append((seed, k, reason))
    corridor_measure = CorridorMeasure(case.start, case.goal, ENDPOINT_ZONE)
    corridor, whole = set_clearances(reference, result.paths, corridor_measure)
    block = blocking_check(world, result, corridor_measure if config.safety == "corridor" else None,
                           taut)
    objectives = np.asarray(result.objectives).reshape(-1, 3)
    run.plans.append({
        "seed": seed, "elapsed_s": result.elapsed_s, "seed_time_s": result.seed_time_s,
        "generations": result.generations, "stop_reason": result.stop_reason, "size": len(result),
        "routes": len(set(np.asarray(result.routes).tolist())),
        "best_corridor_clearance": float(corridor.max()) if len(corridor) else 0.0,
        "best_path_clearance": float(whole.max()) if len(whole) else 0.0,
        "best_index": result.best_index,
        "best_route": int(result.routes[result.best_index]) if len(result) else None,
        "best_objectives": objectives[result.best_index].tolist() if len(result) else None,
        "min_length": float(objectives[:, 0].min()) if len(result) else math.inf,
        "blocking": block})


def run_map(grid, cases: list[Case], configs: dict, seeds: int, rel_tol: float,
            quad_segs: int) -> tuple[dict, list[CaseRun]]:
    """Load and prepare one World per measure, build the reference world, run every case."""
    pre = {"map": grid.name, "radius": ROBOT_RADIUS}
    worlds = {}
    for name, config in configs.items():
        t0 = time.perf_counter()
        worlds[name] = load_map(grid.yaml_path, robot_radius=ROBOT_RADIUS).world
        load_s = time.perf_counter() - t0
        pre[name] = {"load_s": load_s, "prepare_s": prepare_world(worlds[name], config).total_s}
    t0 = time.perf_counter()
    reference = reference_world(grid, ROBOT_RADIUS, simplify=False)
    pre["reference_s"] = time.perf_counter() - t0
    checker = RawGridChecker(grid)
    runs = []
    for case in cases:
        limits = case_limits(reference, case, rel_tol, quad_segs)
        by_measure = {name: CaseRun(grid.name, case, name, limits) for name in configs}
        taut = {}
        for name, run in by_measure.items():
            t0 = time.perf_counter()
            taut[name] = route_paths(worlds[name], case.start, case.goal)
            run.route_paths_s = time.perf_counter() - t0
        for seed in range(seeds):
            for name, config in configs.items():
                _run_plan(worlds[name], reference, case, config, seed, checker, taut[name],
                          by_measure[name])
        runs.extend(by_measure.values())
        print(f"# {grid.name} case {case.index}: " + "; ".join(
            f"{r.measure} plan {r.plan_s:.2f} s, routes {r.routes[0]}-{r.routes[1]}, "
            f"clear/limit {r.ratio(r.measure):.3f}" for r in by_measure.values()),
            file=sys.stderr, flush=True)
    return pre, runs


# --------------------------------------------------------------------------- report
def case_table(runs: list[CaseRun], markdown: bool) -> str:
    headers = ["map", "case", "dist m", "zone m", "plan s", "set", "routes", "corr m", "c.limit m",
               "corr/lim", "path m", "p.limit m", "path/lim", "taut", "alt", "nd", "nd in", "viol",
               "flags"]
    rows = []
    for r in runs:
        lo, hi = r.routes
        b = r.blocking()
        rows.append([r.map, str(r.case.index), _f(r.case.distance, 2), _f(r.limits["zone"], 2),
                     _f(r.plan_s, 3), f"{r.size:g}", f"{lo}" if lo == hi else f"{lo}-{hi}",
                     _f(r.clearance("corridor"), 3), _f(r.limits["corridor"], 3),
                     _f(r.ratio("corridor"), 4), _f(r.clearance("path"), 3),
                     _f(r.limits["path"], 3), _f(r.ratio("path"), 4), str(b["taut"]),
                     str(b["found"]), str(b["nondominated"]), str(b["contained"]),
                     str(len(r.violations)), ",".join(r.flags()) or "-"])
    return _table(headers, rows, markdown)


def _groups(runs: list[CaseRun]) -> list[tuple[str, str, list[CaseRun]]]:
    """(map label, measure, runs) per map and measure, then over all maps per measure."""
    maps = list(dict.fromkeys(r.map for r in runs))
    measures = list(dict.fromkeys(r.measure for r in runs))
    out = [(m, s, [r for r in runs if r.map == m and r.measure == s]) for m in maps for s in measures]
    if len(maps) > 1:
        out += [("all", s, [r for r in runs if r.measure == s]) for s in measures]
    return out


def summary_table(runs: list[CaseRun], markdown: bool) -> str:
    headers = ["maps", "safety", "plans", "plan s med", "plan s max", "set med", ">=2 routes",
               "corr/lim worst", "path/lim worst", "taut", "alt", "nd", "nd in", "viol"]
    rows = []
    for label, measure, group in _groups(runs):
        times = [p["elapsed_s"] for r in group for p in r.plans]
        sizes = [p["size"] for r in group for p in r.plans]
        blocks = [r.blocking() for r in group]
        rows.append([label, measure, str(len(times)),
                     _f(statistics.median(times), 3) if times else "-",
                     _f(max(times), 3) if times else "-",
                     f"{statistics.median(sizes):g}" if sizes else "-",
                     f"{sum(r.plans != [] and r.routes[0] >= 2 for r in group)}/{len(group)}",
                     _f(min(r.ratio("corridor") for r in group), 4),
                     _f(min(r.ratio("path") for r in group), 4),
                     str(sum(b["taut"] for b in blocks)), str(sum(b["found"] for b in blocks)), str(sum(b["nondominated"] for b in blocks)),
                     str(sum(b["contained"] for b in blocks)),
                     str(sum(len(r.violations) for r in group))])
    return _table(headers, rows, markdown)


def _where(run: CaseRun) -> str:
    return f"{run.map} case {run.case.index}"


def targets(runs: list[CaseRun]) -> list[dict]:
    """The issue's targets: name, kind (quality = enforced, comparison = reported), pass, figure."""
    out = []

    def add(name, kind, ok, figure):
        out.append({"target": name, "kind": kind, "pass": bool(ok), "measured": figure})

    if not runs:
        return out
    for measure, kind in (("corridor", "quality"), ("path", "comparison")):
        group = [r for r in runs if r.measure == measure]
        if not group:
            continue
        worst = min(group, key=lambda r: r.ratio(measure))
        add(f"{measure}: best {measure} clearance >= {CLEARANCE_TARGET:g} x the "
            f"{'corridor' if measure == 'corridor' else 'plain'} bottleneck limit in every case", kind,
            worst.ratio(measure) >= CLEARANCE_TARGET,
            f"worst {worst.ratio(measure):.4f} ({_where(worst)}); "
            f"{sum(r.ratio(measure) < CLEARANCE_TARGET for r in group)} of {len(group)} cases below")
        blocks = [r.blocking() for r in group]
        sets = sum(len(r.plans) for r in group)
        found, nd = sum(b["found"] for b in blocks), sum(b["nondominated"] for b in blocks)
        contained, taut = sum(b["contained"] for b in blocks), sum(b["taut"] for b in blocks)
        missing = [f"{_where(r)} ({b['missing']} seed(s))" for r, b in zip(group, blocks) if b["missing"]]
        add(f"{measure}: blocking check: every non-dominated alternative's route is in the set", kind,
            contained == nd,
            f"{sets} sets (blocked on the route's taut path in {taut}): alternative found in "
            f"{found}, non-dominated {nd}, its route in the set {contained}"
            + (f"; missing: {', '.join(missing)}" if missing else ""))
    paths = sum(p["size"] for r in runs for p in r.plans)
    bad = sum(len(r.violations) for r in runs)
    add("0 returned paths violating the raw grid (both measures)", "quality", bad == 0,
        f"{bad} of {paths} paths violate")
    errors = sum(len(r.errors) for r in runs)
    if errors:
        add("every plan returns", "quality", False, f"{errors} plan(s) raised")
    return out


def figures(runs: list[CaseRun]) -> list[str]:
    """Reported figures that are no target: routes per set and the corridor measure's cost."""
    out = []
    for measure in MEASURES:
        group = [r for r in runs if r.measure == measure]
        if group:
            every = sum(bool(r.plans) and r.routes[0] >= 2 for r in group)
            some = sum(bool(r.plans) and r.routes[1] >= 2 for r in group)
            out.append(f"{measure}: cases whose set holds >= 2 routes: {every} of {len(group)} on every "
                       f"seed, {some} on some seed")
    times = {m: [p["elapsed_s"] for r in runs if r.measure == m for p in r.plans] for m in MEASURES}
    if all(times.values()):
        cm, pm = statistics.median(times["corridor"]), statistics.median(times["path"])
        per_map = []
        for name in dict.fromkeys(r.map for r in runs):
            t = {m: [p["elapsed_s"] for r in runs if r.map == name and r.measure == m for p in r.plans]
                 for m in MEASURES}
            if all(t.values()):
                per_map.append(f"{name} {statistics.median(t['corridor']):.3f} / "
                               f"{statistics.median(t['path']):.3f} s")
        out.append(f"plan time corridor / path: median {cm:.3f} / {pm:.3f} s "
                   f"(x{cm / pm:.2f}); " + ", ".join(per_map))
    return out


# --------------------------------------------------------------------------- main
def main(argv=None) -> int:
    parser = map_arguments(__doc__.split("\n\n")[0],
                           "plans per case and measure, seeds 0..S-1 (default: %(default)s, ~3 min)")
    parser.add_argument("--quick", action="store_true",
                        help=f"smoke test: tb3_world (or the first --maps), 1 case, 1 seed, "
                             f"{QUICK_GENERATIONS} generations")
    args = parser.parse_args(argv)
    if not 0 < args.rel_tol < 1:
        parser.error(f"--rel-tol must be in (0, 1), got {args.rel_tol}")
    base = PlannerConfig(endpoint_zone=ENDPOINT_ZONE)
    maps = args.maps or list(MAP_NAMES)
    seeds, n_cases = args.seeds, args.cases
    if args.quick:
        maps = [args.maps[0]] if args.maps else ["tb3_world"]
        seeds, n_cases = 1, 1
        base = base.replace(generations=QUICK_GENERATIONS)
    configs = {m: base.replace(safety=m) for m in MEASURES}
    error = missing_maps(args.maps_dir, maps)
    if error:
        print(error, file=sys.stderr)
        return 2

    wall0 = time.perf_counter()
    loop_before = print_header(
        f"population {base.population_size} x generations {base.generations}; "
        f"safety {' vs '.join(MEASURES)}, endpoint_zone {ENDPOINT_ZONE:g} m; robot radius "
        f"{ROBOT_RADIUS:g} m; seeds 0..{seeds - 1}; maps {', '.join(maps)}; {n_cases} case(s) per "
        f"map (case seed {CASE_SEED}); bottleneck rel_tol {args.rel_tol:g}, quad_segs "
        f"{args.quad_segs}; blocking: {ROUTE_SEARCH + 1} routes searched, up to {MAX_BARRIERS} "
        "barriers" + ("; QUICK" if args.quick else ""))

    pre_all, runs_all, cases_json = [], [], {}
    for name in maps:
        try:
            grid, cases, cases_json[name] = map_cases(args.maps_dir, name, n_cases)
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        pre, runs = run_map(grid, cases, configs, seeds, args.rel_tol, args.quad_segs)
        pre_all.append(pre)
        runs_all.extend(runs)
    loop_after = reference_loop_s()
    wall = time.perf_counter() - wall0

    print(f"# machine speed: reference loop {loop_before:.3f} / {loop_after:.3f} s before / after "
          "the runs (10^7 CPython integer additions, best of 3; lower is faster)")
    for p in pre_all:
        print(f"# {p['map']}: " + "; ".join(
            f"{m} world load {p[m]['load_s']:.3f} s + prepare {p[m]['prepare_s']:.3f} s" for m in MEASURES)
            + f"; exact reference world {p['reference_s']:.3f} s")
    note = "" if args.markdown else "# "
    for measure in MEASURES:
        print(f"\nsafety={measure!r} per case (plan s: median over seeds; set: median size; routes: "
              f"fewest-most over seeds; clearances and ratios: worst seed; taut / alt / nd / nd in: "
              f"seeds whose blocked path was the route's taut path / whose alternative was found / "
              f"non-dominated / non-dominated with its route in the set):\n")
        print(case_table([r for r in runs_all if r.measure == measure], args.markdown))
        if args.markdown:
            print()                    # a Markdown table runs on until a blank line
    print("\nSummary per map and measure (>=2 routes: cases whose set holds two routes or more on "
          "every seed; taut, alt, nd, nd in, viol: totals over the sets):\n")
    print(summary_table(runs_all, args.markdown))
    if args.markdown:
        print()
    print(f"{note}corr m / path m: the set's best corridor clearance (outside the endpoint zones, zone m "
          f"= min({ENDPOINT_ZONE:g}, dist/4)) / best eq. 3 clearance, on the exact reference world")
    print(f"{note}c.limit / p.limit: the corridor / plain bottleneck limits (largest c keeping start and "
          "goal connected in the free space eroded by c, with / without the endpoint zones)")
    print(f"{note}blocking: barrier (barrier_across, its first end moved to the nearest boundary "
          f"point) across the best compromise's route: on its taut path when route_seeds finds it "
          f"among the first {ROUTE_SEARCH + 1} routes (taut), else on the set's shortest path of it; "
          f"repeated across the path found while that keeps the route (<= {MAX_BARRIERS}); alt: "
          f"the shortest path avoiding the barriers, objectives with the run's own safety measure")
    for r in runs_all:
        for seed, k, reason in r.violations[:5]:
            print(f"# VIOLATION {_where(r)} safety={r.measure} seed {seed} path {k}: {reason}")
        for error in r.errors:
            print(f"# ERROR {_where(r)} safety={r.measure} {error}")
        for p in r.plans:
            ratio = _ratio(p[f"best_{r.measure}_clearance"], r.limits[r.measure])
            if ratio < CLEARANCE_TARGET:
                print(f"# CLEARANCE {_where(r)} safety={r.measure} seed {p['seed']}: best {r.measure} "
                      f"clearance {p[f'best_{r.measure}_clearance']:.3f} m, limit "
                      f"{r.limits[r.measure]:.3f} m ({ratio:.3f})")
            b = p["blocking"]
            if b["found"] and b["nondominated"] and not b["contained"]:
                length, safety, smooth = b["objectives"]
                print(f"# MISSING ROUTE {_where(r)} safety={r.measure} seed {p['seed']}: alternative "
                      f"(length {length:.3f} m, safety {safety:.3f} m, smoothness {smooth:.2f} deg, "
                      f"{len(b['barriers'])} barrier(s)) is non-dominated and its route is not in the set")
            elif not b["found"]:
                print(f"# NO ALTERNATIVE {_where(r)} safety={r.measure} seed {p['seed']}: {b['reason']}")
    results = targets(runs_all)
    print("\nTargets (quality: sets the exit status; comparison: reported only):\n")
    quality_ok = print_targets(results, args.markdown)
    print("\nFigures:\n")
    for line in figures(runs_all):
        print(f"{'-' if args.markdown else ' '} {line}")
    print(f"\n# wall time {wall:.1f} s; exit status {0 if quality_ok else 1} "
          f"(quality targets {'all pass' if quality_ok else 'FAIL'})")

    if args.json is not None:
        write_json(args.json, argv, {
            "settings": {"maps": maps, "seeds": seeds, "cases": n_cases, "quick": args.quick,
                         "measures": list(MEASURES), "robot_radius": ROBOT_RADIUS,
                         "endpoint_zone": ENDPOINT_ZONE, "population_size": base.population_size,
                         "generations": base.generations, "rel_tol": args.rel_tol,
                         "quad_segs": args.quad_segs, "case_seed": CASE_SEED,
                         "max_barriers": MAX_BARRIERS, "route_search": ROUTE_SEARCH},
            "reference_loop_s": {"before": loop_before, "after": loop_after},
            "cases": cases_json,
            "preprocessing": pre_all,
            "runs": [{"map": r.map, "case": r.case.index, "safety": r.measure,
                      "start": r.case.start, "goal": r.case.goal, "distance": r.case.distance,
                      "limits": r.limits, "plans": r.plans, "plan_s": r.plan_s,
                      "routes": list(r.routes), "corridor_ratio": r.ratio("corridor"),
                      "path_ratio": r.ratio("path"), "blocking": r.blocking(),
                      "violations": [list(v) for v in r.violations], "errors": r.errors,
                      "route_paths_s": r.route_paths_s, "flags": r.flags()} for r in runs_all],
            "targets": results,
            "figures": figures(runs_all),
            "quality_pass": quality_ok,
            "wall_s": wall,
        })
    return 0 if quality_ok else 1


if __name__ == "__main__":
    sys.exit(main())
