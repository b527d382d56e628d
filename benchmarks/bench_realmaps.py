"""Benchmark of planning on real ROS occupancy maps (issue 18): nav2's depot and TurtleBot3's
tb3_world (map_server YAML + PGM, ../shared/maps/nav2/, read in place, never copied).

Per map and robot radius (default 0.2 m and 0.0 m) it times the map preprocessing:
``load_map`` (YAML + image -> exact traced polygons -> World) and ``prepare_world`` (the
visibility graph, the boundary tiles and the safety grid, each part's time kept). Then, per
case (a start/goal pair, see below), on the prepared world:

* ``plan(world, start, goal, PlannerConfig(), rng=seed)`` with the paper's defaults
  (80 x 100) for seeds 0..S-1: median ``elapsed_s`` (plan), seed 0's ``elapsed_s`` (first:
  the case's first plan, which checks the visibility edges its endpoints and route searches
  need; the later seeds on the case find them checked), median ``seed_time_s``, the
  set's size, its shortest length over the exact shortest path (``shortest_path`` on a
  separately built ``grid_world`` of the same grid: no simplification, its own visibility
  graph, never the planner's world) and its best clearance (-min safety) over the
  bottleneck limit (the largest c for which start and goal stay connected in the free space
  eroded by c, ``clearance_bottleneck`` on that reference world, ``--rel-tol`` relative,
  ``--quad-segs`` segments per quarter arc); the length and clearance columns give the worst
  seed;
* a reference single-path planner in the same run: an 8-connected grid Dijkstra
  (``scipy.sparse.csgraph.dijkstra``, edges of 1 and sqrt(2) cells) on the raw grid whose
  obstacles are the occupied and unknown cells and the outside of the grid, inflated by the
  robot radius (a cell is blocked when its centre may be within the radius of an obstacle
  cell's square: EDT - sqrt(2)/2 cells < radius, conservative). The inflation is map
  preprocessing and not timed, as ``prepare_world`` is not in the plan time; graph
  construction + the search from the start cell are, median of ``--dijkstra-repeats``;
  ``plan/dijk`` = plan time over that;
* a budget run, ``PlannerConfig(max_planning_time=0.3)``, seed 0: its ``elapsed_s`` and set
  size, flagged when above 0.33 s or empty.

Every returned path (full and budget runs) is checked against the RAW grid, independently of
the planner's World: the union of the obstacle-cell squares (occupied and unknown cells,
``occupancy_to_polygons``, exact) must stay at least the robot radius away
(``shapely.distance >= radius - 1e-9``; radius 0: the path must not enter any obstacle cell's
interior, ``relate_pattern 'T********'``), and the path must stay inside the grid's extent
shrunk by the radius. Violations are counted per case.

Cases: per map, ``--cases`` (default 5) far-apart pairs from a fixed seed (CASE_SEED), the
same on every run and for every radius. Candidate endpoints are cell centres whose clearance
from the raw grid's obstacle cells and from the grid's edge is at least 0.35 m (EDT on the
raw grid minus half a cell diagonal: a lower bound on the distance to the nearest obstacle
square); CANDIDATES of them are drawn at random. A pair qualifies when both endpoints lie in
one connected region of the World loaded with robot radius 0.2 m AND in one 8-connected
component of the Dijkstra grid at 0.2 m (so the reference planner always finds a path), and
when its distance is at least FAR_FRACTION (60 %) of the largest distance of a qualifying
pair. The cases are drawn from the qualifying pairs in a seeded random order, skipping any
pair that shares an endpoint with a case already chosen.

Targets, printed under the tables with PASS/FAIL and the measured figure. Speed (reported,
not enforced: today's plans take seconds, so they are expected to FAIL; the benchmark's job
is to measure them): radius 0.2 median plan <= 0.5 s and none above 1 s; radius 0 median
<= 1 s and none above 2 s; depot median plan/dijk <= 2 (goal 1); load + prepare <= 1 s per
map and radius; the 0.3 s budget kept (<= 0.33 s) with a non-empty set on every case.
Quality (enforced): 0 violating paths; every run's min length <= 1.005 x the exact shortest;
every run's best clearance >= 0.95 x the bottleneck limit. Exit status: 0 when all quality
targets pass, 1 when one fails (or a plan raised), 2 for bad arguments or missing maps.

The default is 3 seeds per case (60 full plans, 20 budget runs): about 2.5 minutes on the
project's 2-core VM (2026-12-17), 40 % of it depot at radius 0; ``--seeds 1`` takes about
half as long. The reference world is a World of its own, so whatever the seeding learns per
map (visibility edges) is computed for it anew, not shared with the planner's. As a check on
the reference, a case is flagged ``ref?`` (a quality failure) when the exact shortest length
is below the straight start-goal distance or above a returned path's length. The
references are cached per (map, radius, case) within a run, and across runs in
``--reference-cache FILE`` (JSON, keyed by the map files' digest, radius, endpoints and
tolerances; the reference world is then not built for them).

    .venv/bin/python benchmarks/bench_realmaps.py [--maps depot tb3_world] [--radii 0.2 0.0]
        [--seeds 3] [--cases 5] [--rel-tol 1e-3] [--quad-segs 16] [--maps-dir ../shared/maps/nav2]
        [--reference-cache FILE] [--json OUT] [--markdown] [--quick]
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy
import shapely
import yaml
from PIL import Image
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))   # run as a script: make the benchmarks package importable
from benchmarks.bench_core import _positive, reference_loop_s  # noqa: E402
from moea_planner.core import (PlannerConfig, PlannerError, evaluate_path, plan,  # noqa: E402
                               prepare_world, shortest_path)
from moea_planner.core.occupancy import grid_world, occupancy_to_polygons  # noqa: E402
from moea_planner.core.seeding import clearance_bottleneck  # noqa: E402
from moea_planner.maps import load_map, occupancy_from_pixels  # noqa: E402

#: Default folder of the maps (not copied into the project).
DEFAULT_MAPS_DIR = REPO.parent / "shared" / "maps" / "nav2"
MAP_NAMES = ("depot", "tb3_world")
DEFAULT_RADII = (0.2, 0.0)
#: Seed of the case generation (the issue's number): same cases on every run.
CASE_SEED = 18
#: Candidate endpoints drawn per map.
CANDIDATES = 300
#: Smallest clearance of an endpoint from the raw grid's obstacle cells and edge, metres.
ENDPOINT_CLEARANCE = 0.35
#: Robot radius of the connectivity test of the cases, metres.
CASE_RADIUS = 0.2
#: A case's start-goal distance is at least this fraction of the largest qualifying one.
FAR_FRACTION = 0.6
#: OccupancyGrid value from which a cell is occupied (nav2 / grid_world).
OCCUPIED_THRESHOLD = 65
BUDGET_S = 0.3
BUDGET_LIMIT_S = 0.33
LENGTH_TARGET = 1.005
CLEARANCE_TARGET = 0.95
#: Slack of the raw-grid distance test, metres (Shapely's distances are exact to ~1e-15 m here).
TOLERANCE = 1e-9


# --------------------------------------------------------------------------- the raw grid
@dataclass(frozen=True, eq=False)
class RawGrid:
    """A map_server map as the grid itself, independent of the planner's World.

    Attributes:
        name: the map's name (its YAML file's stem).
        data: (H, W) int8 OccupancyGrid values, row 0 at the bottom (y = origin y).
        resolution: metres per cell.
        origin: (x0, y0), metres, the outer corner of cell (0, 0); yaw 0.
        digest: sha1 of the YAML and image bytes (keys the reference cache).
    """

    name: str
    data: np.ndarray
    resolution: float
    origin: tuple[float, float]
    digest: str = ""
    yaml_path: Path | None = None

    @property
    def obstacle(self) -> np.ndarray:
        """(H, W) bool: occupied (>= 65) or unknown (-1) cells, as the planner by default."""
        return (self.data >= OCCUPIED_THRESHOLD) | (self.data < 0)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the grid, metres."""
        h, w = self.data.shape
        x0, y0 = self.origin
        return x0, y0, x0 + w * self.resolution, y0 + h * self.resolution

    def centre(self, cells: np.ndarray) -> np.ndarray:
        """Cell centres of (N, 2) int (row, column) cells, (N, 2) float64 metres."""
        cells = np.asarray(cells, dtype=float).reshape(-1, 2)
        x0, y0 = self.origin
        return np.column_stack([x0 + (cells[:, 1] + 0.5) * self.resolution,
                                y0 + (cells[:, 0] + 0.5) * self.resolution])

    def cell(self, point) -> tuple[int, int]:
        """(row, column) of the cell holding a point (x, y) in metres."""
        x0, y0 = self.origin
        return (int(math.floor((point[1] - y0) / self.resolution)),
                int(math.floor((point[0] - x0) / self.resolution)))


