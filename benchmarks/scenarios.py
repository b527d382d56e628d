"""Benchmark scenarios: the paper's B, C, E on the potholes map, the bundled maps, random worlds.

* ``potholes-B``, ``potholes-C``, ``potholes-E``: ``potholes.txt`` (CTU IMR map collection,
  read from the shared maps folder, never copied into the project) with the start/goal of
  paper Table 1 and the ideal/nadir points of paper Table 4 (see the maps README).
* ``scenario_e``, ``narrow_passage``: the project's bundled maps
  (``moea_planner/data/*.yaml``) with the start/goal stored in the file; they have no
  published reference points, so ``ideal``/``nadir`` are None and the evaluation derives
  them by the §5 rule (``metrics.paper_reference_points``) from the union of all
  algorithms' final sets.
* ``depot-0`` ... ``depot-4``, ``tb3_world-0`` ... ``tb3_world-4``: the real-map cases of
  ``bench_realmaps.py`` (nav2's maps, read from the shared maps folder's ``nav2/``; its five
  cases per map, robot radius 0.2 m; ``depot-3-r0``: the same case with robot radius 0);
  no reference points. Not in ``SCENARIO_NAMES`` (the
  paper's evaluation): for ``compare_core.py`` and ``profile_core.py``.
* :func:`random_obstacle_world`: seeded random convex obstacles in a fixed square, for the
  scaling study; ``random-N`` (``random-1000``) is the world of ``paper_eval``'s scaling run
  with N obstacles (:func:`scaling_generators`), for ``compare_core.py`` and
  ``profile_core.py``.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from moea_planner.core.errors import NoValidPathError
from moea_planner.core.world import World

#: Environment variable naming the folder that holds potholes.txt.
MAPS_ENV = "MOEA_PLANNER_SHARED_MAPS"

#: Paper Table 1 start/goal and Table 4 ideal/nadir (length, safety, smoothness).
POTHOLES = {
    "B": ((400.0, 100.0), (1450.0, 1450.0), (1710.3, -40.8, 0.0), (4385.2, 0.0, 37.96)),
    "C": ((253.6, 403.5), (1895.3, 1206.9), (1827.7, -15.3, 0.0), (3277.3, 0.0, 35.3)),
    "E": ((120.0, 120.0), (1800.0, 1800.0), (2375.9, -52.25, 0.0), (4962.2, 0.0, 61.85)),
}

#: Bundled maps (file names in moea_planner/data/).
BUNDLED = {"scenario_e": "scenario_e.yaml", "narrow_passage": "narrow_passage.yaml"}

#: nav2 maps whose bench_realmaps cases are scenarios (``depot-3``: its case 3).
NAV2_MAPS = ("depot", "tb3_world")

#: Suffix of a nav2 case planned with robot radius 0 (``depot-3-r0``).
_RADIUS_0_SUFFIX = "-r0"

#: Cases per nav2 map (bench_realmaps' default, so that case k is the same as there).
NAV2_CASES = 5

#: ``paper_eval``'s base seed (``RunSettings.seed``): the ``random-N`` scenarios are its
#: scaling worlds.
PAPER_EVAL_SEED = 2018

#: Every scenario name, in report order.
SCENARIO_NAMES = tuple(f"potholes-{k}" for k in POTHOLES) + tuple(BUNDLED)


@dataclass(frozen=True)
class Scenario:
    """One planning query of the evaluation.

    Attributes:
        name: identifier (``potholes-B``, ``scenario_e``, ...).
        world: the workspace.
        start, goal: (2,) float64, map units.
        ideal, nadir: (3,) reference points for the hypervolume, or None when they are derived
            from the results (the §5 rule).
        source: the map file read (``random-N``: the generator call).
    """

    name: str
    world: World
    start: np.ndarray
    goal: np.ndarray
    ideal: np.ndarray | None
    nadir: np.ndarray | None
    source: str


def default_maps_dir() -> Path:
    """The shared maps folder: $MOEA_PLANNER_SHARED_MAPS, else ../shared/maps beside the repo."""
    env = os.environ.get(MAPS_ENV)
    if env:
        return Path(env)
    return Path(__file__).resolve().parent.parent.parent / "shared" / "maps"


def bundled_data_dir() -> Path:
    """moea_planner's package data folder."""
    import moea_planner

    return Path(moea_planner.__file__).resolve().parent / "data"


