"""Occupancy grid -> polygon conversion: oracle tests against a slow obvious union of boxes."""
import math

import numpy as np
import pytest
import shapely
from scipy import ndimage
from shapely import affinity
from shapely.geometry import Point, box

from moea_planner.core import NoValidPathError, PlannerConfig, occupancy, plan
from moea_planner.core.errors import InvalidMapError
from moea_planner.core.occupancy import grid_world, occupancy_to_polygons


def slow_union(occupied, resolution=1.0, origin=(0.0, 0.0)):
    """The obvious version: one shapely box per occupied cell, all unioned."""
    r, c = np.nonzero(occupied)
    x0, y0 = origin
    boxes = shapely.box(x0 + c * resolution, y0 + r * resolution,
                        x0 + (c + 1) * resolution, y0 + (r + 1) * resolution)
    return shapely.union_all(boxes)


def check_against_oracle(occupied, resolution=1.0, origin=(0.0, 0.0)):
    polygons = occupancy_to_polygons(occupied, resolution, origin)
    cell_area = resolution * resolution
    for p in polygons:
        assert p.geom_type == "Polygon"
        assert p.is_valid, shapely.is_valid_reason(p)
    # Interiors pairwise disjoint: the areas add up to the occupied area exactly.
    assert sum(p.area for p in polygons) == pytest.approx(occupied.sum() * cell_area, abs=1e-9)
    union = shapely.union_all(polygons) if polygons else shapely.Polygon()
    reference = slow_union(occupied, resolution, origin)
    assert union.symmetric_difference(reference).area == pytest.approx(0.0, abs=1e-9 * max(1.0, cell_area))
    # One polygon per 4-connected group of occupied cells.
    assert len(polygons) == ndimage.label(occupied)[1]
    return polygons


@pytest.mark.parametrize("seed", range(8))
def test_random_grids_match_the_union_of_cell_boxes(seed):
    rng = np.random.default_rng(seed)
    for _ in range(60):
        h, w = rng.integers(1, 25, size=2)
        occupied = rng.random((h, w)) < rng.uniform(0.05, 0.95)
        check_against_oracle(occupied)


@pytest.mark.parametrize("seed", range(3))
def test_random_blobs_with_placement_match_the_oracle(seed):
    rng = np.random.default_rng(100 + seed)
    noise = ndimage.gaussian_filter(rng.random((70, 90)), 2.0)
    occupied = noise > np.quantile(noise, 0.6)
    check_against_oracle(occupied, resolution=0.05, origin=(-1.25, 3.5))


def test_pinch_fallback_gives_the_same_geometry(monkeypatch):
    # With no bulk rounds every pinched ring is split one saddle at a time.
    rng = np.random.default_rng(7)
    grids = [rng.random(rng.integers(3, 30, size=2)) < 0.5 for _ in range(40)]
    bulk = [occupancy_to_polygons(g, 1.0) for g in grids]
    monkeypatch.setattr(occupancy, "_BULK_SWITCH_ROUNDS", 0)
    calls = []
    original = occupancy._cycles
    monkeypatch.setattr(occupancy, "_cycles", lambda s: calls.append(1) or original(s))
    for g, expected in zip(grids, bulk):
        got = check_against_oracle(g)
        assert len(got) == len(expected)
        if expected:
            difference = shapely.union_all(got).symmetric_difference(shapely.union_all(expected))
            assert difference.area == 0.0
    assert len(calls) > len(grids)                     # some rings were pinched and split


def test_single_cell_and_rectangle_have_only_corner_vertices():
    (cell,) = occupancy_to_polygons(np.array([[True]]), 1.0)
    assert cell.equals(box(0, 0, 1, 1))
    grid = np.zeros((5, 7), dtype=bool)
    grid[1:4, 2:7] = True
    (rect,) = occupancy_to_polygons(grid, 1.0)
    assert len(rect.exterior.coords) == 5          # 4 corners + closing point: collinear edges merged
    assert rect.equals(box(2, 1, 7, 4))


def test_enclosed_free_cells_become_holes():
    grid = np.ones((3, 3), dtype=bool)
    grid[1, 1] = False
    (ring,) = check_against_oracle(grid)
    assert len(ring.interiors) == 1
    assert shapely.Polygon(ring.interiors[0]).equals(box(1, 1, 2, 2))
    assert not ring.contains(Point(1.5, 1.5))


def test_diagonal_cells_are_separate_polygons_touching_at_a_point():
    grid = np.array([[True, False], [False, True]])
    polygons = check_against_oracle(grid)
    assert len(polygons) == 2
    assert polygons[0].intersection(polygons[1]).equals(Point(1, 1))


def test_hole_touching_the_exterior_at_a_corner_is_a_valid_hole():
    # Free centre (1, 1) touches the free outside cell (0, 2) at the corner (x=2, y=1).
    grid = np.ones((3, 3), dtype=bool)
    grid[1, 1] = grid[0, 2] = False
    (polygon,) = check_against_oracle(grid)
    assert len(polygon.interiors) == 1
    assert polygon.area == 7.0