def read_raw_grid(yaml_path: Path) -> RawGrid:
    """Read a map_server YAML + image into a :class:`RawGrid` (pixels -> values by
    ``maps.occupancy_from_pixels``, nav2 map_io's conversion; 8-bit grey, grey+alpha, RGB or
    RGBA images; yaw 0)."""
    yaml_bytes = yaml_path.read_bytes()
    doc = yaml.safe_load(yaml_bytes)
    image_path = Path(doc["image"])
    if not image_path.is_absolute():
        image_path = yaml_path.parent / image_path
    image_bytes = image_path.read_bytes()
    x0, y0, yaw = (float(v) for v in doc["origin"])
    if yaw != 0.0:
        raise ValueError(f"{yaml_path}: origin yaw {yaw} is not supported by this benchmark")
    with Image.open(image_path) as img:
        if img.mode not in ("L", "LA", "RGB", "RGBA"):
            img = img.convert("RGBA" if "A" in img.getbands() or "transparency" in img.info else "RGB")
        mode, pixels = img.mode, np.asarray(img)
    quanta = pixels.astype(np.float64) * 257.0           # 8-bit -> 16-bit quanta, as map_io
    if quanta.ndim == 2:
        quanta = quanta[..., None]
    channels, alpha = (quanta[..., :-1], quanta[..., -1]) if mode in ("LA", "RGBA") else (quanta, None)
    values = occupancy_from_pixels(channels, alpha, mode=doc.get("mode", "trinary"),
                                   negate=bool(doc["negate"]),
                                   occupied_thresh=float(doc["occupied_thresh"]),
                                   free_thresh=float(doc["free_thresh"]))
    digest = hashlib.sha1(yaml_bytes + image_bytes).hexdigest()
    return RawGrid(yaml_path.stem, np.flipud(values), float(doc["resolution"]), (x0, y0),
                   digest, yaml_path)


def _obstacle_edt(grid: RawGrid) -> np.ndarray:
    """(H, W) distance in cells from each cell centre to the nearest obstacle cell centre,
    the outside of the grid counting as obstacle cells (a ring of them around it)."""
    padded = np.pad(grid.obstacle, 1, constant_values=True)
    return ndimage.distance_transform_edt(~padded)[1:-1, 1:-1]


