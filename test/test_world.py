"""World model: feasibility edge cases (§3.1) and every bad input of the map/endpoint checks."""
import math
import warnings

import numpy as np
import pytest
import shapely
from shapely.geometry import box

from moea_planner.core import (EndpointInvalidError, GoalOccupiedError, GoalOutsideError,
                               InvalidMapError, MapWarning, NoValidPathError, StartOccupiedError,
                               StartOutsideError, World, shortest_path)
from moea_planner.core import core_raster
from moea_planner.core import world as world_module

from core_worlds import independent_path_free, square_world, u_world


@pytest.mark.parametrize("a, b, expected, case", [
    ((1, 1), (9, 1), True, "clear of the obstacle"),
    ((2, 2), (8, 8), False, "through the obstacle's interior"),
    ((2, 6), (6, 2), True, "touches only the corner (4, 4)"),
    ((2, 6.5), (6.5, 2), False, "clips the corner region through the interior"),
    ((3, 3), (4, 4), True, "ends on a vertex"),
    ((3, 5), (7, 3), False, "crosses the interior"),
    ((2, 8), (8, 2), False, "through the obstacle diagonal"),
    ((3, 7), (7, 3), False, "chord through the interior"),
    ((4, 2), (4, 8), True, "runs along an edge (x = 4)"),
    ((2, 4), (8, 4), True, "runs along the bottom edge"),
    ((2, 2), (6.0, 4.0 + 1e-9), False, "just enters past a corner"),
    ((3, 7), (7, 7), True, "passes above the obstacle"),
    ((0, 0), (10, 0), True, "along the border"),
    ((5, 9), (5, 11), False, "leaves the border"),
    ((2, 8), (5, 5), False, "ends inside"),
    ((3, 7), (7, 3.0), False, "diagonal through the middle"),
])
def test_square_segments(a, b, expected, case):
    world = square_world()
    got = world.segments_free(np.array([a], float), np.array([b], float))[0]
    assert got == expected, case
    assert independent_path_free(world, np.array([a, b], float)) == expected, case


def test_through_a_corner_touching_only_the_vertex():
    world = square_world()
    # The line y = x − 2 touches (6, 4) only... it passes through the corner (6,4) and
    # stays outside: below the square's bottom-right corner.
    assert world.segments_free([[4, 2]], [[8, 6]])[0]
    # y = −x + 10 passes through (4, 6) and (6, 4): the diagonal enters the interior.
    assert not world.segments_free([[3, 7]], [[7, 3]])[0]


def test_chord_across_concave_obstacle_is_free():
    world = u_world()
    # Across the U's opening, inside its convex hull but outside the obstacle.
    assert world.segments_free([[3, 9]], [[7, 9]])[0]
    assert world.segments_free([[4.5, 7]], [[5.5, 5]])[0]       # inside the notch
    assert not world.segments_free([[3, 7]], [[7, 7]])[0]       # through both arms
    assert world.segments_free([[4, 8]], [[6, 8]])[0]           # chord joining the arms' tips


def test_clearance_counts_the_border():
    world = square_world()
    assert world.point_clearance([[0.5, 5]])[0] == pytest.approx(0.5)
    assert world.point_clearance([[5, 5]])[0] == 0.0          # inside the obstacle


def test_robot_radius_inflates_obstacles_and_shrinks_border():
    world = World.from_coordinates([[[4, 4], [6, 4], [6, 6], [4, 6]]], bounds=[0, 0, 10, 10],
                                   robot_radius=1.0)
    assert not world.is_free([[3.5, 5]])[0]      # within 1 of the obstacle
    assert world.is_free([[2.5, 5]])[0]
    assert not world.is_free([[0.5, 5]])[0]      # within 1 of the border
    with pytest.raises(StartOutsideError):
        world.check_endpoints((0.5, 5), (9, 9))
    with pytest.raises(StartOccupiedError):
        world.check_endpoints((3.5, 5), (8, 8))


