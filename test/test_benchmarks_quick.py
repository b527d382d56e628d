"""Tests of the benchmark code: metrics on hand cases, baseline feasibility, the quick run.

The quick end-to-end run (``benchmarks.paper_eval --quick``) is marked slow; it checks that
the outputs exist and are well-formed, never how fast anything was. bench_realmaps' case
generation and raw-grid checker are tested on a synthetic grid and on tb3_world (skipped when
../shared/maps/nav2 is missing); its ``--quick`` run takes a few seconds. bench_tradeoff's
blocking check and set clearances are tested on a one-obstacle world, its ``--quick`` run
(both safety measures, tb3_world) end to end in a few seconds.
"""
from __future__ import annotations

import collections
import importlib
import json
import math

import numpy as np
import pytest
import shapely
from PIL import Image

from benchmarks.baselines.common import WaypointProblem
from benchmarks.baselines.mopso import MopsoConfig, mopso
from benchmarks.baselines.nsga2 import nsga2
from benchmarks.bench_core import _ScenarioRuns
from benchmarks.bench_core import main as bench_core_main
from benchmarks.metrics import (crowding_distance, hypervolume, median_iqr, nondominated_mask,
                                normalise, paper_reference_points, set_coverage)
from benchmarks.scenarios import default_maps_dir, load_scenario, random_obstacle_world
from moea_planner.core import PlannerConfig, World, evaluate_path


# --------------------------------------------------------------------------- metrics
def test_set_coverage_hand_case_weak_dominance():
    A = np.array([[1.0, 1.0, 1.0]])
    B = np.array([[1.0, 1.0, 1.0],    # equal: weakly dominated, counts
                  [2.0, 0.0, 1.0],    # better in safety: not covered
                  [2.0, 2.0, 2.0]])   # dominated
    assert set_coverage(A, B) == pytest.approx(2 / 3)
    assert set_coverage(B, A) == 1.0
    assert set_coverage(A, np.zeros((0, 3))) != set_coverage(A, np.zeros((0, 3)))  # NaN
    assert set_coverage(np.zeros((0, 3)), B) == 0.0


def test_set_coverage_is_not_symmetric():
    A = np.array([[1.0, 5.0, 0.0], [3.0, 1.0, 0.0]])
    B = np.array([[2.0, 6.0, 0.0], [0.5, 0.5, 0.5]])
    assert set_coverage(A, B) == 0.5      # (2, 6, 0) is covered by (1, 5, 0)
    assert set_coverage(B, A) == 0.0      # (0.5, 0.5, 0.5) is worse in smoothness than both


def test_hypervolume_normalisation_hand_case():
    ideal, nadir = np.array([0.0, -4.0, 0.0]), np.array([2.0, 0.0, 10.0])
    p = np.array([[1.0, -2.0, 5.0]])                        # -> (0.5, 0.5, 0.5)
    np.testing.assert_allclose(normalise(p, ideal, nadir), [[0.5, 0.5, 0.5]])
    assert hypervolume(p, ideal, nadir) == pytest.approx(0.125)
    beyond = np.array([[3.0, -3.0, 1.0]])                   # length beyond the nadir
    assert hypervolume(beyond, ideal, nadir) == 0.0
    assert hypervolume(np.vstack([p, beyond]), ideal, nadir) == pytest.approx(0.125)
    better = np.array([[-1.0, -2.0, 5.0]])                  # better than ideal: clipped to 0
    assert hypervolume(better, ideal, nadir) == pytest.approx(0.25)
    two = np.array([[1.0, -2.0, 5.0], [0.0, -3.0, 7.5]])    # (.5,.5,.5) and (0,.25,.75)
    expected = 0.125 + 1.0 * 0.75 * 0.25 - 0.5 * 0.5 * 0.25  # union by inclusion-exclusion
    assert hypervolume(two, ideal, nadir) == pytest.approx(expected)
    assert hypervolume(np.zeros((0, 3)), ideal, nadir) == 0.0
    with pytest.raises(ValueError, match="nadir"):
        normalise(p, nadir, ideal)