def clearance_lower_bound(grid: RawGrid) -> np.ndarray:
    """(H, W) float64 metres: a lower bound on each cell centre's distance to the nearest
    obstacle cell's square or the grid's edge (EDT to the nearest obstacle centre minus half
    a cell diagonal; 0 in obstacle cells)."""
    return np.maximum(_obstacle_edt(grid) - 0.5 * math.sqrt(2.0), 0.0) * grid.resolution


def inflated_obstacles(grid: RawGrid, radius: float) -> np.ndarray:
    """(H, W) bool: cells blocked for the grid Dijkstra: obstacle cells, and cells whose
    centre may be within ``radius`` of an obstacle cell's square or the grid's edge
    (conservative, from :func:`clearance_lower_bound`)."""
    return grid.obstacle | (clearance_lower_bound(grid) < radius)


# --------------------------------------------------------------------------- reference planner
def grid_dijkstra(blocked: np.ndarray, resolution: float, start_cell, goal_cell) -> float:
    """Length of the shortest 8-connected path between two cells' centres through unblocked
    cells (edges of 1 and sqrt(2) cells, metres), inf when there is none. Builds the graph
    and runs scipy's Dijkstra from the start cell; everything timed is in here."""
    free = ~blocked
    index = np.full(blocked.shape, -1, dtype=np.int64)
    n = int(free.sum())
    index[free] = np.arange(n)
    h, w = blocked.shape
    us, vs, ws = [], [], []
    for dr, dc, weight in ((0, 1, 1.0), (1, 0, 1.0), (1, 1, math.sqrt(2.0)), (1, -1, math.sqrt(2.0))):
        c0, c1 = max(0, -dc), w - max(0, dc)
        both = free[:h - dr, c0:c1] & free[dr:, c0 + dc:c1 + dc]
        us.append(index[:h - dr, c0:c1][both])
        vs.append(index[dr:, c0 + dc:c1 + dc][both])
        ws.append(np.full(us[-1].size, weight * resolution))
    graph = csr_matrix((np.concatenate(ws), (np.concatenate(us), np.concatenate(vs))), shape=(n, n))
    s, g = index[start_cell], index[goal_cell]
    if s < 0 or g < 0:
        return math.inf
    return float(dijkstra(graph, directed=False, indices=int(s))[g])


# --------------------------------------------------------------------------- independent check
class RawGridChecker:
    """Feasibility of paths on the raw grid, independent of the planner's World: the exact
    union of the obstacle-cell squares (``occupancy_to_polygons``) and the grid's extent."""

    def __init__(self, grid: RawGrid):
        self.polygons = np.array(occupancy_to_polygons(grid.obstacle, grid.resolution, grid.origin),
                                 dtype=object)
        self.tree = shapely.STRtree(self.polygons)
        self.extent = grid.extent

    def violation(self, path: np.ndarray, radius: float) -> str | None:
        """Why the polyline ``path`` (N, 2) metres is infeasible for a robot of ``radius``
        metres on the raw grid, or None when it is feasible."""
        path = np.asarray(path, dtype=float).reshape(-1, 2)
        geom = shapely.linestrings(path) if len(path) > 1 else shapely.points(path[0])
        xmin, ymin, xmax, ymax = self.extent
        slack = radius - TOLERANCE
        inside = shapely.box(xmin + slack, ymin + slack, xmax - slack, ymax - slack)
        if not shapely.covers(inside, geom):
            return f"leaves the grid's extent shrunk by {radius:g} m"
        if radius > 0:
            near = self.tree.query(geom, predicate="dwithin", distance=radius)
            if near.size:
                d = float(shapely.distance(geom, self.polygons[near]).min())
                if d < radius - TOLERANCE:
                    return f"comes within {d:.6f} m of an obstacle cell (radius {radius:g} m)"
        else:
            near = self.tree.query(geom)
            if near.size and shapely.relate_pattern(geom, self.polygons[near], "T********").any():
                return "enters the interior of an obstacle cell"
        return None


# --------------------------------------------------------------------------- cases
@dataclass(frozen=True)
class Case:
    """One start/goal pair: (2,) float64 metres each (cell centres)."""

    index: int
    start: np.ndarray
    goal: np.ndarray

    @property
    def distance(self) -> float:
        return float(np.hypot(*(self.goal - self.start)))


def _regions(world, points: np.ndarray) -> np.ndarray:
    """(N,) the connected region (``world.regions``) holding each point, -1 outside."""
    components = np.array(world.components, dtype=object)
    point_index, component_index = shapely.STRtree(components).query(
        shapely.points(points), predicate="intersects")
    out = np.full(len(points), -1, dtype=np.int64)
    # A point on a pinch hits two components of one region: any hit will do.
    out[point_index] = world.regions[component_index]
    return out