def _radius_kept(world, obstacle) -> float:
    """How far the free space stays from ``obstacle`` (a shapely geometry), map units."""
    return float(world.free.boundary.distance(obstacle))


def test_inflation_keeps_the_radius_beside_an_edge_much_shorter_than_it():
    """GEOS merges the fillets of a 1e-4 end edge's two corners into chords that span a
    quantum plus the edge's angle: the plain buffer kept 1 - 7.9e-6 of the radius."""
    from shapely.geometry import Polygon
    sliver = Polygon([(1, 5), (8, 5), (8, 5.0001), (1, 5.0001)])
    world = World(box(-2, 0, 10, 10), [sliver], robot_radius=1.0)
    assert _radius_kept(world, sliver) >= 1.0 * (1 - 1e-12)


def test_inflation_keeps_the_radius_where_geos_buffers_at_reduced_precision():
    """This staircase of grid cells (from a random grid) makes GEOS retry its buffer at 12
    significant digits, whose rounding kept 0.2 m - 3.6e-11."""
    from moea_planner.core.occupancy import occupancy_to_polygons
    cells = [".#..#.", ".#####", "..#...", "###...", "#.##..", "..#...", "..#..."]
    grid = np.array([[c == "#" for c in row] for row in cells[::-1]])     # row 0 at the bottom
    obstacles = occupancy_to_polygons(grid, 0.05, (21.066821225323512, 10.211067790409347))
    plain = shapely.buffer(obstacles[0], 0.2 * world_module._inflation_scales(obstacles)[0],
                           quad_segs=world_module._BUFFER_QUAD_SEGS)
    assert plain.boundary.distance(obstacles[0]) < 0.2 * (1 - 1e-12)     # what is corrected
    world = World(box(20, 9, 23, 12), obstacles, robot_radius=0.2)
    assert _radius_kept(world, obstacles[0]) >= 0.2 * (1 - 1e-12)


def test_a_short_inflation_is_grown_and_one_that_stays_short_is_an_error(monkeypatch):
    """The correction itself, against buffers made short on purpose (half the radius)."""
    real_scales = world_module._inflation_scales
    border, obstacle = box(0, 0, 10, 10), box(4, 4, 6, 6)
    monkeypatch.setattr(world_module, "_inflation_scales",
                        lambda polygons: 0.5 * real_scales(polygons))
    world = World(border, [obstacle], robot_radius=1.0)
    assert _radius_kept(world, obstacle) >= 1.0 * (1 - 1e-12)
    assert world.border.boundary.distance(border.boundary) >= 1.0 * (1 - 1e-12)
    monkeypatch.setattr(world_module, "_INFLATION_ROUNDS", 0)
    with pytest.raises(InvalidMapError, match=r"robot-radius inflation of the workspace border "
                                              r"keeps only 0\.\d+ of robot_radius 1 after 0 "):
        World(border, [obstacle], robot_radius=1.0)
    # Only the obstacles short: the error names the first of them.
    monkeypatch.setattr(world_module, "_inflation_scales", lambda polygons: real_scales(polygons)
                        * np.array([1.0 if p.equals(border) else 0.5 for p in polygons]))
    with pytest.raises(InvalidMapError, match=r"inflation of obstacle 0 keeps only 0\.\d+ of"):
        World(border, [box(7, 7, 8, 8), obstacle], robot_radius=1.0)


def test_non_finite_coordinate_names_obstacle_and_value():
    with pytest.raises(InvalidMapError, match=r"obstacle 1 .*nan"):
        World.from_coordinates([[[1, 1], [2, 1], [2, 2]], [[3, 3], [math.nan, 3], [4, 4]]],
                               bounds=[0, 0, 10, 10])
    with pytest.raises(InvalidMapError, match=r"obstacle 0 .*inf"):
        World.from_coordinates([[[1, 1], [math.inf, 1], [2, 2]]], bounds=[0, 0, 10, 10])
    with pytest.raises(InvalidMapError, match="bounds"):
        World.from_coordinates([], bounds=[0, 0, math.nan, 10])
    with pytest.raises(InvalidMapError, match="xmax > xmin"):
        World.from_coordinates([], bounds=[0, 0, -1, 10])