def test_two_holes_touching_at_a_corner():
    grid = np.ones((4, 4), dtype=bool)
    grid[1, 1] = grid[2, 2] = False
    (polygon,) = check_against_oracle(grid)
    assert len(polygon.interiors) == 2


def test_islands_in_holes_and_checkerboards():
    grid = np.ones((9, 9), dtype=bool)
    grid[1:8, 1:8] = False
    grid[3:6, 3:6] = True                            # an island inside the hole
    polygons = check_against_oracle(grid)
    assert sorted(len(p.interiors) for p in polygons) == [0, 1]
    board = np.add.outer(np.arange(12), np.arange(12)) % 2 == 0
    check_against_oracle(board)
    framed = np.ones((16, 16), dtype=bool)
    framed[2:-2, 2:-2] = board
    check_against_oracle(framed)
    framed[2:-2, 2:-2] = ~board
    check_against_oracle(framed)


def test_row_zero_is_the_bottom_and_origin_resolution_place_cells():
    grid = np.zeros((3, 4), dtype=bool)
    grid[0, 3] = True                                 # bottom-right cell
    (p,) = occupancy_to_polygons(grid, 0.05, (-2.0, 3.0))
    assert p.equals(box(-2.0 + 3 * 0.05, 3.0, -2.0 + 4 * 0.05, 3.0 + 0.05))
    assert occupancy_to_polygons(np.zeros((3, 4), dtype=bool), 0.05) == []
    (full,) = occupancy_to_polygons(np.ones((3, 4), dtype=bool), 0.5, (1.0, 1.0))
    assert full.equals(box(1.0, 1.0, 3.0, 2.5))


def test_yaw_rotates_the_grid_about_the_origin():
    rng = np.random.default_rng(3)
    grid = rng.random((12, 15)) < 0.4
    yaw = math.radians(30.0)
    plain = shapely.union_all(occupancy_to_polygons(grid, 0.1, (1.0, -2.0)))
    rotated = shapely.union_all(occupancy_to_polygons(grid, 0.1, (1.0, -2.0), yaw=yaw))
    expected = affinity.rotate(plain, yaw, origin=(1.0, -2.0), use_radians=True)
    assert rotated.symmetric_difference(expected).area == pytest.approx(0.0, abs=1e-9)
    world = grid_world(np.zeros((10, 20), dtype=np.int8), 0.1, (1.0, 0.0), yaw=math.pi / 2)
    assert world.bounds == pytest.approx((0.0, 0.0, 1.0, 2.0))


@pytest.mark.parametrize("grid, match", [
    (np.zeros(5, dtype=bool), "2-D"),
    (np.zeros((2, 2, 2), dtype=bool), "2-D"),
    (np.zeros((3, 3), dtype=np.int8), "bool grid"),
])
def test_polygons_reject_bad_grids(grid, match):
    with pytest.raises(InvalidMapError, match=match):
        occupancy_to_polygons(grid, 1.0)


@pytest.mark.parametrize("resolution, origin, yaw, match", [
    (0.0, (0, 0), 0.0, "resolution must be a finite number > 0, got 0.0"),
    (-0.05, (0, 0), 0.0, "resolution must be a finite number > 0"),
    (math.nan, (0, 0), 0.0, "resolution must be a finite number > 0, got nan"),
    (math.inf, (0, 0), 0.0, "resolution must be a finite"),
    ("0.05", (0, 0), 0.0, "resolution must be a number"),
    (True, (0, 0), 0.0, "resolution must be a number"),
    (0.05, (math.nan, 0), 0.0, "origin must be finite"),
    (0.05, (0, 0, 0), 0.0, r"origin must be \(x0, y0\)"),
    (0.05, ("a", 0), 0.0, "origin must be"),
    (0.05, (0, 0), math.nan, "yaw must be a finite number"),
])
def test_bad_placement_is_rejected(resolution, origin, yaw, match):
    grid = np.zeros((2, 2), dtype=bool)
    with pytest.raises(InvalidMapError, match=match):
        occupancy_to_polygons(grid, resolution, origin, yaw=yaw)
    with pytest.raises(InvalidMapError, match=match):
        grid_world(grid.astype(np.int8), resolution, origin, yaw=yaw)