def make_cases(grid: RawGrid, world, n: int, seed: int = CASE_SEED) -> list[Case]:
    """``n`` reproducible far-apart start/goal pairs (the rule is in the module docstring).

    ``world``: the map loaded with robot radius :data:`CASE_RADIUS` (its connected regions).
    Raises ValueError when fewer than ``n`` pairs qualify.
    """
    rng = np.random.default_rng(seed)
    clearance = clearance_lower_bound(grid)
    rows, cols = np.nonzero(clearance >= ENDPOINT_CLEARANCE)
    if rows.size < 2:
        raise ValueError(f"{grid.name}: fewer than 2 cells with clearance >= {ENDPOINT_CLEARANCE} m")
    pick = rng.choice(rows.size, size=min(CANDIDATES, rows.size), replace=False)
    cells = np.column_stack([rows[pick], cols[pick]])
    points = grid.centre(cells)
    region = _regions(world, points)
    labels, _ = ndimage.label(~inflated_obstacles(grid, CASE_RADIUS), structure=np.ones((3, 3)))
    component = labels[cells[:, 0], cells[:, 1]]
    i, j = np.triu_indices(len(points), k=1)
    ok = (region[i] >= 0) & (region[i] == region[j]) & (component[i] > 0) & (component[i] == component[j])
    i, j = i[ok], j[ok]
    if i.size == 0:
        raise ValueError(f"{grid.name}: no two candidate endpoints are connected")
    distance = np.hypot(*(points[j] - points[i]).T)
    far = distance >= FAR_FRACTION * distance.max()
    i, j = i[far], j[far]
    cases: list[Case] = []
    used: set[int] = set()
    for k in rng.permutation(i.size):
        a, b = int(i[k]), int(j[k])
        if a in used or b in used:
            continue
        used.update((a, b))
        cases.append(Case(len(cases), points[a], points[b]))
        if len(cases) == n:
            return cases
    raise ValueError(f"{grid.name}: only {len(cases)} far-apart pairs without a shared endpoint, "
                     f"{n} wanted")


# --------------------------------------------------------------------------- references
def reference_world(grid: RawGrid, radius: float, *, simplify: bool = False):
    """A World of the raw grid built anew by ``grid_world`` (its own caches, never the
    planner's world): obstacles = the occupied and unknown cells, inflated exactly by
    ``radius`` metres (``simplify`` False; True would let them grow by a quarter cell)."""
    return grid_world(grid.data, grid.resolution, grid.origin,
                      occupied_threshold=OCCUPIED_THRESHOLD, unknown_is_obstacle=True,
                      robot_radius=radius, simplify=simplify)


class References:
    """Exact shortest length and bottleneck clearance per (map, radius, case), computed on a
    World built here with ``grid_world`` from the raw grid (no simplification, its own caches,
    never the planner's world), cached in memory and optionally in a JSON file."""

    def __init__(self, rel_tol: float, quad_segs: int, cache_file: Path | None = None):
        self.rel_tol, self.quad_segs, self.cache_file = rel_tol, quad_segs, cache_file
        self.worlds: dict = {}
        self.values: dict = {}
        if cache_file is not None and cache_file.is_file():
            self.values = json.loads(cache_file.read_text())

    def _world(self, grid: RawGrid, radius: float):
        key = (grid.digest, radius)
        if key not in self.worlds:
            self.worlds[key] = reference_world(grid, radius)
        return self.worlds[key]

    def get(self, grid: RawGrid, radius: float, case: Case) -> dict:
        """{"shortest": m, "shortest_clearance": m, "shortest_vertices": n, "bottleneck": m,
        "seconds": {"shortest": s, "bottleneck": s}} for one case."""
        key = (f"{grid.name}:{grid.digest}:r={radius!r}:{case.start.tolist()}->{case.goal.tolist()}"
               f":rel_tol={self.rel_tol!r}:quad_segs={self.quad_segs}")
        if key not in self.values:
            world = self._world(grid, radius)
            t0 = time.perf_counter()
            path = shortest_path(world, case.start, case.goal)
            t1 = time.perf_counter()
            limit = clearance_bottleneck(world, case.start, case.goal, rel_tol=self.rel_tol,
                                         quad_segs=self.quad_segs)[0]
            t2 = time.perf_counter()
            length, safety, _ = evaluate_path(world, path)
            self.values[key] = {"shortest": float(length), "shortest_clearance": float(-safety),
                                "shortest_vertices": len(path), "bottleneck": float(limit),
                                "seconds": {"shortest": t1 - t0, "bottleneck": t2 - t1}}
            if self.cache_file is not None:
                self.cache_file.write_text(json.dumps(self.values, indent=1))
        return self.values[key]


# --------------------------------------------------------------------------- runs
@dataclass
class CaseRun:
    """Everything measured for one (map, radius, case)."""

    map: str
    radius: float
    case: Case
    reference: dict
    plans: list = field(default_factory=list)       # per seed: dict of figures
    budget: dict = field(default_factory=dict)
    dijkstra_s: float = math.nan
    dijkstra_length: float = math.nan
    violations: list = field(default_factory=list)  # (run label, path index, reason)
    errors: list = field(default_factory=list)

    @property
    def plan_s(self) -> float:
        return statistics.median(p["elapsed_s"] for p in self.plans) if self.plans else math.nan

    @property
    def first_s(self) -> float:
        """Seed 0's plan time: the case's first plan (see the module docstring)."""
        return self.plans[0]["elapsed_s"] if self.plans and self.plans[0]["seed"] == 0 else math.nan

    @property
    def seed_s(self) -> float:
        return statistics.median(p["seed_time_s"] for p in self.plans) if self.plans else math.nan

    @property
    def ratio(self) -> float:
        return self.plan_s / self.dijkstra_s if self.dijkstra_s > 0 else math.nan

    @property
    def length_ratio(self) -> float:
        """Worst seed's min length over the exact shortest."""
        return max((p["min_length"] / self.reference["shortest"] for p in self.plans), default=math.inf)

    @property
    def clearance_ratio(self) -> float:
        """Worst seed's best clearance over the bottleneck limit (1 when the limit is 0)."""
        limit = self.reference["bottleneck"]
        if limit <= 0:
            return 1.0 if self.plans else 0.0
        return min((p["best_clearance"] / limit for p in self.plans), default=0.0)

    @property
    def reference_ok(self) -> bool:
        """Whether straight distance <= exact shortest <= every returned path's length."""
        exact = self.reference["shortest"]
        shortest_run = min((p["min_length"] for p in self.plans + [self.budget] if p), default=math.inf)
        return self.case.distance * (1 - 1e-9) <= exact <= shortest_run * (1 + 1e-9)

    @property
    def budget_ok(self) -> bool:
        return bool(self.budget) and self.budget["elapsed_s"] <= BUDGET_LIMIT_S and self.budget["size"] > 0

    def flags(self) -> list[str]:
        out = []
        if self.errors:
            out.append("error")
        if not self.reference_ok:
            out.append("ref?")
        if self.violations:
            out.append("violation")
        if self.length_ratio > LENGTH_TARGET:
            out.append("length")
        if self.clearance_ratio < CLEARANCE_TARGET:
            out.append("clearance")
        if self.budget and self.budget["elapsed_s"] > BUDGET_LIMIT_S:
            out.append("budget>0.33s")
        if self.budget and self.budget["size"] == 0:
            out.append("budget-empty")
        return out