def test_degenerate_polygons_are_skipped_with_a_warning():
    with pytest.warns(MapWarning, match="obstacle 0 skipped: fewer than 3 distinct"):
        world = World.from_coordinates([[[1, 1], [2, 2], [1, 1]]], bounds=[0, 0, 10, 10])
    assert world.obstacles == ()
    with pytest.warns(MapWarning, match="obstacle 0 .*zero area"):
        World.from_coordinates([[[1, 1], [2, 2], [3, 3]]], bounds=[0, 0, 10, 10])


def test_self_intersecting_polygon_is_repaired_with_a_warning():
    bowtie = [[1, 1], [5, 5], [5, 1], [1, 5]]
    with pytest.warns(MapWarning, match="obstacle 0 repaired with shapely.make_valid"):
        world = World.from_coordinates([bowtie], bounds=[0, 0, 10, 10])
    assert world.obstacles[0].area == pytest.approx(8.0)
    assert not world.is_free([[4.5, 3]])[0]
    assert world.is_free([[3, 1.5]])[0]


def test_obstacle_with_hole_and_free_courtyard():
    ring = {"exterior": [[2, 2], [8, 2], [8, 8], [2, 8]], "holes": [[[4, 4], [6, 4], [6, 6], [4, 6]]]}
    world = World.from_coordinates([ring], bounds=[0, 0, 10, 10])
    assert world.is_free([[5, 5]])[0] and not world.is_free([[3, 3]])[0]
    with pytest.raises(NoValidPathError, match="different connected regions"):
        world.check_endpoints((5, 5), (1, 1))


@pytest.mark.parametrize("start, goal, error, text", [
    ((11, 5), (1, 1), StartOutsideError, "start (11, 5) is outside"),
    ((1, 1), (5, -3), GoalOutsideError, "goal (5, -3) is outside"),
    ((5, 5), (1, 1), StartOccupiedError, "start (5, 5) is inside an obstacle"),
    ((1, 1), (4.5, 5.5), GoalOccupiedError, "goal (4.5, 5.5) is inside an obstacle"),
    ((math.nan, 1), (1, 1), EndpointInvalidError, "start"),
    ((1, 1), (1, math.inf), EndpointInvalidError, "goal"),
    ((1, 1, 1), (1, 1), EndpointInvalidError, "start"),
    ("a", (1, 1), EndpointInvalidError, "start"),
])
def test_endpoint_errors_are_distinct_and_carry_coordinates(start, goal, error, text):
    with pytest.raises(error) as info:
        square_world().check_endpoints(start, goal)
    assert text in str(info.value)


def test_endpoint_on_obstacle_boundary_is_allowed():
    s, g = square_world().check_endpoints((4, 5), (6, 6))
    assert s.tolist() == [4, 5]


def test_obstacles_covering_everything():
    with pytest.raises(InvalidMapError, match="no free space"):
        World.from_coordinates([[[-1, -1], [11, -1], [11, 11], [-1, 11]]], bounds=[0, 0, 10, 10])
    with pytest.raises(InvalidMapError, match="robot_radius"):
        World.from_coordinates([], bounds=[0, 0, 1, 1], robot_radius=2.0)
    with pytest.raises(InvalidMapError, match="robot_radius"):
        World.from_coordinates([], bounds=[0, 0, 1, 1], robot_radius=-1.0)


