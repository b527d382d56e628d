"""Fuzzing the planner (issue 21): random hostile worlds, every call judged by an oracle that
shares none of the planner's predicates (``fuzz_cases.judge``; docs/benchmarks.md "Fuzzing").

hypothesis picks the structural knobs of a case (scale 1e-6..1e6, origin, border, features,
endpoint kinds, robot radius) and a seed for the rest; the world generator and the oracle are
the plain functions of ``fuzz_cases`` that ``benchmarks/fuzz.py`` runs 10 000 times.
Derandomized and database-free: CI sees the same examples on every run.

Every planner bug the fuzzer found has a minimal reproduction below, kept as a regression
test; the fuzz test would tolerate a failure only with the exact signature of a bug still open
(``fuzz_cases.known_bug``, ``OPEN_BUGS``: none now).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, event, given, note, settings, strategies as st
from shapely.geometry import LineString, Polygon, box

from fuzz_cases import (BORDER_KINDS, ENDPOINT_KINDS, FEATURE_POOL, GOAL_ONLY_KINDS,
                        OPEN_BUGS, ORIGIN_KINDS, Case, Knobs, blocked_region, judge, known_bug,
                        make_case, reproduction, run_case)
from moea_planner.core import (InvalidMapError, MapWarning, NoValidPathError, PlannerConfig,
                               PlanResult, World, plan, shortest_path)
from moea_planner.core.batch import PathBatch
from moea_planner.core.repository import Repository

knobs = st.builds(
    Knobs,
    scale_exp=st.floats(-6, 6),
    aspect_exp=st.one_of(st.just(0.0), st.floats(-1, 1), st.floats(-3, 3)),
    origin=st.sampled_from(ORIGIN_KINDS),
    border=st.sampled_from(BORDER_KINDS),
    features=st.lists(st.sampled_from(FEATURE_POOL), max_size=6).map(tuple),
    start=st.sampled_from(ENDPOINT_KINDS),
    goal=st.sampled_from(ENDPOINT_KINDS + GOAL_ONLY_KINDS),
    radius=st.sampled_from((False,) * 5 + (True,)),
)


@pytest.mark.filterwarnings("ignore::moea_planner.core.MapWarning")
# 250 derandomised examples in the default run (~12 s); benchmarks/fuzz.py runs 10 000.
@settings(max_examples=250, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(knobs=knobs, seed=st.integers(0, 2**63 - 1))
def test_every_call_returns_a_correct_result_or_a_documented_error(knobs, seed):
    """Each call returns a set the oracle accepts or raises the right documented error, within
    CASE_TIMEOUT; a failure passes only with the signature of an open bug reproduced below."""
    case = make_case(knobs, np.random.default_rng(seed))
    outcome = run_case(case)                  # joined with a 20 s timeout: a hang fails
    event(outcome.kind)
    if outcome.failures:
        bug = known_bug(case, outcome)
        note(reproduction(case))
        if bug in OPEN_BUGS:
            event(f"known bug: {bug}")
            return
        pytest.fail("\n".join(outcome.failures) + "\n\n" + reproduction(case))


# ----------------------------------------------------------------------------- the oracle itself
def _square_case(start, goal, **kw) -> Case:
    return Case(obstacles=[[[4, 4], [6, 4], [6, 6], [4, 6]]], start=start, goal=goal,
                bounds=(0.0, 0.0, 10.0, 10.0), **kw)


def _result(paths, objectives) -> PlanResult:
    return PlanResult([np.asarray(p, float) for p in paths], np.asarray(objectives, float), 0,
                      1, 0.0, "generations")


def test_the_oracle_accepts_a_correct_path_and_its_objectives():
    case = _square_case((1.0, 1.0), (9.0, 9.0))
    path = [(1, 1), (6, 4), (9, 9)]
    length = math.hypot(5, 3) + math.hypot(3, 5)
    turn = abs(math.degrees(math.atan2(5, 3) - math.atan2(3, 5)))
    assert judge(case, _result([path], [[length, -0.0, turn]])).failures == []


@pytest.mark.parametrize("path, objectives, rule", [
    ([(1, 1), (9, 9)], [11.3137084989848, 0.0, 0.0], "infeasible"),        # through the square
    ([(1, 1), (6, 4), (9, 9)], [11.0, 0.0, 32.0], "length"),
    ([(1, 1), (6, 4), (9, 9)], [11.6619037896906, -0.5, 28.0724869358], "clearance"),
    ([(1, 1), (6, 4), (9, 9)], [11.6619037896906, 0.0, 30.0], "smoothness"),
    ([(1, 1), (6, 4), (6, 4), (9, 9)], [11.6619037896906, 0.0, 14.0362434679], "zero-length segment"),
    ([(1, 2), (6, 4), (9, 9)], [11.6, 0.0, 30.0], "endpoints"),
    ([(1, 1), (4, 5), (9, 9)], [11.4, 0.0, 10.0], "infeasible"),            # along no edge: inside
])
def test_the_oracle_catches_each_broken_rule(path, objectives, rule):
    failures = judge(_square_case((1.0, 1.0), (9.0, 9.0)), _result([path], [objectives])).failures
    assert any(f.startswith(rule) for f in failures), failures


def test_the_oracle_catches_a_path_through_a_shared_edge():
    """Two squares sharing an edge: running along it enters neither square's interior but
    crosses the closed zero-width gap (docs/algorithm.md)."""
    case = Case(obstacles=[[[2, 2], [5, 2], [5, 8], [2, 8]], [[5, 2], [8, 2], [8, 8], [5, 8]]],
                start=(5.0, 1.0), goal=(5.0, 9.0), bounds=(0.0, 0.0, 10.0, 10.0))
    failures = judge(case, _result([[(5, 1), (5, 9)]], [[8.0, 0.0, 0.0]])).failures
    assert any(f.startswith("zero-width gap crossed") for f in failures), failures
    # the same along the border where an obstacle's edge lies on it
    case = Case(obstacles=[[[0, 4], [3, 4], [3, 6], [0, 6]]], start=(0.0, 1.0), goal=(0.0, 9.0),
                bounds=(0.0, 0.0, 10.0, 10.0))
    failures = judge(case, _result([[(0, 1), (0, 9)]], [[8.0, 0.0, 0.0]])).failures
    assert any(f.startswith("zero-width gap crossed") for f in failures), failures


def test_the_no_path_oracle_finds_a_witness_tolerates_a_pinch_and_accepts_a_wall():
    slit = Case(obstacles=[[[0, 4], [4.9, 4], [4.9, 5], [0, 5]], [[5.1, 4], [10, 4], [10, 5], [5.1, 5]]],
                start=(5.0, 1.0), goal=(5.0, 9.0), bounds=(0.0, 0.0, 10.0, 10.0))
    failures = judge(slit, NoValidPathError("no path")).failures
    assert any(f.startswith("missed path") for f in failures), failures
    pinch = Case(obstacles=[[[0, 4], [5, 5], [0, 6]], [[5, 5], [10, 4], [10, 6]]],
                 start=(5.0, 1.0), goal=(5.0, 9.0), bounds=(0.0, 0.0, 10.0, 10.0))
    outcome = judge(pinch, NoValidPathError("no path"))
    assert outcome.failures == [] and outcome.notes == ["no path via pinch"]
    closed = Case(obstacles=[[[0, 4], [5, 4], [5, 5], [0, 5]], [[5, 4], [10, 4], [10, 5], [5, 5]]],
                  start=(5.0, 1.0), goal=(5.0, 9.0), bounds=(0.0, 0.0, 10.0, 10.0))
    assert judge(closed, NoValidPathError("no path")).failures == []


def test_the_oracle_catches_an_untyped_error_and_a_wrong_endpoint_error():
    from moea_planner.core import StartOccupiedError
    case = _square_case((1.0, 1.0), (9.0, 9.0))
    assert judge(case, ZeroDivisionError("x")).failures[0].startswith("untyped")
    assert judge(case, StartOccupiedError((1.0, 1.0))).failures[0].startswith("error")
    assert judge(_square_case((5.0, 5.0), (9.0, 9.0)), StartOccupiedError((5.0, 5.0))).failures == []


def test_the_oracle_keeps_a_slit_far_from_the_origin():
    """A wall with a slit 1.7e-8 wide, crossed by two triangles, 1.9e4 from the origin: GEOS's
    union at the coordinates' precision closed the slit, so the oracle counted a path along its
    edge as crossing a zero-width gap (fuzz.py --seed 22, case 92); its union now runs near
    the origin."""
    x0, x1 = 19273.925660389745, 19273.925660507924
    lower = [(x0, 33.41976440095959), (x0, 33.41979677405899), (x1, 33.41979677405899),
             (x1, 33.41976440095959)]
    upper = [(x0, 33.419796790622314), (x0, 33.419814721903826), (x1, 33.419814721903826),
             (x1, 33.419796790622314)]
    triangles = [[(19273.925659408185, 33.41978034809622), (19273.925659032684, 33.41978300364206),
                  (19273.92566221672, 33.41978380967898)],
                 [(19273.925660955665, 33.41978349044357), (19273.925661774876, 33.41978845002589),
                  (19273.925659864457, 33.41978796640373)]]
    border = box(19273.92565259731, 33.419768975590884, 19273.925668034462, 33.419814721903826)
    blocked = blocked_region([Polygon(p) for p in [lower, upper] + triangles], border)
    along = LineString([(x0 - 1e-7, 33.41979677405899), (x1 + 1e-7, 33.41979677405899)])
    assert not shapely.relate_pattern(along, blocked, "T********")


def test_the_oracle_judges_the_union_without_slivers_below_rounding():
    """A triangle 5e-13 wide and 3e4 long in a 1e5 map (below the coordinates' rounding:
    crossing it counts as rounding) made GEOS's relate on the union call a straight path 6e3
    deep inside it (fuzz.py --seed 24, case 2862)."""
    sliver = [[10603.909527644271, 25950.65660189156], [12258.028642672274, 39683.926301759944],
              [13912.147757700277, 53417.19600162834]]
    quad = [[10450.529985114677, 11411.96355997324], [8679.835130198002, 39834.8438412433],
            [11911.464451161582, 35503.442736673256], [12490.270485348075, 22277.453798878814]]
    start, goal = (7163.782440143064, 106538.22410600219), (11911.464451161582, 35503.442736673256)
    case = Case(obstacles=[sliver, quad], start=start, goal=goal,
                bounds=(3351.0446540390585, 6937.598752911421, 15437.323040896408, 107283.52864780427))
    outcome = judge(case, _result([[start, goal]], [[math.dist(start, goal), -0.0, 0.0]]))
    assert not any(f.startswith(("zero-width gap crossed", "infeasible")) for f in outcome.failures), \
        outcome.failures
    assert any(n.startswith("sub-resolution obstacle") for n in outcome.notes), outcome.notes


def test_a_case_replays_identically():
    a = make_case(Knobs(features=("wall", "grid", "donut")), np.random.default_rng(5))
    b = make_case(Knobs(features=("wall", "grid", "donut")), np.random.default_rng(5))
    assert reproduction(a) == reproduction(b)


# ----------------------------------------------------------------------------- bugs it found
# Minimal reproductions of the planner bugs this fuzzer found (fuzz_cases.known_bug names
# their signatures in the long mode's tally). Each failed on the core the fuzzer first ran
# against; the fixes rejecting maps below float64's resolution count as fixes.

def _world_or_rejected(obstacles, bounds):
    """The World, or None when it is rejected as below float64's resolution (documented)."""
    try:
        return World.from_coordinates(obstacles, bounds=bounds)
    except InvalidMapError as exc:
        assert "resolution" in str(exc), exc
        return None