def _run_plan(world, case: Case, config: PlannerConfig, seed: int, checker: RawGridChecker,
              radius: float, label: str, run: CaseRun) -> dict | None:
    """One plan; its figures, with every path checked on the raw grid."""
    try:
        result = plan(world, case.start, case.goal, config, rng=seed)
    except PlannerError as exc:
        run.errors.append(f"{label}: {type(exc).__name__}: {exc}")
        return None
    for k, path in enumerate(result.paths):
        reason = checker.violation(path, radius)
        if reason is not None:
            run.violations.append((label, k, reason))
    objectives = np.asarray(result.objectives).reshape(-1, 3)
    return {"seed": seed, "elapsed_s": result.elapsed_s, "seed_time_s": result.seed_time_s,
            "generations": result.generations, "stop_reason": result.stop_reason,
            "size": len(result),
            "min_length": float(objectives[:, 0].min()) if len(result) else math.inf,
            "best_clearance": float(-objectives[:, 1].min()) if len(result) else 0.0}


def run_map_radius(grid: RawGrid, radius: float, cases: list[Case], config: PlannerConfig,
                   seeds: int, refs: References, checker: RawGridChecker,
                   dijkstra_repeats: int) -> tuple[dict, list[CaseRun]]:
    """Preprocess one map at one radius, then run every case on it."""
    t0 = time.perf_counter()
    spec = load_map(grid.yaml_path, robot_radius=radius)
    load_s = time.perf_counter() - t0
    prep = prepare_world(spec.world, config)
    pre = {"map": grid.name, "radius": radius, "load_s": load_s, "prepare_s": prep.total_s,
           "parts_s": dict(prep.seconds), "total_s": load_s + prep.total_s}
    blocked = inflated_obstacles(grid, radius)
    runs = []
    for case in cases:
        run = CaseRun(grid.name, radius, case, refs.get(grid, radius, case))
        for seed in range(seeds):
            figures = _run_plan(spec.world, case, config, seed, checker, radius, f"seed {seed}", run)
            if figures is not None:
                run.plans.append(figures)
        budget = _run_plan(spec.world, case, PlannerConfig(max_planning_time=BUDGET_S), 0,
                           checker, radius, "budget", run)
        run.budget = budget or {}
        times = []
        s_cell, g_cell = grid.cell(case.start), grid.cell(case.goal)
        for _ in range(dijkstra_repeats):
            t0 = time.perf_counter()
            run.dijkstra_length = grid_dijkstra(blocked, grid.resolution, s_cell, g_cell)
            times.append(time.perf_counter() - t0)
        run.dijkstra_s = statistics.median(times)
        runs.append(run)
        print(f"# {grid.name} r={radius:g} case {case.index}: plan {run.plan_s:.3f} s, "
              f"budget {run.budget.get('elapsed_s', math.nan):.3f} s, "
              f"{len(run.violations)} violation(s)", file=sys.stderr, flush=True)
    return pre, runs


# --------------------------------------------------------------------------- report
def _table(headers: list[str], rows: list[list[str]], markdown: bool) -> str:
    """A right-aligned text table (first column left-aligned), or a Markdown table."""
    if markdown:
        lines = ["| " + " | ".join(headers) + " |",
                 "|" + "|".join(["---"] + ["---:"] * (len(headers) - 1)) + "|"]
        lines += ["| " + " | ".join(row) + " |" for row in rows]
        return "\n".join(lines)
    widths = [max(len(h), *(len(r[k]) for r in rows)) if rows else len(h) for k, h in enumerate(headers)]

    def line(cells):
        return "  ".join(c.ljust(widths[0]) if k == 0 else c.rjust(widths[k]) for k, c in enumerate(cells))
    rule = "-" * len(line(headers))
    return "\n".join([line(headers), rule] + [line(r) for r in rows] + [rule])


def _f(value: float, digits: int) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def preprocessing_table(pre: list[dict], markdown: bool) -> str:
    parts = list(dict.fromkeys(k for p in pre for k in p["parts_s"]))
    headers = ["map", "radius m", "load s", "prepare s", *(f"{p} s" for p in parts), "total s"]
    rows = [[p["map"], f"{p['radius']:g}", _f(p["load_s"], 3), _f(p["prepare_s"], 3),
             *(_f(p["parts_s"].get(k, math.nan), 3) for k in parts), _f(p["total_s"], 3)] for p in pre]
    return _table(headers, rows, markdown)