@pytest.mark.parametrize("build, match", [
    pytest.param(lambda: World(box(0, 0, 10, 10), [box(4, 4, 6, 6)], robot_radius=1e308),
                 r"robot_radius 1e\+308 leaves no free space inside the border \(it exceeds half the "
                 r"border's smaller side, 5; bounds \(0\.0, 0\.0, 10\.0, 10\.0\)\)", id="World-1e308"),
    pytest.param(lambda: World.from_coordinates([[[4, 4], [6, 4], [6, 6]]], bounds=[0, 0, 10, 20],
                                                robot_radius=1e308),
                 r"robot_radius 1e\+308 leaves no free space .*smaller side, 5;", id="from_coordinates-1e308"),
    pytest.param(lambda: World(box(0, 0, 10, 10), robot_radius=5.0 + 1e-12),
                 r"robot_radius 5 leaves no free space .*smaller side, 5;", id="just-above-half-side"),
    pytest.param(lambda: World(box(0, 0, 10, 10), robot_radius="1"),
                 r"robot_radius must be a finite number >= 0, got '1'", id="string"),
    pytest.param(lambda: World(box(0, 0, 10, 10), robot_radius=10 ** 400),
                 r"robot_radius must be a finite number >= 0, got an integer beyond the float range",
                 id="int-beyond-float"),
])
def test_a_huge_or_malformed_robot_radius_is_rejected_before_buffering(build, match):
    # A 1e308 radius used to reach Shapely's buffer, which raised GEOSException (NaN/Inf).
    with pytest.raises(InvalidMapError, match=match):
        build()


def test_a_robot_radius_up_to_half_the_smaller_side_is_buffered():
    assert World(box(0, 0, 10, 10), robot_radius=4.9).free.area > 0
    with pytest.raises(InvalidMapError, match=r"robot_radius 5 leaves no free space inside the border$"):
        World(box(0, 0, 10, 10), robot_radius=5.0)          # the buffer itself comes out empty
    with pytest.raises(InvalidMapError, match=r"exceeds half the border's smaller side, 5;"):
        World(box(0, 0, 10, 30), robot_radius=5.5)


@pytest.mark.parametrize("build, match", [
    pytest.param(lambda: World.from_coordinates([], bounds=[0, 0, 1e308, 1e308]),
                 r"bounds has a coordinate 1e\+308 beyond the limit ±1e\+12 map units", id="bounds"),
    pytest.param(lambda: World.from_coordinates([], bounds=[-1e308, -1e308, 1e308, 1e308]),
                 r"bounds has a coordinate -1e\+308 beyond the limit", id="extent-overflows"),
    pytest.param(lambda: World.from_coordinates([], border=[[0, 0], [1e13, 0], [0, 1]]),
                 r"border has a coordinate 1e\+13 beyond the limit", id="border"),
    pytest.param(lambda: World.from_coordinates([[[1, 1], [2, 1], [2, 2]], [[1, 1], [2, 1], [2, 1.5e12]]],
                                                bounds=[0, 0, 10, 10]),
                 r"obstacle 1 has a coordinate 1\.5e\+12 beyond the limit", id="obstacle"),
    pytest.param(lambda: World.from_coordinates([{"exterior": [[1, 1], [5, 1], [5, 5]],
                                                  "holes": [[[2, 1.5], [-3e12, 1.5], [4, 4]]]}],
                                                bounds=[0, 0, 10, 10]),
                 r"obstacle 0 hole 0 has a coordinate -3e\+12 beyond the limit", id="hole"),
    pytest.param(lambda: World(box(0, 0, 1e308, 1e308)),
                 r"the workspace border has a coordinate 1e\+308 beyond the limit ±1e\+12 map units",
                 id="World-border"),
    pytest.param(lambda: World(box(0, 0, 10, 10), [box(4, 4, 6, 6), box(1, 1, 2, 2e12)]),
                 r"obstacle 1 has a coordinate 2e\+12 beyond the limit", id="World-obstacle"),
    pytest.param(lambda: World(box(0, 0, 10, 10), [box(4, 4, 6, 6), box(1, 1, 2, math.inf)]),
                 r"obstacle 1 has a non-finite coordinate inf", id="World-obstacle-inf"),
])
def test_coordinates_beyond_the_limit_are_rejected(build, match):
    # 1e308 bounds used to give a World whose area is inf: planning then failed on NaN.
    with pytest.raises(InvalidMapError, match=match):
        build()