def test_found_bug_inflated_obstacles_keep_the_robot_radius():
    """GEOS rounds a fillet's chord count to the nearest integer, so with one scale
    1 / cos(pi / 16) for all corners a chord spanning 33.75 degrees came 2.4 % of r too
    close: an 11-gon's (turns of 32.7 degrees) paths passed 0.978 r from it."""
    angles = np.linspace(0, 2 * np.pi, 11, endpoint=False)
    gon = np.column_stack([5 + np.cos(angles), 5 + np.sin(angles)]).tolist()
    world = World.from_coordinates([gon], bounds=[0, 0, 10, 10], robot_radius=0.5)
    assert world.free.boundary.distance(Polygon(gon)) >= 0.5 * (1 - 1e-12)
    result = plan(world, (2.0, 5.0), (8.0, 5.0), PlannerConfig(population_size=8, generations=2), rng=0)
    nearest = min(LineString(p).distance(Polygon(gon)) for p in result.paths)
    assert nearest >= 0.5 * (1 - 1e-12), f"a path passes {nearest / 0.5:.4f} radii from the obstacle"


def test_found_bug_a_repaired_multi_part_obstacle_keeps_the_robot_radius():
    """A figure-eight ring whose lobes are 11-gons (turns of 32.7 degrees): make_valid splits it
    into a MultiPolygon, whose corners got the 2.4 %-too-close scale while the inflation scale
    read only single polygons' rings."""
    angles = np.linspace(0, 2 * np.pi, 11, endpoint=False)
    left = np.column_stack([3 + np.cos(angles), 5 + np.sin(angles)])
    right = np.column_stack([7 - np.cos(angles), 5 + np.sin(angles)])    # mirrored: clockwise
    with pytest.warns(MapWarning):
        world = World.from_coordinates([np.vstack([left, right]).tolist()], bounds=[0, 0, 10, 10],
                                       robot_radius=0.5)
    lobe = Polygon(left)
    result = plan(world, (3.0, 2.0), (3.0, 8.0), PlannerConfig(population_size=8, generations=2), rng=0)
    nearest = min(LineString(p).distance(lobe) for p in result.paths)
    assert nearest >= 0.5 * (1 - 1e-12), f"a path passes {nearest / 0.5:.4f} radii from the obstacle"