def load_scenario(name: str, maps_dir: str | os.PathLike | None = None) -> Scenario:
    """Build the scenario ``name`` (one of ``SCENARIO_NAMES``).

    Raises:
        ValueError: unknown name, a missing map file (naming the path and how to set it), or a
            bundled map without a start/goal.
    """
    from moea_planner.maps import load_map

    if name.startswith("potholes-") and name[len("potholes-"):] in POTHOLES:
        key = name[len("potholes-"):]
        folder = Path(maps_dir) if maps_dir is not None else default_maps_dir()
        path = folder / "potholes.txt"
        if not path.is_file():
            raise ValueError(f"potholes map not found at {path}: pass --maps-dir or set "
                             f"{MAPS_ENV} to the folder holding potholes.txt")
        start, goal, ideal, nadir = POTHOLES[key]
        world = load_map(path).world
        return Scenario(name, world, np.array(start), np.array(goal), np.array(ideal),
                        np.array(nadir), str(path))
    if name in BUNDLED:
        path = bundled_data_dir() / BUNDLED[name]
        if not path.is_file():
            raise ValueError(f"bundled map {path} is missing")
        spec = load_map(path)
        if spec.start is None or spec.goal is None:
            raise ValueError(f"bundled map {path} has no start/goal")
        return Scenario(name, spec.world, np.asarray(spec.start, float),
                        np.asarray(spec.goal, float), None, None, str(path))
    exact = name.endswith(_RADIUS_0_SUFFIX)
    map_name, _, case = name.removesuffix(_RADIUS_0_SUFFIX).rpartition("-")
    if map_name in NAV2_MAPS and case.isdigit() and int(case) < NAV2_CASES:
        return _nav2_case(map_name, int(case), maps_dir, exact)
    if map_name == "random" and case.isdigit():
        world, start, goal = random_obstacle_world(int(case), scaling_generators(PAPER_EVAL_SEED, int(case))[0])
        return Scenario(name, world, start, goal, None, None, f"random_obstacle_world({case})")
    raise ValueError(f"unknown scenario {name!r}; choose from {', '.join(SCENARIO_NAMES)}, "
                     f"MAP-K[{_RADIUS_0_SUFFIX}] with MAP one of {', '.join(NAV2_MAPS)} and "
                     f"K < {NAV2_CASES}, or random-N (N random obstacles)")


def scaling_generators(seed: int, n_obstacles: int) -> tuple[np.random.Generator, ...]:
    """The generators of ``paper_eval``'s scaling run with ``n_obstacles`` obstacles under
    base seed ``seed``: (world, moea_planner, NSGA-II)."""
    ss = np.random.SeedSequence([seed, 9_000, int(n_obstacles)])
    return tuple(np.random.default_rng(child) for child in ss.spawn(3))


def _nav2_case(map_name: str, case: int, maps_dir, exact: bool = False) -> Scenario:
    """Case ``case`` of ``bench_realmaps.py`` on nav2's map ``map_name``, robot radius 0.2 m
    (the cases' own) or, ``exact``, 0."""
    from benchmarks.bench_realmaps import CASE_RADIUS, make_cases, read_raw_grid
    from moea_planner.maps import load_map

    path = (Path(maps_dir) if maps_dir is not None else default_maps_dir()) / "nav2" / f"{map_name}.yaml"
    if not path.is_file():
        raise ValueError(f"nav2 map not found at {path}: pass --maps-dir or set {MAPS_ENV} "
                         "to the shared maps folder")
    grid = read_raw_grid(path)
    world = load_map(grid.yaml_path, robot_radius=CASE_RADIUS).world
    c = make_cases(grid, world, NAV2_CASES)[case]
    name = f"{map_name}-{case}"
    if exact:
        world = load_map(grid.yaml_path, robot_radius=0.0).world
        name += _RADIUS_0_SUFFIX
    return Scenario(name, world, np.asarray(c.start, float),
                    np.asarray(c.goal, float), None, None, str(grid.yaml_path))


def random_obstacle_world(n_obstacles: int, rng: np.random.Generator, *, size: float = 1000.0,
                          coverage: float = 0.4, max_tries: int = 50
                          ) -> tuple[World, np.ndarray, np.ndarray]:
    """A square workspace [0, size]² with ``n_obstacles`` random convex polygons.

    Each obstacle is the convex hull of 8 points drawn uniformly in a disc; the disc radius is
    set so that the discs' total area is ``coverage`` times the square's, which keeps the
    free area comparable as the count grows (the hulls, smaller than their discs and
    overlapping, occupy roughly a third of that; ``paper_eval`` reports the measured free
    fraction). Start (0.05 size, 0.05 size) and goal (0.95 size, 0.95 size) are fixed;
    obstacles within 2 % of the size of them are redrawn, and a world whose start and goal are
    disconnected is redrawn whole.

    Returns:
        (world, start (2,), goal (2,)).

    Raises:
        ValueError: bad arguments, or no connected world in ``max_tries`` draws.
    """
    if isinstance(n_obstacles, bool) or not isinstance(n_obstacles, (int, np.integer)) \
            or n_obstacles < 0:
        raise ValueError(f"n_obstacles must be an integer >= 0, got {n_obstacles!r}")
    if not 0 < coverage < 1:
        raise ValueError(f"coverage must be in (0, 1), got {coverage!r}")
    start = np.array([0.05, 0.05]) * size
    goal = np.array([0.95, 0.95]) * size
    radius = np.sqrt(coverage * size * size / (max(n_obstacles, 1) * np.pi))
    keep_out = shapely.buffer(shapely.multipoints([start, goal]), 0.02 * size)
    for _ in range(max_tries):
        polys: list[Polygon] = []
        while len(polys) < n_obstacles:
            centre = rng.uniform(radius, size - radius, size=2)
            ang = rng.uniform(0, 2 * np.pi, 8)
            rad = radius * np.sqrt(rng.uniform(0, 1, 8))
            pts = centre + np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
            hull = shapely.convex_hull(shapely.multipoints(pts))
            if isinstance(hull, Polygon) and hull.area > 0 and not hull.intersects(keep_out):
                polys.append(hull)
        world = World(box(0.0, 0.0, size, size), polys)
        try:
            world.check_endpoints(start, goal)
        except NoValidPathError:
            continue
        return world, start, goal
    raise ValueError(f"no connected random world with {n_obstacles} obstacles in "
                     f"{max_tries} draws")