@pytest.mark.parametrize("extent, origin", [(1e-6, 1e6), (1e-6, -1e6)])
def test_maps_below_float_resolution_for_their_distance_from_the_origin_are_rejected(extent, origin):
    """A 1e-6 wide map 1e6 from the origin spans ~8 000 ulps of its coordinates: GEOS's overlay
    and predicates disagree there (the fuzz test found corners snapped into the free space),
    so it is refused with a message instead of planned wrongly; 1e-3 wide there is fine."""
    with pytest.raises(InvalidMapError, match=r"below float64's resolution.*shift its coordinates"):
        World.from_coordinates([], bounds=[origin, origin, origin + extent, origin + 0.5 * extent])
    World.from_coordinates([], bounds=[origin, origin, origin + 1e-3, origin + 0.5e-3])


@pytest.mark.parametrize("extent, origin", [(1e-6, 0.0), (1e-3, 1e6), (1e6, 1e6), (1e6, -1e6), (1.0, 0.0)])
def test_worlds_within_the_coordinate_limit_still_build_and_find_paths(extent, origin):
    limit = world_module.COORDINATE_LIMIT
    assert limit == 1e12
    # Large-but-sane maps keep working, with a radius of 1 % of the extent...
    x0, y0 = origin, origin
    world = World.from_coordinates([[[x0 + 0.4 * extent, y0], [x0 + 0.6 * extent, y0],
                                     [x0 + 0.6 * extent, y0 + 0.3 * extent]]],
                                   bounds=[x0, y0, x0 + extent, y0 + 0.5 * extent],
                                   robot_radius=0.01 * extent)
    s, g = world.check_endpoints((x0 + 0.1 * extent, y0 + 0.1 * extent),
                                 (x0 + 0.9 * extent, y0 + 0.1 * extent))
    assert np.isfinite(shortest_path(world, s, g)).all()
    # ... and so does a world spanning the whole limit; one step beyond is refused.
    world = World.from_coordinates([[[-0.2 * limit, -limit], [0.2 * limit, -limit], [0.2 * limit, 0.5 * limit],
                                     [-0.2 * limit, 0.5 * limit]]], bounds=[-limit, -limit, limit, limit],
                                   robot_radius=1e9)
    s, g = world.check_endpoints((-0.9 * limit, -0.9 * limit), (0.9 * limit, -0.9 * limit))
    path = shortest_path(world, s, g)
    assert np.isfinite(path).all() and independent_path_free(world, path)
    with pytest.raises(InvalidMapError, match="beyond the limit"):
        World.from_coordinates([], bounds=[-limit, -limit, limit * (1 + 1e-15), limit])


def test_no_warning_for_clean_input():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        square_world()


def test_degenerate_border_is_an_error_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InvalidMapError, match="border needs at least 3 distinct vertices"):
            World.from_coordinates([], border=[[0, 0], [1, 1], [0, 0]])
        with pytest.raises(InvalidMapError, match="border"):
            World.from_coordinates([], border=[[0, 0], [1, 1], [2, 2]])
    with pytest.raises(InvalidMapError, match="exactly one of"):
        World.from_coordinates([], bounds=[0, 0, 1, 1], border=[[0, 0], [1, 0], [0, 1]])