def test_found_bug_inflation_keeps_the_radius_beside_a_very_short_edge():
    """A sliver 7e-5 thick and 720 long, inflated by 0.904: GEOS merged the fillets of its end
    edge's two corners into a chord spanning 22.5 degrees plus the edge's angle, so a path
    passed 0.9042756 from it (1 - 7.4e-6 of the radius; fuzz.py --seed 11, case 233)."""
    sliver = [[73.64611728599357, 367.11671550843784], [794.1591207013249, 367.11671550843784],
              [794.1591207013249, 367.11678454614514], [73.64611728599357, 367.11678454614514]]
    r = 0.9042823224274191
    world = World.from_coordinates([sliver], bounds=[0, 0, 950, 750], robot_radius=r)
    assert world.free.boundary.distance(Polygon(sliver)) >= r * (1 - 1e-12)
    result = plan(world, (452.1, 444.1), (475.2, 329.7), PlannerConfig(population_size=8, generations=2),
                  rng=0)
    nearest = min(LineString(p).distance(Polygon(sliver)) for p in result.paths)
    assert nearest >= r * (1 - 1e-12), f"a path passes {nearest / r:.7f} radii from the sliver"


def test_found_bug_nearly_equal_paths_do_not_empty_the_repository():
    """Candidates equal up to 1e-15 in length and 1e-9 in smoothness (a 6e-6 map far from
    the origin): within the tie tolerance each of these three beats the next, so none was
    kept and the repository's update raised ValueError (fuzz.py --seed 26, case 2014;
    test_pareto.py checks the filter on all eleven rows of that update)."""
    objectives = np.array([[6.2101000911627155e-06, -0.0, 88.66110828898505],
                           [6.210100087613065e-06, -0.0, 88.66110828844224],
                           [6.210100084063414e-06, -0.0, 88.66110828789945]])
    batch = PathBatch.from_paths([np.array([[0.0, 0.0], [1.0, 0.0]])] * 3)
    batch.objectives = objectives
    rep = Repository(capacity=10, divisions=4, rtol=1e-9)
    rep.update(batch, np.random.default_rng(0))
    assert len(rep) >= 1



    """widest_path plans in World(region), the free space eroded by the bottleneck clearance,
    whose smaller extent can fail the resolution check the map itself passed; plan raised
    InvalidMapError instead of planning that seed on the map."""
    bounds = [-276031.52609651576, 24471.53334152476, -276031.52596557356, 24471.53367506105]
    world = World.from_coordinates([], bounds=bounds)           # no obstacles; accepted
    plan(world, (-276031.5260091262, 24471.533635070024), (-276031.5259967356, 24471.53352936891),
         PlannerConfig(population_size=8, generations=2), rng=0)