def case_table(runs: list[CaseRun], markdown: bool) -> str:
    headers = ["map", "r m", "case", "dist m", "plan s", "first s", "seed s", "dijk ms", "plan/dijk", "set",
               "len/exact", "clear m", "limit m", "clear/limit", "budget s", "b.set", "viol", "flags"]
    rows = []
    for r in runs:
        size = statistics.median(p["size"] for p in r.plans) if r.plans else 0
        clear = min((p["best_clearance"] for p in r.plans), default=math.nan)
        rows.append([r.map, f"{r.radius:g}", str(r.case.index), _f(r.case.distance, 2),
                     _f(r.plan_s, 3), _f(r.first_s, 3), _f(r.seed_s, 3), _f(1e3 * r.dijkstra_s, 1), _f(r.ratio, 1),
                     f"{size:g}", _f(r.length_ratio, 5), _f(clear, 3),
                     _f(r.reference["bottleneck"], 3), _f(r.clearance_ratio, 4),
                     _f(r.budget.get("elapsed_s", math.nan), 3), str(r.budget.get("size", 0)),
                     str(len(r.violations)), ",".join(r.flags()) or "-"])
    return _table(headers, rows, markdown)


def targets(pre: list[dict], runs: list[CaseRun]) -> list[dict]:
    """The issue's targets: name, kind (speed = reported, quality = enforced), pass, figure."""
    out = []

    def add(name, kind, ok, figure):
        out.append({"target": name, "kind": kind, "pass": bool(ok), "measured": figure})

    for radius, med_max, any_max in ((0.2, 0.5, 1.0), (0.0, 1.0, 2.0)):
        times = [r.plan_s for r in runs if r.radius == radius and r.plans]
        if times:
            med, worst = statistics.median(times), max(times)
            add(f"radius {radius:g}: median plan <= {med_max:g} s, none above {any_max:g} s", "speed",
                med <= med_max and worst <= any_max, f"median {med:.3f} s, max {worst:.3f} s")
    ratios = [r.ratio for r in runs if r.map == "depot" and math.isfinite(r.ratio)]
    if ratios:
        med = statistics.median(ratios)
        add("depot: median plan/Dijkstra <= 2 (goal 1)", "speed", med <= 2.0,
            f"median {med:.1f} (range {min(ratios):.1f}-{max(ratios):.1f})")
    if pre:
        worst = max(pre, key=lambda p: p["total_s"])
        add("preprocessing (load + prepare) <= 1 s per map and radius", "speed",
            worst["total_s"] <= 1.0, f"max {worst['total_s']:.3f} s ({worst['map']}, r={worst['radius']:g})")
    if runs:
        slow = [r for r in runs if r.budget and r.budget["elapsed_s"] > BUDGET_LIMIT_S]
        empty = [r for r in runs if not r.budget or r.budget["size"] == 0]
        worst = max((r.budget.get("elapsed_s", math.inf) for r in runs), default=math.nan)
        add(f"budget {BUDGET_S:g} s -> <= {BUDGET_LIMIT_S:g} s with a non-empty set on every case",
            "speed", not slow and not empty,
            f"max {worst:.3f} s; {len(slow)} case(s) over, {len(empty)} empty")
        paths = sum(p["size"] for r in runs for p in r.plans + ([r.budget] if r.budget else []))
        bad = sum(len(r.violations) for r in runs)
        add("0 paths violating the raw grid", "quality", bad == 0,
            f"{bad} of {paths} paths violate")
        odd = [f"{r.map} r={r.radius:g} case {r.case.index}" for r in runs if not r.reference_ok]
        add("exact-shortest reference consistent (straight <= exact <= every set's min)", "quality",
            not odd, f"{len(odd)} inconsistent" + (f": {', '.join(odd)}" if odd else ""))
        errors = sum(len(r.errors) for r in runs)
        if errors:
            add("every plan returns", "quality", False, f"{errors} plan(s) raised")
        worst = max(r.length_ratio for r in runs)
        add(f"min length <= {LENGTH_TARGET:g} x exact shortest", "quality",
            worst <= LENGTH_TARGET, f"worst {worst:.5f}")
        worst = min(r.clearance_ratio for r in runs)
        add(f"best clearance >= {CLEARANCE_TARGET:g} x bottleneck limit", "quality",
            worst >= CLEARANCE_TARGET, f"worst {worst:.4f}")
    return out


def _code_version() -> str:
    """The project's git commit and whether the work tree differs from it (the core changes
    often; a figure is only meaningful with the code it was measured on)."""
    import subprocess

    try:
        head = subprocess.run(["git", "-C", str(REPO), "log", "-1", "--format=%h %cs"],
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no",
                                "--", "moea_planner"], capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown (git not available)"
    if not head:
        return "unknown (not a git checkout)"
    changed = len(dirty.splitlines())
    return f"git {head}" + (f" + uncommitted changes to {changed} file(s) of moea_planner/" if changed else "")


def machine() -> dict:
    """The machine and library versions a figure was measured with."""
    return {"node": platform.node(), "machine": platform.machine(), "cores": os.cpu_count(),
            "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "shapely": shapely.__version__,
            "geos": shapely.geos_version_string}


def machine_line() -> str:
    m = machine()
    return (f"# machine: {m['node']} {m['machine']}, {m['cores']} cores, Python {m['python']}, "
            f"numpy {m['numpy']}, scipy {m['scipy']}, shapely {m['shapely']} (GEOS {m['geos']})")