@pytest.mark.parametrize("raster_density", [0.0, None])
@pytest.mark.parametrize("core_vertex_limit", [50_000, 0])
def test_segment_predicates_equal_covers_on_random_chords(core_vertex_limit, raster_density,
                                                          monkeypatch):
    """The obstacle-core prefilters (its raster, its intersects) only reject blocked
    segments: chords_free and segments_free answer what covers does, including chords along
    an edge, through a vertex and grazing a corner; with and without the raster, and without
    a core (free spaces above the vertex limit), where covers decides everything."""
    monkeypatch.setattr(world_module, "_CORE_MAX_VERTICES", core_vertex_limit)
    if raster_density is not None:       # this sparse map gets the raster too
        monkeypatch.setattr(core_raster, "MIN_VERTICES_PER_CELL", raster_density)
    world = World.from_coordinates([[[4, 4], [6, 4], [6, 6], [4, 6]], [[1, 7], [3, 7], [2, 9]]],
                                   bounds=[0, 0, 10, 10])
    rng = np.random.default_rng(3)
    a = rng.uniform(-1, 11, (400, 2))
    b = rng.uniform(-1, 11, (400, 2))
    special = np.array([[[4, 3], [4, 7]], [[3, 3], [7, 7]], [[4, 4], [6, 4]], [[0, 0], [10, 10]],
                        [[2, 2], [6 - 1e-9, 8]], [[0, 5], [10, 5]], [[0, 0], [10, 0]]], float)
    a = np.vstack([a, special[:, 0]])
    b = np.vstack([b, special[:, 1]])
    expected = shapely.covers(world.free, shapely.linestrings(np.stack([a, b], axis=1)))
    assert 0 < expected.sum() < len(a)
    assert np.array_equal(world.chords_free(a, b), expected)
    assert np.array_equal(world.segments_free(a, b), expected)


def _hair(world: World) -> float:
    return max(world_module._CORE_HAIR * float(world.extent.max()),
               64 * float(np.spacing(np.abs(np.asarray(world.bounds)).max())))


@pytest.mark.parametrize("round_corners", [False, True])
def test_the_obstacle_core_keeps_half_a_hair_from_the_free_space(round_corners, monkeypatch):
    """Mitred corners keep a grid outline's vertices; acute corners (a needle, a sliver
    between two obstacles) stay a hair away too; where the check finds the mitred core too
    near, the round one is used. Either way the segment predicates answer as covers."""
    if round_corners:
        monkeypatch.setattr(world_module, "_within", lambda a, b, distance: True)
    from moea_planner.core.occupancy import grid_world
    cells = np.zeros((40, 60), np.int8)
    cells[5:35, 10] = cells[20, 10:50] = cells[8:12, 30:34] = 100
    grid = grid_world(cells, 0.05)
    needles = World.from_coordinates([[[1, 1], [9, 1.2], [1, 1.4]], [[2, 3], [8, 3], [8, 8]],
                                      [[2, 3.0001], [8, 8.0001], [2, 8]]], bounds=[0, 0, 10, 10])
    for world in (grid, needles):
        core = world._obstacle_core()
        assert shapely.distance(core, world.free) >= 0.5 * _hair(world)
        assert not core.is_empty and core.is_valid
        rng = np.random.default_rng(4)
        vertices = shapely.get_coordinates(world.boundary)
        a = np.vstack([vertices[rng.integers(0, len(vertices), 300)],
                       rng.uniform(*np.reshape(world.bounds, (2, 2)), (300, 2))])
        b = np.vstack([vertices[rng.integers(0, len(vertices), 300)],
                       rng.uniform(*np.reshape(world.bounds, (2, 2)), (300, 2))])
        expected = shapely.covers(world.free, shapely.linestrings(np.stack([a, b], axis=1)))
        assert 0 < expected.sum() < len(a)
        assert np.array_equal(world.chords_free(a, b), expected)
    grid_coordinates = shapely.get_num_coordinates(grid._obstacle_core())
    outline_coordinates = shapely.get_num_coordinates(grid.free)
    # Round corners add vertices at every corner of the cells' outline; mitred ones do not.
    assert (grid_coordinates > 1.5 * outline_coordinates) == round_corners