def test_found_bug_the_widest_seed_falls_back_when_its_eroded_region_has_no_path():
    """widest_path let the NoValidPathError of its search in the eroded free space escape (a
    slit 22 ulps wide erodes below resolution) instead of falling back on the map."""
    x0, x1 = -104.29952508805808, -104.29951723577162            # a wall across the map with
    ya, yb = -229766.20745035645, -229766.2074503558              # a slit 6.5e-10 (22 ulps) wide
    bounds = [-104.29994167627534, -229766.20761102694, -104.29793178874884, -229766.2070196532]
    wall = [[[x0, bounds[1]], [x0, ya], [x1, ya], [x1, bounds[1]]],
            [[x0, yb], [x0, bounds[3]], [x1, bounds[3]], [x1, yb]]]
    world = World.from_coordinates(wall, bounds=bounds)
    start, goal = (-104.2996255824344, -229766.20723313338), (-104.29863798834735, -229766.20730044306)
    assert len(shortest_path(world, np.array(start), np.array(goal))) == 4     # through the slit
    plan(world, start, goal, PlannerConfig(population_size=8, generations=2), rng=0)


def test_found_bug_chords_free_agrees_with_covers_far_from_the_origin():
    """chords_free's obstacle core, eroded by 1e-6 of the extent, kept an obstacle's edge where
    that erosion was below an ulp of the coordinates, so it rejected segments along the edge
    that covers accepts and the only routes round the square were lost (NoValidPathError)."""
    x0, x1, y0, y1 = 4e-7, 6e-7, 1e5 + 4e-7, 1e5 + 6e-7   # a 2e-7 square, a 1e-6 world at (0, 1e5)
    world = _world_or_rejected([[[x0, y0], [x1, y0], [x1, y1], [x0, y1]]], [0, 1e5, 1e-6, 1e5 + 1e-6])
    if world is None:
        return
    a, b = np.array([[x0, y0]]), np.array([[x1, y0]])           # along the bottom edge
    assert world.segments_free(a, b)[0] and world.chords_free(a, b)[0]
    plan(world, (x0, y0), (x1, y1), PlannerConfig(population_size=8, generations=2), rng=0)