def test_paper_reference_points_rule():
    fronts = [np.array([[110.0, -10.0, 5.0], [150.0, -20.0, 1.0]]), np.zeros((0, 3)),
              np.array([[200.0, -5.0, 30.0]])]
    ideal, nadir = paper_reference_points(fronts, start=(0.0, 0.0), goal=(60.0, 80.0))
    np.testing.assert_allclose(ideal, [100.0, -22.0, 0.0])
    np.testing.assert_allclose(nadir, [220.0, 0.0, 33.0])


def test_nondominated_mask_matches_brute_force():
    rng = np.random.default_rng(3)
    F = rng.integers(0, 4, size=(60, 3)).astype(float)
    mask = nondominated_mask(F)
    for i, f in enumerate(F):
        dominated = any((g <= f).all() and (g < f).any() for g in F)
        assert mask[i] == (not dominated)


def test_crowding_distance_hand_case():
    F = np.array([[0.0, 4.0, 0.0], [1.0, 3.0, 0.0], [3.0, 1.0, 0.0], [4.0, 0.0, 0.0]])
    d = crowding_distance(F)
    assert math.isinf(d[0]) and math.isinf(d[3])
    np.testing.assert_allclose(d[1:3], [3 / 4 + 3 / 4, 3 / 4 + 3 / 4])


def test_median_iqr():
    assert median_iqr([1, 2, 3, 4, 5]) == (3.0, 2.0, 4.0)
    assert all(math.isnan(v) for v in median_iqr([]))


# --------------------------------------------------------------------------- baselines
@pytest.fixture(scope="module")
def wall_world():
    """A 100 × 100 room with a wall (gap at the top) and a block: the straight line is blocked."""
    return World.from_coordinates([[[45, 0], [55, 0], [55, 75], [45, 75]],
                                   [[70, 30], [85, 30], [85, 45], [70, 45]]],
                                  bounds=[0, 0, 100, 100])


START, GOAL = (10.0, 10.0), (90.0, 10.0)


def test_waypoint_evaluation_matches_evaluate_path_and_path_free(wall_world):
    problem = WaypointProblem(wall_world, START, GOAL, 3)
    rng = np.random.default_rng(0)
    x = np.vstack([rng.uniform(0, 100, size=(200, 6)),
                   np.tile([[10.0, 10.0, 50.0, 90.0, 90.0, 10.0]], (1, 1)),   # zero-length segs
                   [[20.0, 90.0, 50.0, 90.0, 80.0, 90.0]]])                   # feasible detour
    F, cv = problem.evaluate(x)
    paths = problem.decode(x)
    assert np.all(cv >= 0)
    n_feasible = 0
    for path, f, c in zip(paths, F, cv):
        free = wall_world.path_free(path)
        assert (c == 0) == free
        ref = evaluate_path(wall_world, path)
        np.testing.assert_allclose(f[[0, 2]], ref[[0, 2]], rtol=1e-12, atol=1e-9)
        if free:
            n_feasible += 1
            assert f[1] == pytest.approx(ref[1], abs=1e-9)
    assert n_feasible >= 2
    assert problem.evaluations == len(x)


def test_violation_measures_length_inside_obstacles(wall_world):
    problem = WaypointProblem(wall_world, START, GOAL, 1)
    _, cv = problem.evaluate(np.array([[50.0, 10.0]]))   # straight through the 10-wide wall
    assert cv[0] == pytest.approx(10.0)


def _check_baseline_result(world, result):
    assert len(result) >= 1
    assert result.objectives.shape == (len(result), 3)
    for path, obj in zip(result.paths, result.objectives):
        assert world.path_free(path)
        np.testing.assert_allclose(path[0], START)
        np.testing.assert_allclose(path[-1], GOAL)
        np.testing.assert_allclose(obj, evaluate_path(world, path))
    assert nondominated_mask(result.objectives).all()