@pytest.mark.parametrize("raster_density", [0.0, None])
def test_segments_from_boundary_vertices_are_decided_as_covers_does(raster_density, monkeypatch):
    """On dense boundaries (density 0: this map counts as one) segments with an end at a
    boundary vertex go to relate_pattern (where GEOS has RelateNG), the rest to covers; both
    routes give covers' answer, in the touching cases too: along an edge, from a corner into
    the obstacle, from a corner grazing another corner, through the pinch where two
    obstacles meet."""
    if raster_density is not None:
        monkeypatch.setattr(core_raster, "MIN_VERTICES_PER_CELL", raster_density)
    world = World.from_coordinates([[[4, 4], [6, 4], [6, 6], [4, 6]],
                                    [[4, 0], [5, 2], [6, 0]], [[5, 2], [3, 3], [2, 2]]],
                                   bounds=[0, 0, 10, 10])
    vertices = shapely.get_coordinates(world.boundary)
    rng = np.random.default_rng(5)
    i, j = rng.integers(0, len(vertices), (2, 600))
    special = np.array([[[4, 4], [6, 4]], [[4, 4], [6, 6]], [[4, 4], [8, 8]], [[6, 4], [2, 8]],
                        [[4, 6], [0, 10]], [[5, 2], [5, 4]], [[2, 2], [8, 2]], [[4, 0], [5, 2]],
                        [[6, 6], [6, 10]], [[0, 0], [4, 4]]], float)
    a = np.vstack([vertices[i], special[:, 0], rng.uniform(0, 10, (200, 2))])
    b = np.vstack([vertices[j], special[:, 1], rng.uniform(0, 10, (200, 2))])
    expected = shapely.covers(world.free, shapely.linestrings(np.stack([a, b], axis=1)))
    assert 0.1 < expected.mean() < 0.9
    routed = world._boundary_vertices().contains(a) | world._boundary_vertices().contains(b)
    assert routed[:610].all() and not routed[610:].any()
    for relate_ng in (True, False):
        monkeypatch.setattr(world_module, "_RELATE_NG", relate_ng)
        assert np.array_equal(world._covered_dense(a, b), expected)
        assert np.array_equal(world.segments_free(a, b), expected)
        assert np.array_equal(world.chords_free(a, b), expected)


def test_point_set_membership_is_exact():
    points = world_module.PointSet(np.array([[0.0, 1.0], [2.5, -3.0], [2.5, -3.0], [1e12, 7.0]]))
    query = np.array([[-0.0, 1.0], [2.5, -3.0], [2.5, np.nextafter(-3.0, 0)], [1e12, 7.0],
                      [7.0, 1e12], [np.nan, 1.0], [3.0, 0.0]])
    np.testing.assert_array_equal(points.contains(query), [True, True, False, True, False, False, False])
    assert not world_module.PointSet(np.empty((0, 2))).contains(query).any()


# Two triangles meeting at their apexes (5, 5): the free space's two halves touch there.
_BOWTIE_GAP = [[[4, 0], [6, 0], [5, 5]], [[5, 5], [4, 10], [6, 10]]]


def test_obstacles_meeting_at_a_vertex_leave_a_passable_point():
    world = World.from_coordinates(_BOWTIE_GAP, bounds=[0, 0, 10, 10])
    assert len(world.components) == 2 and world.regions[0] == world.regions[1]
    np.testing.assert_array_equal(world.pinches, [[5, 5]])
    world.check_endpoints((1, 2), (9, 2))                     # no NoValidPathError
    assert world.path_free(np.array([[1, 2], [5, 5], [9, 2]], float))
    assert independent_path_free(world, np.array([[1, 2], [5, 5], [9, 2]], float))


def test_obstacles_sharing_an_edge_still_block():
    halves = [[[4, 0], [5, 0], [5, 10], [4, 10]], [[5, 0], [6, 0], [6, 10], [5, 10]]]
    world = World.from_coordinates(halves, bounds=[0, 0, 10, 10])
    assert len(world.pinches) == 0
    with pytest.raises(NoValidPathError, match="different connected regions"):
        world.check_endpoints((1, 5), (9, 5))