def print_header(config: str) -> float:
    """Print the machine, ``config`` (the run's settings), the code version and the machine's
    speed; return that speed (the reference loop's seconds) for the end-of-run comparison."""
    print(machine_line())
    print(f"# config: {config}")
    print(f"# code: {_code_version()}")
    loop_s = reference_loop_s()
    print(f"# machine speed: reference loop {loop_s:.3f} s before the runs", flush=True)
    return loop_s


def missing_maps(maps_dir: Path, maps: list[str]) -> str | None:
    """The error message when ``maps_dir`` or one of the maps' YAML files is absent, else None."""
    if not maps_dir.is_dir():
        return (f"error: maps folder {maps_dir} not found (it holds nav2's depot.yaml and "
                f"tb3_world.yaml; see --maps-dir)")
    missing = [str(maps_dir / f"{m}.yaml") for m in maps if not (maps_dir / f"{m}.yaml").is_file()]
    return f"error: map file(s) not found: {', '.join(missing)}" if missing else None


def map_cases(maps_dir: Path, name: str, n_cases: int) -> tuple[RawGrid, list[Case], list[dict]]:
    """A map's raw grid, its ``n_cases`` cases and their JSON form. Raises ValueError when the
    map has too few suitable start/goal pairs."""
    grid = read_raw_grid(maps_dir / f"{name}.yaml")
    cases = make_cases(grid, load_map(grid.yaml_path, robot_radius=CASE_RADIUS).world, n_cases)
    return grid, cases, [{"start": c.start, "goal": c.goal, "distance": c.distance} for c in cases]


def print_targets(results: list[dict], markdown: bool) -> bool:
    """Print the targets (PASS/FAIL, kind, what was measured); return whether every quality
    target passes (the exit status)."""
    for t in results:
        print(f"{'-' if markdown else ' '} {'PASS' if t['pass'] else 'FAIL'}  [{t['kind']}] "
              f"{t['target']}: {t['measured']}")
    return all(t["pass"] for t in results if t["kind"] == "quality")


def write_json(path: Path, argv, figures: dict) -> None:
    """Write ``figures`` to ``path`` as JSON after the command, the machine and the code
    version (non-finite floats as null)."""
    doc = {"command": " ".join([Path(sys.argv[0]).name] + (sys.argv[1:] if argv is None else list(argv))),
           "machine": machine(), "code": _code_version(), **figures}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(doc), indent=1) + "\n")
    print(f"# wrote {path}")


def _jsonable(value):
    """Replace non-finite floats (JSON has none) by None, numpy scalars by Python ones."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def map_arguments(description: str, seeds_help: str) -> argparse.ArgumentParser:
    """A parser with the options the real-map benchmarks share: the maps, seeds, cases, the
    bottleneck references' accuracy, JSON and Markdown output."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--maps-dir", type=Path, default=DEFAULT_MAPS_DIR,
                        help="folder of depot.yaml / tb3_world.yaml (default: %(default)s)")
    parser.add_argument("--maps", nargs="+", default=None, metavar="NAME",
                        help=f"maps (YAML stems) in --maps-dir (default: {' '.join(MAP_NAMES)})")
    parser.add_argument("--seeds", type=_positive, default=3, help=seeds_help)
    parser.add_argument("--cases", type=_positive, default=5, help="cases per map (default: %(default)s)")
    parser.add_argument("--rel-tol", type=float, default=1e-3,
                        help="relative tolerance of the bottleneck bisections (default: %(default)s)")
    parser.add_argument("--quad-segs", type=_positive, default=16,
                        help="segments per quarter arc of the bottleneck's erosions (default: %(default)s)")
    parser.add_argument("--json", type=Path, default=None, metavar="OUT", help="write all figures as JSON")
    parser.add_argument("--markdown", action="store_true", help="print the tables as Markdown")
    return parser


