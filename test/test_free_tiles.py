"""FreeSpaceTiles: per-tile copies of the free space holding only nearby rings answer the
"segment in free space" test exactly as the whole free space does."""
from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from moea_planner.core import World
from moea_planner.core import core_raster, free_tiles
from moea_planner.core import world as world_module
from moea_planner.core.free_tiles import FreeSpaceTiles

_COVERED = "******FF*"


def _segments(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return shapely.linestrings(np.stack([a, b], axis=1))


def _many_obstacle_world() -> World:
    """Random obstacles, plus the cases the ring selection must get right: an obstacle with a
    hole holding an island of free space (a polygon nested in a hole), two obstacles meeting
    at a point (the free space pinches there) and one touching the border (a dent in the
    outer ring)."""
    rng = np.random.default_rng(11)
    small = [shapely.MultiPoint(c + rng.normal(0, 1.2, (5, 2))).convex_hull
             for c in rng.uniform(5, 95, (150, 2))]
    ring = box(40, 40, 60, 60).difference(box(45, 45, 55, 55))
    special = [ring, Polygon([(70, 5), (75, 10), (80, 5)]), Polygon([(75, 10), (70, 15), (80, 15)]),
               box(0, 90, 8, 100)]
    return World(box(0, 0, 100, 100), small + special)


def _test_segments(world: World, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Segments from boundary vertices (the queries the tiles serve: to other vertices,
    short hops, along edges) and between random points, short and long."""
    vertices = shapely.get_coordinates(world.boundary)
    i = rng.integers(0, len(vertices), 3000)
    a = np.vstack([vertices[i[:1000]], vertices[i[1000:2000]], vertices[:-1],
                   rng.uniform(-2, 102, (1000, 2))])
    b = np.vstack([vertices[i[1000:2000]][rng.permutation(1000)],
                   vertices[i[1000:2000]] + rng.normal(0, 2, (1000, 2)), vertices[1:],
                   a[-1000:] + rng.normal(0, 4, (1000, 2))])
    special = np.array([[[70, 10], [80, 10]], [[72, 10], [78, 10]], [[75, 10], [75, 5]],
                        [[44, 50], [46, 50]], [[45, 45], [55, 55]], [[46, 46], [54, 54]],
                        [[8, 92], [8, 98]], [[8, 90], [12, 86]]], float)
    return np.vstack([a, special[:, 0]]), np.vstack([b, special[:, 1]])


def test_tile_copies_answer_as_the_whole_free_space():
    world = _many_obstacle_world()
    assert len(world.components) >= 2                  # the island, and the pinched halves
    tiles = FreeSpaceTiles(world.components, world.free.bounds)
    assert [grid.tiles for grid in tiles.levels] == [16, 8, 4]
    for grid in tiles.levels[:2]:
        assert (grid.copies != None).all()              # noqa: E711
    rng = np.random.default_rng(3)
    a, b = _test_segments(world, rng)
    lines = _segments(a, b)
    expected = shapely.covers(world.free, lines)
    assert 0.2 < expected.mean() < 0.8
    local = tiles.for_segments(a, b)
    served = local != None                              # noqa: E711
    assert served.mean() > 0.5
    assert np.array_equal(shapely.relate_pattern(local[served], lines[served], _COVERED),
                          expected[served])
    assert np.array_equal(shapely.covers(local[served], lines[served]), expected[served])
    # The copies are smaller than the free space: that is their point.
    for grid in tiles.levels:
        counts = shapely.get_num_coordinates(grid.copies)
        assert counts.max() <= 0.25 * shapely.get_num_coordinates(world.free)


def test_a_segment_is_served_only_inside_its_tile():
    world = _many_obstacle_world()
    tiles = FreeSpaceTiles(world.components, world.free.bounds, levels=(8,))   # cells of 12.5
    (grid,) = tiles.levels
    assert (grid.copies != None).all()                  # noqa: E711
    a = np.array([[2.0, 2], [2, 2], [2, 2], [5, 10], [-1, 50], [-20, 50], [99, 99], [100, 3]])
    b = np.array([[8.0, 8], [18, 2], [20, 2], [5, -8], [3, 50], [-10, 50], [101, 99], [100, 9]])
    served = tiles.for_segments(a, b)
    # Tile (0, 0) spans [-6.25, 18.75]²: the segments within it are served, those leaving it
    # not; segments with their midpoint on the bounds' upper edge by the last tile; a segment
    # far outside by none.
    np.testing.assert_array_equal(served != None,      # noqa: E711
                                  [True, True, False, False, True, False, True, True])
    assert served[0] is grid.copies[0] and served[-1] is grid.copies[7 * 8]
    # A segment too long for the fine tiles is served by a coarser level.
    two = FreeSpaceTiles(world.components, world.free.bounds, levels=(8, 4))
    assert two.for_segments(a[2:3], b[2:3])[0] is two.levels[1].copies[0]


def test_a_long_outer_wall_keeps_no_copies():
    """An occupancy grid's obstacles merge with its walls into one long outer ring that every
    tile would have to hold: no tile keeps a copy, every segment gets the free space."""
    teeth = [box(x, 0, x + 0.5, 3) for x in np.arange(0.5, 99, 1.0)]
    world = World(box(0, 0, 100, 10), teeth)
    tiles = FreeSpaceTiles(world.components, world.free.bounds)
    assert tiles.levels == []
    assert (tiles.for_segments(np.array([[1.0, 5]]), np.array([[2.0, 5]])) == None).all()   # noqa: E711


def test_a_level_too_large_for_memory_is_left_out(monkeypatch):
    world = _many_obstacle_world()
    sizes = [int(shapely.get_num_coordinates(grid.copies).sum())
             for grid in FreeSpaceTiles(world.components, world.free.bounds).levels]
    monkeypatch.setattr(free_tiles, "MAX_LEVEL_COORDINATES", sizes[0] - 1)
    kept = FreeSpaceTiles(world.components, world.free.bounds).levels
    assert [grid.tiles for grid in kept] == [8, 4] and sizes[1] < sizes[0]


def test_dense_worlds_route_vertex_segments_through_the_tiles(monkeypatch):
    """World._covered_dense on a map that counts as dense: the tile copies decide the segments
    from vertices that fit a tile, and every answer is covers'."""
    monkeypatch.setattr(core_raster, "MIN_VERTICES_PER_CELL", 0.0)
    world = _many_obstacle_world()
    a, b = _test_segments(world, np.random.default_rng(4))
    expected = shapely.covers(world.free, _segments(a, b))
    asked = []
    original = FreeSpaceTiles.for_segments
    monkeypatch.setattr(FreeSpaceTiles, "for_segments",
                        lambda self, a, b: asked.append(len(a)) or original(self, a, b))
    for relate_ng in (True, False):
        monkeypatch.setattr(world_module, "_RELATE_NG", relate_ng)
        assert np.array_equal(world.segments_free(a, b), expected)
        assert np.array_equal(world.chords_free(a, b), expected)
    assert asked and sum(asked) > 3000


def test_a_segment_with_a_non_finite_end_gets_no_copy():
    """NaN or infinite ends (a caller's bad point) are served by no tile, without a warning
    from the index arithmetic."""
    world = _many_obstacle_world()
    tiles = FreeSpaceTiles(world.components, world.free.bounds)
    vertex = shapely.get_coordinates(world.boundary)[5]
    a = np.array([vertex, vertex, vertex, [np.nan, 3.0], [np.inf, 1.0]])
    b = np.array([[np.nan, 1.0], [np.inf, 2.0], [-np.inf, -np.inf], vertex, [-np.inf, 1.0]])
    assert (tiles.for_segments(a, b) == None).all()     # noqa: E711