def test_found_bug_free_space_far_from_the_origin_is_computed_near_it():
    """Two touching obstacles 7.8e4 from the origin on a map 1.7e-4 wide: GEOS's overlay at the
    coordinates' precision left World.free 1.1e-7 deep inside them, and a path entered one by
    3.5e-9 (fuzz.py --seed 23, case 2315). The overlay now runs on shifted coordinates."""
    quad = [[-77868.72986060644, 1.388805263086885], [-77868.72986333775, 1.3888052814713758],
            [-77868.72986561249, 1.3888053083217733], [-77868.72985720691, 1.3888052820983898]]
    tri = [[-77868.72986300277, 1.3888052792166097], [-77868.72986482602, 1.3888052722268414],
           [-77868.72986318724, 1.3888052611961468]]
    bounds = [-77868.72992483157, 1.3888051959263366, -77868.72975052049, 1.3888067920697857]
    world = World.from_coordinates([quad, tri], bounds=bounds)
    tol = 2.0 ** -48 * abs(bounds[0])                  # the oracle's rounding allowance
    boundary_vertices = shapely.points(shapely.get_coordinates(world.free.boundary))
    for obstacle in map(Polygon, (quad, tri)):
        inside = boundary_vertices[shapely.contains(obstacle, boundary_vertices)]
        assert shapely.distance(obstacle.boundary, inside).max(initial=0.0) <= tol
        corners = shapely.points(shapely.get_coordinates(obstacle))
        uncovered = corners[shapely.contains(world.free, corners)]
        assert shapely.distance(world.free.boundary, uncovered).max(initial=0.0) <= tol


def test_found_bug_free_space_excludes_the_obstacles_far_from_the_origin():
    """Far from the origin GEOS's overlay (its snapping fallback, tolerance ~1e-12 of the
    coordinates) moved a pentagon's corner onto a triangle's apex 8.5e-8 away: World.free held
    points 3e-8 deep inside the pentagon, and a returned path entered it by 5.3e-8."""
    pentagon = [[-138511.87679747387, 7.640724078645242], [-138511.876798309, 7.640724444886843],
                [-138511.87679839833, 7.64072508503404], [-138511.8767974587, 7.640724780699662],
                [-138511.8767969728, 7.640724254931099]]
    triangle = [[-138511.8767973935, 7.64072410692596], [-138511.87679739247, 7.640723908109309],
                [-138511.87679709183, 7.640724013880823]]    # apex (nearly) on the pentagon's edge
    world = _world_or_rejected([pentagon, triangle],
                               [-138511.8768024, 7.6407214, -138511.8767938, 7.6407264])
    if world is None:
        return
    corner = np.array(pentagon[0])
    inside = corner + 0.1 * (np.mean(pentagon, axis=0) - corner)    # 3e-8 deep in the pentagon
    assert Polygon(pentagon).contains(shapely.Point(inside))
    assert not world.is_free(inside[None])[0]