# --------------------------------------------------------------------------- main
def main(argv=None) -> int:
    parser = map_arguments(__doc__.split("\n\n")[0],
                           "plans per case, seeds 0..S-1 (default: %(default)s, ~3 min in all; "
                           "1: ~1.5 min)")
    parser.add_argument("--radii", nargs="+", type=float, default=None, metavar="M",
                        help=f"robot radii, metres (default: {' '.join(map(str, DEFAULT_RADII))})")
    parser.add_argument("--dijkstra-repeats", type=_positive, default=5,
                        help="timed repeats of the grid Dijkstra (default: %(default)s)")
    parser.add_argument("--reference-cache", type=Path, default=None, metavar="FILE",
                        help="JSON file caching the exact-shortest and bottleneck references across runs")
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: tb3_world (or the first --maps), r=0.2 (or the first --radii), "
                             "1 case, 1 seed, 5 generations")
    args = parser.parse_args(argv)
    if args.radii is not None and any(not (math.isfinite(r) and r >= 0) for r in args.radii):
        parser.error(f"--radii must be finite and >= 0, got {args.radii}")
    if not 0 < args.rel_tol < 1:
        parser.error(f"--rel-tol must be in (0, 1), got {args.rel_tol}")
    config = PlannerConfig()
    maps = args.maps or list(MAP_NAMES)
    radii = args.radii or list(DEFAULT_RADII)
    seeds, n_cases = args.seeds, args.cases
    if args.quick:
        maps = [args.maps[0]] if args.maps else ["tb3_world"]
        radii = [args.radii[0]] if args.radii else [CASE_RADIUS]
        seeds, n_cases = 1, 1
        config = PlannerConfig(generations=5)
    error = missing_maps(args.maps_dir, maps)
    if error:
        print(error, file=sys.stderr)
        return 2

    wall0 = time.perf_counter()
    loop_before = print_header(
        f"population {config.population_size} x generations {config.generations}; "
        f"seeds 0..{seeds - 1}; maps {', '.join(maps)}; radii {', '.join(f'{r:g}' for r in radii)} m; "
        f"{n_cases} case(s) per map (case seed {CASE_SEED}); budget runs "
        f"max_planning_time={BUDGET_S:g} s; bottleneck rel_tol {args.rel_tol:g}, "
        f"quad_segs {args.quad_segs}" + ("; QUICK" if args.quick else ""))

    refs = References(args.rel_tol, args.quad_segs, args.reference_cache)
    pre_all, runs_all, cases_json = [], [], {}
    for name in maps:
        try:
            grid, cases, cases_json[name] = map_cases(args.maps_dir, name, n_cases)
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        checker = RawGridChecker(grid)
        for radius in radii:
            pre, runs = run_map_radius(grid, radius, cases, config, seeds, refs, checker,
                                       args.dijkstra_repeats)
            pre_all.append(pre)
            runs_all.extend(runs)
    loop_after = reference_loop_s()
    wall = time.perf_counter() - wall0

    print(f"# machine speed: reference loop {loop_before:.3f} / {loop_after:.3f} s before / after "
          "the runs (10^7 CPython integer additions, best of 3; lower is faster)")
    print("\nPreprocessing per map and radius (load_map, then prepare_world by part):\n")
    print(preprocessing_table(pre_all, args.markdown))
    print("\nPer case (plan/seed: median over seeds of elapsed_s / seed_time_s; len/exact, clear m, "
          "clear/limit: worst seed):\n")
    print(case_table(runs_all, args.markdown))
    if args.markdown:
        print()                        # a Markdown table runs on until a blank line
    note = "" if args.markdown else "# "
    print(f"{note}first s: seed 0's plan, the case's first (later seeds find the visibility edges its "
          "endpoints need already checked)")
    print(f"{note}dist: start-goal distance; dijk: 8-connected grid Dijkstra on the inflated raw grid "
          f"(graph + search, median of {args.dijkstra_repeats}); set: median Pareto-set size")
    print(f"{note}limit: bottleneck clearance (largest c keeping start and goal connected in the free "
          "space eroded by c); budget s / b.set: max_planning_time=0.3 run, seed 0")
    print(f"{note}viol: returned paths (all seeds + budget run) violating the raw grid (closer than the "
          f"radius to an obstacle cell, or outside the extent shrunk by it)")
    for r in runs_all:
        for label, k, reason in r.violations[:5]:
            print(f"# VIOLATION {r.map} r={r.radius:g} case {r.case.index} {label} path {k}: {reason}")
        for error in r.errors:
            print(f"# ERROR {r.map} r={r.radius:g} case {r.case.index} {error}")
        ref = r.reference
        for p in r.plans:
            if p["min_length"] > LENGTH_TARGET * ref["shortest"]:
                print(f"# LENGTH {r.map} r={r.radius:g} case {r.case.index} seed {p['seed']}: min length "
                      f"{p['min_length']:.3f} m, exact shortest {ref['shortest']:.3f} m (its clearance "
                      f"{ref.get('shortest_clearance', math.nan):.3f} m)")
            if ref["bottleneck"] > 0 and p["best_clearance"] < CLEARANCE_TARGET * ref["bottleneck"]:
                print(f"# CLEARANCE {r.map} r={r.radius:g} case {r.case.index} seed {p['seed']}: best "
                      f"clearance {p['best_clearance']:.3f} m, bottleneck limit {ref['bottleneck']:.3f} m")
    results = targets(pre_all, runs_all)
    print("\nTargets (speed: reported only; quality: sets the exit status):\n")
    quality_ok = print_targets(results, args.markdown)
    print(f"\n# wall time {wall:.1f} s; exit status {0 if quality_ok else 1} "
          f"(quality targets {'all pass' if quality_ok else 'FAIL'})")

    if args.json is not None:
        write_json(args.json, argv, {
            "settings": {"maps": maps, "radii": radii, "seeds": seeds, "cases": n_cases,
                         "quick": args.quick, "population_size": config.population_size,
                         "generations": config.generations, "budget_s": BUDGET_S,
                         "rel_tol": args.rel_tol, "quad_segs": args.quad_segs,
                         "case_seed": CASE_SEED, "candidates": CANDIDATES,
                         "endpoint_clearance_m": ENDPOINT_CLEARANCE, "far_fraction": FAR_FRACTION,
                         "dijkstra_repeats": args.dijkstra_repeats},
            "reference_loop_s": {"before": loop_before, "after": loop_after},
            "cases": cases_json,
            "preprocessing": pre_all,
            "runs": [{"map": r.map, "radius": r.radius, "case": r.case.index,
                      "start": r.case.start, "goal": r.case.goal, "distance": r.case.distance,
                      "reference": r.reference, "plans": r.plans, "budget": r.budget,
                      "plan_s": r.plan_s, "first_plan_s": r.first_s, "seed_time_s": r.seed_s,
                      "dijkstra_s": r.dijkstra_s, "dijkstra_length": r.dijkstra_length,
                      "plan_over_dijkstra": r.ratio, "length_ratio": r.length_ratio,
                      "clearance_ratio": r.clearance_ratio,
                      "violations": [list(v) for v in r.violations], "errors": r.errors,
                      "flags": r.flags()} for r in runs_all],
            "targets": results,
            "quality_pass": quality_ok,
            "wall_s": wall,
        })
    return 0 if quality_ok else 1


if __name__ == "__main__":
    sys.exit(main())