def test_mopso_paths_feasible_and_deterministic(wall_world):
    cfg = MopsoConfig(swarm_size=20, iterations=15, n_waypoints=3)
    a = mopso(wall_world, START, GOAL, cfg, rng=np.random.default_rng(5))
    _check_baseline_result(wall_world, a)
    assert len(a) <= cfg.feasible_archive
    assert a.evaluations >= cfg.swarm_size * (cfg.iterations + 1)
    b = mopso(wall_world, START, GOAL, cfg, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(a.objectives, b.objectives)
    c = mopso(wall_world, START, GOAL, cfg, rng=np.random.default_rng(6))
    assert not np.array_equal(a.objectives, c.objectives)


def test_nsga2_paths_feasible_deterministic_and_budgeted(wall_world):
    a = nsga2(wall_world, START, GOAL, evaluations=1200, rng=np.random.default_rng(5),
              population_size=40, n_waypoints=3)
    _check_baseline_result(wall_world, a)
    assert 1200 <= a.evaluations < 1200 + 40
    b = nsga2(wall_world, START, GOAL, evaluations=1200, rng=np.random.default_rng(5),
              population_size=40, n_waypoints=3)
    np.testing.assert_array_equal(a.objectives, b.objectives)


def test_baselines_reject_bad_input(wall_world):
    with pytest.raises(ValueError, match="swarm_size"):
        mopso(wall_world, START, GOAL, MopsoConfig(swarm_size=0), rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="evaluations"):
        nsga2(wall_world, START, GOAL, evaluations=10, rng=np.random.default_rng(0))
    with pytest.raises(TypeError, match="Generator"):
        mopso(wall_world, START, GOAL, rng=5)
    with pytest.raises(ValueError, match="n_waypoints"):
        WaypointProblem(wall_world, START, GOAL, 0)


def test_random_obstacle_world_is_seeded_and_connected():
    w1, s, g = random_obstacle_world(30, np.random.default_rng(1))
    w2, _, _ = random_obstacle_world(30, np.random.default_rng(1))
    assert len(w1.obstacles) == 30
    assert w1.free.equals(w2.free)
    w1.check_endpoints(s, g)   # raises if start/goal are blocked or disconnected


# --------------------------------------------------------------------------- command line
def test_paper_eval_rejects_bad_arguments(capsys, tmp_path):
    from benchmarks.paper_eval import main

    with pytest.raises(SystemExit) as exc:
        main(["--runs", "0", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "--runs must be >= 1, got 0" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--scenarios", "potholes-Z", "--out", str(tmp_path)])
    assert "potholes-Z" in capsys.readouterr().err
    missing = tmp_path / "no_maps_here"
    assert main(["--quick", "--maps-dir", str(missing), "--scenarios", "potholes-B",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(missing / "potholes.txt") in err and "Traceback" not in err


def test_profile_core_times_every_stage_and_restores_the_planner(capsys):
    from benchmarks import profile_core
    from benchmarks.scenarios import load_scenario
    from moea_planner.core import PlannerConfig, plan

    originals = [getattr(owner, name) for owner, name, _ in profile_core._TIMED]
    sc = load_scenario("narrow_passage")
    config = PlannerConfig(generations=3)
    totals = collections.defaultdict(float)
    with profile_core._timers(totals):
        timed = plan(sc.world, sc.start, sc.goal, config, rng=1)
    # every wrapped function was reached through its wrapper, and the wrappers are gone again
    stages = {label for _, _, label in profile_core._TIMED if label} | {
        "safety", "shortest", "mutation", "smoothness", "shortness", "position_update"}
    assert stages <= set(totals) and all(t > 0 for t in totals.values())
    assert [getattr(owner, name) for owner, name, _ in profile_core._TIMED] == originals
    untimed = plan(sc.world, sc.start, sc.goal, config, rng=1)
    assert np.array_equal(untimed.objectives, timed.objectives)
    with pytest.raises(SystemExit) as exc:
        profile_core.main(["--seeds", "0"])
    assert exc.value.code == 2 and "--seeds must be >= 1, got 0" in capsys.readouterr().err
    assert profile_core.main(["--scenario", "potholes-Z"]) == 2
    assert "unknown scenario 'potholes-Z'" in capsys.readouterr().err


@pytest.mark.slow
def test_quick_mode_outputs_are_well_formed(tmp_path):
    if not (default_maps_dir() / "potholes.txt").is_file():
        pytest.skip(f"potholes.txt not found in {default_maps_dir()}")
    from benchmarks.paper_eval import main

    # Two scenarios and 6 generations: the smoke test of every output, not the figures.
    assert main(["--quick", "--generations", "6", "--scenarios", "potholes-E,narrow_passage",
                 "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "benchmarks.json").read_text())
    for key in ("command", "machine", "settings", "scenarios", "scm_average", "targets",
                "timing", "figures", "total_wall_s"):
        assert key in data
    assert data["quick"] is True and data["settings"]["runs"] == 2
    assert set(data["scenarios"]) == set(data["settings"]["scenarios"])
    for name, s in data["scenarios"].items():
        for alg in ("moea_planner", "mopso", "nsga2"):
            a = s["algorithms"][alg]
            assert len(a["hv"]) == 2
            assert all(0.0 <= v <= 1.0 for v in a["hv"] + a["hv_rule"])
            assert 0.0 <= a["hv_median"] <= 1.0
            assert all(e > 0 for e in a["evaluations"])
        for pair, v in s["scm"].items():
            assert all(x is None or 0.0 <= x <= 1.0 for x in v["values"]), (name, pair)
        moea_ev = s["algorithms"]["moea_planner"]["evaluations"]
        nsga_ev = s["algorithms"]["nsga2"]["evaluations"]
        assert all(m <= n < m + 80 for m, n in zip(moea_ev, nsga_ev))
    t = data["timing"]
    assert t["equal_evaluations"] and t["obstacles"] and t["budget"]
    assert [r["obstacles"] for r in t["obstacles"]] == [10, 30, 100]
    for rel in data["figures"].values():
        png = tmp_path / rel
        with Image.open(png) as im:
            assert im.format == "PNG"
            im.verify()
        with Image.open(png) as im:
            assert im.size[0] > 300 and im.size[1] > 200
    md = (tmp_path / "benchmarks.md").read_text()
    for heading in ("## Targets", "## Hypervolume (paper Table 2)",
                    "## Set coverage (paper Table 3)", "## Reference points (paper Table 4)",
                    "## Speed", "python -m benchmarks.paper_eval --quick"):
        assert heading in md
    for rel in data["figures"].values():
        assert f"]({rel})" in md
    # The report can be rebuilt from the JSON alone, to the same text.
    (tmp_path / "benchmarks.md").unlink()
    assert main(["--render-only", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "benchmarks.md").read_text() == md


# --------------------------------------------------------------------------- bench_core
def test_bench_core_rounds_rerun_each_seed_and_catch_a_changed_result():
    runs = _ScenarioRuns(load_scenario("narrow_passage"))
    config = PlannerConfig(population_size=6, generations=2, repository_size=10)
    for round_ in range(2):
        for seed in range(2):
            assert runs.run(config, seed, round_)
    assert [len(t) for t in runs.times] == [2, 2]
    cells = runs.row().split()
    assert cells[0] == "narrow_passage" and len(cells) == 10 + 2     # 2 round medians
    runs.first[1].objectives[0, 0] += 1.0                           # as if seed 1 had changed
    assert runs.run(config, 0, 2) and not runs.run(config, 1, 2)


@pytest.mark.parametrize("argv", [["--rounds", "0"], ["--seeds", "-1"], ["--seeds", "x"]])
def test_bench_core_rejects_non_positive_counts(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        bench_core_main(argv)
    assert exc.value.code == 2
    assert "expected an integer >= 1" in capsys.readouterr().err


# --------------------------------------------------------------------------- bench_realmaps
def _synthetic_grid():
    """A 20 x 30 grid at 5 cm from (1, 2): a wall in column 15 (rows 0-13), two occupied cells
    touching at a corner ((5, 5) and (6, 6)) and an unknown block (rows 16-19, columns 25-29)."""
    from benchmarks.bench_realmaps import RawGrid

    data = np.zeros((20, 30), dtype=np.int8)
    data[0:14, 15] = 100
    data[5, 5] = data[6, 6] = 100
    data[16:, 25:] = -1
    return RawGrid("synthetic", data, 0.05, (1.0, 2.0))


def _cell_point(grid, x_cells, y_cells):
    """Metres of a point given in cell units from the grid's origin."""
    return [grid.origin[0] + x_cells * grid.resolution, grid.origin[1] + y_cells * grid.resolution]


def test_bench_realmaps_checker_on_a_synthetic_grid():
    from benchmarks.bench_realmaps import RawGridChecker

    grid = _synthetic_grid()
    check = RawGridChecker(grid)
    p = lambda *xy: _cell_point(grid, *xy)                                   # noqa: E731
    through_wall = np.array([p(10.5, 5.5), p(20.5, 5.5)])
    assert "interior" in check.violation(through_wall, 0.0)
    assert "within" in check.violation(through_wall, 0.1)
    clear = np.array([p(3.5, 17.5), p(12.5, 17.5)])                       # >= 0.125 m from all
    assert check.violation(clear, 0.0) is None and check.violation(clear, 0.1) is None
    assert check.violation(clear, 0.15) is not None
    along_edge = np.array([p(16.0, 2.0), p(16.0, 10.0)])                 # on the wall's free face
    assert check.violation(along_edge, 0.0) is None
    assert check.violation(along_edge, 0.05) is not None
    corner = np.array([p(5.5, 6.5), p(6.5, 5.5)])                         # through the touching corner
    assert check.violation(corner, 0.0) is None
    assert check.violation(corner, 0.01) is not None
    into_unknown = np.array([p(20.5, 18.5), p(27.5, 18.5)])
    assert "interior" in check.violation(into_unknown, 0.0)
    near_edge = np.array([p(1.5, 10.5), p(5.5, 10.5)])                    # 0.075 m from x = x0
    assert check.violation(near_edge, 0.05) is None
    assert "extent" in check.violation(near_edge, 0.1)
    assert "extent" in check.violation(np.array([p(1.5, 10.5), p(-0.5, 10.5)]), 0.0)


def test_bench_realmaps_clearance_bound_and_grid_dijkstra():
    from benchmarks.bench_realmaps import (RawGridChecker, clearance_lower_bound, grid_dijkstra,
                                           inflated_obstacles)

    grid = _synthetic_grid()
    bound = clearance_lower_bound(grid)
    rows, cols = np.nonzero(~grid.obstacle)
    centres = grid.centre(np.column_stack([rows, cols]))
    check = RawGridChecker(grid)
    exact = np.minimum(
        shapely.distance(shapely.union_all(check.polygons), shapely.points(centres)),
        shapely.distance(shapely.box(*grid.extent).exterior, shapely.points(centres)))
    assert np.all(bound[rows, cols] <= exact + 1e-12)                     # a lower bound ...
    assert np.all(bound[rows, cols] >= exact - 0.5 * np.sqrt(2) * grid.resolution - 1e-12)
    assert np.all(bound[grid.obstacle] == 0)
    blocked = inflated_obstacles(grid, 0.0)
    assert np.array_equal(blocked, grid.obstacle)
    # 8-connected: 3 diagonal steps and 1 straight one
    assert grid_dijkstra(blocked, 0.05, (17, 2), (14, 6)) == pytest.approx(0.05 * (3 * np.sqrt(2) + 1))
    assert grid_dijkstra(blocked, 0.05, (2, 2), (2, 20)) > 0.05 * 18       # around the wall
    walled = blocked.copy()
    walled[:, 15] = True
    assert grid_dijkstra(walled, 0.05, (2, 2), (2, 20)) == np.inf


@pytest.mark.parametrize("bench", ["bench_realmaps", "bench_tradeoff"])
def test_real_map_benchmarks_exit_2_on_missing_maps(bench, tmp_path, capsys):
    main = importlib.import_module(f"benchmarks.{bench}").main
    missing = tmp_path / "no_maps_here"
    assert main(["--quick", "--maps-dir", str(missing)]) == 2
    err = capsys.readouterr().err
    assert str(missing) in err and "Traceback" not in err
    assert main(["--quick", "--maps-dir", str(tmp_path)]) == 2
    assert "tb3_world.yaml" in capsys.readouterr().err


def test_bench_realmaps_bad_radius_exit_2():
    from benchmarks.bench_realmaps import main

    with pytest.raises(SystemExit) as exc:
        main(["--radii", "-0.1"])
    assert exc.value.code == 2


def _nav2_maps():
    from benchmarks.bench_realmaps import DEFAULT_MAPS_DIR

    if not (DEFAULT_MAPS_DIR / "tb3_world.yaml").is_file():
        pytest.skip(f"the nav2 maps are not in {DEFAULT_MAPS_DIR} (tb3_world.yaml missing)")
    return DEFAULT_MAPS_DIR


def test_bench_realmaps_cases_and_checker_on_tb3_world():
    from benchmarks.bench_realmaps import (CASE_RADIUS, ENDPOINT_CLEARANCE, RawGridChecker,
                                           make_cases, read_raw_grid)
    from moea_planner.core import shortest_path
    from moea_planner.maps import load_map

    grid = read_raw_grid(_nav2_maps() / "tb3_world.yaml")
    world = load_map(grid.yaml_path, robot_radius=CASE_RADIUS).world
    check = RawGridChecker(grid)
    # the raw grid and load_map read the same obstacle cells
    assert shapely.area(check.polygons).sum() == pytest.approx(
        shapely.area(np.array(world.original_obstacles, dtype=object)).sum(), rel=1e-12)
    cases = make_cases(grid, world, 3)
    again = make_cases(grid, world, 3)
    assert [(c.start.tolist(), c.goal.tolist()) for c in cases] == \
        [(c.start.tolist(), c.goal.tolist()) for c in again]
    obstacles = shapely.union_all(check.polygons)
    edge = shapely.box(*grid.extent).exterior
    for case in cases:
        ends = shapely.points(np.array([case.start, case.goal]))
        clearance = np.minimum(shapely.distance(obstacles, ends), shapely.distance(edge, ends))
        assert np.all(clearance >= ENDPOINT_CLEARANCE)
        world.check_endpoints(case.start, case.goal)     # raises when they are not connected
        assert case.distance > 2.0
    start, goal = cases[0].start, cases[0].goal
    # a path that cuts through the occupied cell nearest to the start is flagged ...
    occupied = np.argwhere(grid.data >= 65)
    centres = grid.centre(occupied)
    nearest = centres[np.argmin(np.hypot(*(centres - start).T))]
    cutting = np.array([start, nearest, goal])
    assert "interior" in check.violation(cutting, 0.0)
    assert check.violation(cutting, 0.2) is not None
    # ... and the exact shortest path of the inflated world, and a short hop, are not
    path = shortest_path(world, start, goal)
    assert len(path) > 2                                # it does go around something
    assert check.violation(path, 0.2) is None and check.violation(path, 0.0) is None
    assert check.violation(np.array([start, start + [0.1, 0.0]]), 0.2) is None


def test_bench_realmaps_quick_run_writes_json(tmp_path, capsys):
    from benchmarks.bench_realmaps import main

    _nav2_maps()
    out = tmp_path / "realmaps.json"
    assert main(["--quick", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "PASS  [quality] 0 paths violating the raw grid" in text
    data = json.loads(out.read_text())
    assert data["settings"]["quick"] is True and data["quality_pass"] is True
    (run,) = data["runs"]
    assert run["map"] == "tb3_world" and run["radius"] == 0.2 and run["violations"] == []
    assert run["plans"][0]["size"] > 0 and run["budget"]["size"] > 0
    assert run["dijkstra_s"] > 0 and run["reference"]["shortest"] >= run["distance"]
    assert {t["kind"] for t in data["targets"]} == {"speed", "quality"}


# --------------------------------------------------------------------------- bench_tradeoff
def _two_route_world():
    """A 10 x 10 room with one block, [4, 6] x [4, 8], between (1, 5) and (9, 5): the way
    below it (taut: round (4, 4) and (6, 4)) is shorter and smoother than the way above."""
    world = World.from_coordinates([[[4, 4], [6, 4], [6, 8], [4, 8]]], bounds=[0, 0, 10, 10])
    start, goal = np.array([1.0, 5.0]), np.array([9.0, 5.0])
    below = np.array([start, [4, 4], [6, 4], goal], dtype=float)
    above = np.array([start, [4, 8], [6, 8], goal], dtype=float)
    loose_below = np.array([start, [3, 2], [7, 2], goal], dtype=float)   # not taut
    return world, start, goal, below, above, loose_below


def _set_of(world, start, goal, paths, best):
    from moea_planner.core import PlanResult

    objectives = np.array([evaluate_path(world, p) for p in paths])
    return PlanResult(list(paths), objectives, best, 0, 0.0, "", start=start, goal=goal,
                      routes=np.arange(len(paths)))


def test_bench_tradeoff_blocking_check_on_a_two_route_world():
    from benchmarks.bench_tradeoff import blocking_check, route_paths
    from moea_planner.core.routes import RouteSignature

    world, start, goal, below, above, loose_below = _two_route_world()
    taut = route_paths(world, start, goal)
    signature = RouteSignature(world, start, goal)
    assert sorted(taut) == sorted(k.tobytes() for k in signature.of_paths([below, above]))
    # Only the longer way in the set: blocking it finds the way below, which dominates it.
    check = blocking_check(world, _set_of(world, start, goal, [above], 0), None)
    assert check["found"] and check["nondominated"] and not check["contained"]
    assert check["source"] == "taut" and len(check["barriers"]) == 1 and check["snap_m"] == 0.0
    assert check["route"] is None
    np.testing.assert_allclose(check["alternative"], below)
    np.testing.assert_allclose(check["objectives"], evaluate_path(world, below))
    # Both ways in the set, the one above as the best compromise: the way below is in it.
    check = blocking_check(world, _set_of(world, start, goal, [below, above], 1), None, taut)
    assert check["found"] and check["nondominated"] and check["contained"] and check["route"] == 0
    # The way below blocked: the way above is dominated (longer, sharper, no safer).
    check = blocking_check(world, _set_of(world, start, goal, [below, above], 0), None, taut)
    assert check["found"] and not check["nondominated"] and check["contained"]
    np.testing.assert_allclose(check["alternative"], above)
    # A slack path of the way below: its taut path is blocked; the way above is safer than
    # nothing the set holds, so it is non-dominated and missing.
    loose = _set_of(world, start, goal, [loose_below], 0)
    check = blocking_check(world, loose, None, taut)
    assert check["found"] and check["source"] == "taut" and len(check["barriers"]) == 1
    assert check["nondominated"] and not check["contained"]
    assert check["blocked_length"] == pytest.approx(evaluate_path(world, below)[0])
    np.testing.assert_allclose(check["alternative"], above)
    # Without the taut paths the slack path itself is blocked: its barrier's end moves from
    # a bend ((3, 2) and (7, 2) are equally near the middle) to the nearest boundary point,
    # 2 below it on the room's wall, the corridor leaks, and the taut path found through it
    # is blocked next.
    check = blocking_check(world, loose, None, {})
    assert check["found"] and check["source"] == "set" and len(check["barriers"]) == 2
    assert check["snap_m"] == pytest.approx(2.0)
    x, y = check["barriers"][0][0]
    assert y == pytest.approx(0.0) and min(abs(x - 3.0), abs(x - 7.0)) == pytest.approx(0.0)
    np.testing.assert_allclose(check["alternative"], above)
    assert check["blocked_length"] == pytest.approx(evaluate_path(world, loose_below)[0])
    # No more barriers allowed than one: the leak is reported, not an alternative.
    check = blocking_check(world, loose, None, {}, max_barriers=1)
    assert not check["found"] and "leaks" in check["reason"]


def test_bench_tradeoff_set_clearances_match_the_per_path_measures():
    from benchmarks.bench_tradeoff import set_clearances
    from moea_planner.core import path_safety
    from moea_planner.core.corridor import CorridorMeasure

    world, start, goal, below, above, loose_below = _two_route_world()
    paths = [below, above, loose_below, np.array([start, [2, 9], goal])]
    measure = CorridorMeasure(start, goal, 1.0)
    corridor, whole = set_clearances(world, paths, measure)
    np.testing.assert_array_equal(corridor, [measure.path_clearance(world, p) for p in paths])
    np.testing.assert_array_equal(whole, [-path_safety(world, p) for p in paths])
    assert corridor[2] > whole[2] == pytest.approx(1.0)   # the loose path's least: near the start
    assert [len(v) for v in set_clearances(world, [], measure)] == [0, 0]


def test_bench_tradeoff_bad_arguments_exit_2():
    from benchmarks.bench_tradeoff import main

    for argv in (["--seeds", "0"], ["--rel-tol", "1.5"], ["--cases", "x"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2


def test_bench_tradeoff_quick_run_writes_json(tmp_path, capsys):
    from benchmarks.bench_tradeoff import main

    _nav2_maps()
    out = tmp_path / "tradeoff.json"
    assert main(["--quick", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "PASS  [quality] 0 returned paths violating the raw grid (both measures)" in text
    assert "safety='corridor' per case" in text and "safety='path' per case" in text
    data = json.loads(out.read_text())
    assert data["settings"]["quick"] is True and data["quality_pass"] is True
    assert [r["safety"] for r in data["runs"]] == ["corridor", "path"]
    for run in data["runs"]:
        assert run["map"] == "tb3_world" and run["violations"] == [] and run["errors"] == []
        (p,) = run["plans"]
        assert p["size"] > 0 and p["elapsed_s"] > 0 and p["routes"] >= 1
        limits = run["limits"]
        assert limits["corridor"] >= limits["path"] > 0        # the zones only relax the limit
        assert 0 < run["corridor_ratio"] <= 1.01 and 0 < run["path_ratio"] <= 1.01
        assert set(p["blocking"]) >= {"found", "nondominated", "contained", "barriers"}
    assert data["runs"][0]["corridor_ratio"] >= 0.95
    assert {t["kind"] for t in data["targets"]} == {"quality", "comparison"}


def test_real_map_scenarios_are_bench_realmaps_cases(tmp_path):
    from benchmarks.bench_realmaps import map_cases

    nav2 = _nav2_maps()
    sc = load_scenario("tb3_world-2", nav2.parent)
    _, cases, _ = map_cases(nav2, "tb3_world", 5)
    np.testing.assert_array_equal(sc.start, cases[2].start)
    np.testing.assert_array_equal(sc.goal, cases[2].goal)
    assert sc.world.robot_radius == 0.2 and sc.name == "tb3_world-2"
    exact = load_scenario("tb3_world-2-r0", nav2.parent)
    np.testing.assert_array_equal(exact.start, cases[2].start)
    assert exact.world.robot_radius == 0 and exact.name == "tb3_world-2-r0"
    for bad in ("tb3_world-5", "depot-x", "warehouse-0", "depot-r0", "tb3_world-2-r1"):
        with pytest.raises(ValueError, match=f"unknown scenario '{bad}'.*MAP-K.*with MAP one of"):
            load_scenario(bad)
    with pytest.raises(ValueError, match="nav2 map not found at .*depot.yaml"):
        load_scenario("depot-0", tmp_path)


def test_random_scenarios_are_paper_evals_scaling_worlds():
    from benchmarks.scenarios import PAPER_EVAL_SEED, scaling_generators

    sc = load_scenario("random-12")
    world, start, goal = random_obstacle_world(12, scaling_generators(PAPER_EVAL_SEED, 12)[0])
    assert sc.name == "random-12" and len(sc.world.obstacles) == 12
    assert shapely.equals_exact(sc.world.free, world.free, 0.0)
    np.testing.assert_array_equal(sc.start, start)
    np.testing.assert_array_equal(sc.goal, goal)
    with pytest.raises(ValueError, match="unknown scenario 'random-'.*random-N"):
        load_scenario("random-")


def test_compare_scm_names_what_is_wrong_with_its_arguments(tmp_path, capsys):
    from benchmarks import compare_scm

    with pytest.raises(SystemExit):
        compare_scm.main([str(tmp_path)])
    assert f"{tmp_path} is not a checkout of this repository" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        compare_scm.main([str(compare_scm.REPO), "--evaluations", "10"])
    assert "--evaluations >= 80" in capsys.readouterr().err