def test_empty_obstacle_and_degenerate_hole_are_skipped_with_a_warning():
    with pytest.warns(MapWarning, match="obstacle 0 skipped: fewer than 3 distinct"):
        world = World.from_coordinates([[], [[1, 1], [2, 1], [2, 2]]], bounds=[0, 0, 10, 10])
    assert len(world.obstacles) == 1
    ring = {"exterior": [[2, 2], [8, 2], [8, 8], [2, 8]], "holes": [[[4, 4], [6, 4], [6, 4]]]}
    with pytest.warns(MapWarning, match="obstacle 0 hole 0 skipped: fewer than 3 distinct"):
        world = World.from_coordinates([ring], bounds=[0, 0, 10, 10])
    assert not world.is_free([[5, 5]])[0]


def test_outside_messages_name_the_radius_and_keep_the_digits():
    world = World.from_coordinates([], bounds=[0, 0, 10, 10], robot_radius=0.5)
    with pytest.raises(StartOutsideError, match=r"start \(0\.2, 5\) .*within robot_radius 0\.5 "
                                                 r"of the workspace border"):
        world.check_endpoints((0.2, 5), (9, 9))
    with pytest.raises(GoalOutsideError) as info:
        square_world().check_endpoints((1, 1), (10.0000001, 5))
    assert "goal (10.0000001, 5) is outside" in str(info.value)
    assert "robot_radius" not in str(info.value)


def test_an_obstacle_touching_the_border_at_a_point_is_a_pinch_of_one_region():
    world = World.from_coordinates([[[5, 10], [3, 5], [7, 5]]], bounds=[0, 0, 10, 10])
    assert len(world.components) == 1
    np.testing.assert_array_equal(world.pinches, [[5, 10]])
    np.testing.assert_allclose(shortest_path(world, (3, 9), (7, 9)), [[3, 9], [5, 10], [7, 9]])


def test_small_nearest_point_queries_before_the_tiles_exist_use_the_plain_boundary():
    from moea_planner.core.world import UNTILED_QUERY_SEGMENTS
    world = World.from_coordinates([[[2, 2], [4, 2], [4, 4], [2, 4]], [[6, 5], [8, 5], [8, 8], [6, 8]]],
                                   bounds=[0, 0, 10, 10])
    rng = np.random.default_rng(0)
    a, b = rng.uniform(0, 10, (2, UNTILED_QUERY_SEGMENTS, 2))
    _, plain = world.critical_points(a, b)
    assert not world.is_cached("tiled_boundary")
    np.testing.assert_allclose(plain, world.segment_clearance(a, b), rtol=1e-12)
    _, tiled = world.critical_points(np.vstack([a, a[:1]]), np.vstack([b, b[:1]]))  # one more
    assert world.is_cached("tiled_boundary")
    np.testing.assert_array_equal(tiled[:-1], plain)


def test_inflation_scales_per_polygon_in_one_batch():
    from shapely.geometry import MultiPolygon, Polygon
    square = box(0, 0, 1, 1)                       # right angles: 4 chords of pi/8 each
    thin = Polygon([(0, 0), (10, 0), (0, 0.5)])     # a 2.86 deg corner: one chord of it
    holed = MultiPolygon([Polygon([(2, 2), (3, 2), (3, 3), (2.5, 3.2)],
                                  [[(2.2, 2.1), (2.8, 2.1), (2.8, 2.5)]]), box(5, 5, 6, 6)])
    batch = world_module._inflation_scales([square, thin, holed])
    alone = [world_module._inflation_scales([p])[0] for p in (square, thin, holed)]
    np.testing.assert_array_equal(batch, alone)
    assert batch[0] == pytest.approx(1 / math.cos(math.pi / 16))
    assert batch[1] > batch[0] and batch[2] > batch[0]
    assert len(world_module._inflation_scales([])) == 0