def test_grid_world_border_thresholds_and_unknown():
    data = np.zeros((4, 6), dtype=np.int8)
    data[0, 0] = 64                                   # below the default threshold: free
    data[1, 1] = 65                                   # at the threshold: obstacle
    data[2, 2] = 100
    data[3, 5] = -1
    world = grid_world(data, 0.5, (-1.0, 2.0))
    assert world.bounds == (-1.0, 2.0, 2.0, 4.0)

    def centre(r, c):
        return (-1.0 + (c + 0.5) * 0.5, 2.0 + (r + 0.5) * 0.5)

    free = world.is_free(np.array([centre(0, 0), centre(1, 1), centre(2, 2), centre(3, 5)]))
    assert free.tolist() == [True, False, False, False]
    open_unknown = grid_world(data, 0.5, (-1.0, 2.0), unknown_is_obstacle=False)
    assert open_unknown.is_free(np.array([centre(3, 5)])).tolist() == [True]
    strict = grid_world(data, 0.5, (-1.0, 2.0), occupied_threshold=100)
    assert strict.is_free(np.array([centre(1, 1), centre(2, 2)])).tolist() == [True, False]


def test_grid_world_robot_radius_inflates_cells():
    data = np.zeros((20, 20), dtype=np.int8)
    data[10, 10] = 100
    plain = grid_world(data, 0.1)
    inflated = grid_world(data, 0.1, robot_radius=0.2)
    probe = np.array([[1.2, 1.05]])                   # 0.1 m right of the cell's edge
    assert plain.is_free(probe).all() and not inflated.is_free(probe).any()
    assert inflated.robot_radius == 0.2
    assert inflated.free.area < plain.free.area


@pytest.mark.parametrize("seed", range(4))
def test_simplified_inflated_obstacles_contain_the_inflated_cells_within_the_bound(seed):
    """Simplification may only grow an inflated obstacle, by at most SIMPLIFY_CELLS of a cell,
    and shrink the border by at most as much; it drops vertices; paths planned on it clear
    every occupied cell by the robot radius (checked against the raw cells)."""
    rng = np.random.default_rng(40 + seed)
    data = np.where(ndimage.binary_opening(rng.random((40, 60)) < 0.3), 100, 0).astype(np.int8)
    data[:12, :12] = data[-12:, -12:] = 0               # room for start and goal
    resolution, radius = 0.05, 0.12
    exact = grid_world(data, resolution, robot_radius=radius, simplify=False)
    simple = grid_world(data, resolution, robot_radius=radius, simplify=True)
    growth = occupancy.SIMPLIFY_CELLS * resolution
    assert simple.simplify == growth and exact.simplify == 0.0
    assert len(simple.obstacles) == len(exact.obstacles)
    for small, big in zip(exact.obstacles, simple.obstacles):
        assert big.covers(small)
        assert small.buffer(growth * 1.000001, quad_segs=16).covers(big)
    assert exact.border.covers(simple.border)
    assert simple.border.buffer(growth * 1.000001, quad_segs=16).covers(exact.border)
    assert shapely.get_num_coordinates(simple.free) < shapely.get_num_coordinates(exact.free)
    cells = shapely.union_all(occupancy_to_polygons(data >= 65, resolution))
    start, goal = (0.3, 0.3), (2.7, 1.7)
    try:
        result = plan(simple, start, goal, PlannerConfig(population_size=12, generations=3), rng=0)
    except NoValidPathError:
        pytest.skip("the random grid separates start and goal")
    for path in result.paths:
        line = shapely.LineString(path)
        assert line.distance(cells) >= radius - 1e-9
        assert box(radius, radius, 3.0 - radius, 2.0 - radius).covers(line)


@pytest.mark.parametrize("data, kwargs, match", [
    (np.zeros(4, dtype=np.int8), {}, "2-D"),
    (np.zeros((0, 3), dtype=np.int8), {}, "non-empty 2-D"),
    (np.zeros((2, 2)), {}, "must be integers"),
    (np.array([[0, 101]], dtype=np.int16), {}, "value 101 at row 0, column 1 is outside -1..100"),
    (np.array([[0, -2]]), {}, "value -2 at row 0, column 1"),
    (np.array([[0, 255]], dtype=np.uint8), {}, "read as uint8"),
    (np.zeros((2, 2), dtype=np.int8), {"occupied_threshold": 0}, "occupied_threshold must be an integer in 1..100"),
    (np.zeros((2, 2), dtype=np.int8), {"occupied_threshold": 101}, "occupied_threshold"),
    (np.zeros((2, 2), dtype=np.int8), {"occupied_threshold": 65.0}, "occupied_threshold"),
    (np.zeros((2, 2), dtype=np.int8), {"unknown_is_obstacle": "yes"}, "unknown_is_obstacle must be a bool"),
    (np.full((2, 2), 100, dtype=np.int8), {}, "every cell of the 2x2 grid is an obstacle"),
    (np.full((2, 2), -1, dtype=np.int8), {}, "unknown_is_obstacle=True"),
    (np.zeros((2, 2), dtype=np.int8), {"robot_radius": -1.0}, "robot_radius"),
    (np.zeros((2, 2), dtype=np.int8), {"robot_radius": 5.0}, "no free space"),
])
def test_grid_world_rejects_bad_input(data, kwargs, match):
    with pytest.raises(InvalidMapError, match=match):
        grid_world(data, 0.1, **kwargs)
