"""TiledBoundary: per-tile copies of the boundary, sorted and pruned, give the plain boundary's
nearest points."""
from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import box

from moea_planner.core import World
from moea_planner.core import boundary_tiles
from moea_planner.core.boundary_tiles import TiledBoundary

from core_worlds import random_world


def _plain_nearest(world: World, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nearest points of each segment to the untiled boundary: (N, 2) on the segment,
    (N,) their distance, rounded as World.critical_points rounds it."""
    coords = np.stack([a, b], axis=1)
    lines = shapely.shortest_line(shapely.linestrings(coords), world.boundary)
    ends = shapely.get_coordinates(lines).reshape(-1, 2, 2)
    gap = ends[:, 1] - ends[:, 0]
    return ends[:, 0], np.sqrt(gap[:, 0] * gap[:, 0] + gap[:, 1] * gap[:, 1])


def test_critical_points_equal_the_plain_boundarys_where_one_ring_is_nearest(monkeypatch):
    """The same clearance for every segment (short, long, zero-length, partly outside the
    bounds, crossing obstacles); the same critical point and clearance, bit for bit, wherever
    a single ring holds the minimum."""
    rng = np.random.default_rng(7)
    world = random_world(rng, 14)
    tiled = TiledBoundary(world.boundary, world.bounds)
    assert tiled.tiles == boundary_tiles.MAX_TILES
    a = rng.uniform(-5, 105, (600, 2))
    b = np.vstack([a[:200] + rng.normal(0, 3, (200, 2)),       # short
                   rng.uniform(-5, 105, (300, 2)),             # long, across the map
                   a[500:]])                                   # zero length
    asked = []
    original = TiledBoundary.for_segments
    monkeypatch.setattr(TiledBoundary, "for_segments",
                        lambda self, a, b: asked.append(len(a)) or original(self, a, b))
    crit, clear = world.critical_points(a, b)
    assert asked == [len(a)]                                   # the query went through the tiles
    plain_crit, plain_clear = _plain_nearest(world, a, b)
    assert np.allclose(clear, plain_clear, rtol=1e-12, atol=1e-12)
    rings = np.array(list(world.boundary.geoms), dtype=object)
    per_ring = shapely.distance(shapely.linestrings(np.stack([a, b], axis=1))[:, None],
                                rings[None, :])
    single = (per_ring == per_ring.min(axis=1, keepdims=True)).sum(axis=1) == 1
    assert single.sum() > 0.75 * len(a)        # the others cross two or more rings
    assert np.array_equal(crit[single], plain_crit[single])
    assert np.array_equal(clear[single], plain_clear[single])


def test_a_tie_between_two_rings_keeps_the_clearance():
    """A segment exactly between two obstacles: either critical point is right, both lie
    on the segment at the same distance from the boundary."""
    world = World.from_coordinates([[[2, 2], [3, 2], [3, 8], [2, 8]],
                                    [[7, 2], [8, 2], [8, 8], [7, 8]]], bounds=[0, 0, 10, 10])
    a, b = np.array([[5.0, 3.0]]), np.array([[5.0, 7.0]])
    crit, clear = world.critical_points(a, b)
    assert clear[0] == 2.0
    assert crit[0, 0] == 5.0 and 3.0 <= crit[0, 1] <= 7.0
    assert shapely.distance(shapely.Point(crit[0]), world.boundary) == 2.0


def test_each_copy_holds_every_ring_nearest_first():
    world = random_world(np.random.default_rng(11), 9)
    tiled = TiledBoundary(world.boundary, world.bounds)
    rings = sorted(shapely.to_wkb(g) for g in world.boundary.geoms)
    T = tiled.tiles
    for index in (0, T * T // 2 + 3, T * T - 1):
        copy = tiled.copies[index]
        assert sorted(shapely.to_wkb(g) for g in copy.geoms) == rings
        ix, iy = divmod(index, T)
        centre = shapely.Point(tiled.origin + (np.array([ix, iy]) + 0.5) / tiled.scale)
        distances = shapely.distance(centre, np.array(list(copy.geoms), dtype=object))
        assert np.all(np.diff(distances) >= 0)


def _rings(geometry) -> list[bytes]:
    return [shapely.to_wkb(g) for g in geometry.geoms]


def _is_subsequence(part: list, whole: list) -> bool:
    remaining = iter(whole)
    return all(any(item == other for other in remaining) for item in part)


def test_segments_go_to_the_tile_of_their_midpoint_clipped_to_the_map():
    world = random_world(np.random.default_rng(5), 6)          # bounds 0..100, 16 × 16 tiles
    tiled = TiledBoundary(world.boundary, world.bounds)
    assert tiled.tiles == 16                                    # 6.25 map units per tile
    a = np.array([[1.0, 1.0], [-50.0, 50.0], [99.0, 99.0], [40.0, 60.0], [2.0, 2.0]])
    b = np.array([[3.0, 1.0], [-40.0, 50.0], [140.0, 140.0], [60.0, 40.0], [98.0, 98.0]])
    # midpoints (2, 1), (-45, 50), (119.5, 119.5), (50, 50), (50, 50) -> tiles (0, 0), (0, 8),
    # (15, 15), (8, 8), (8, 8); the second and third lie outside the map and the last is
    # longer than the longest class: those get the tile's whole copy, the others a pruned one.
    chosen = tiled.for_segments(a, b)
    tiles = [0, 8, 255, 136, 136]
    assert [g is tiled.copies[t] for g, t in zip(chosen, tiles)] == [False, True, True, False, True]
    for g, t in zip(chosen, tiles):
        assert _is_subsequence(_rings(g), _rings(tiled.copies[t]))


def test_pruned_copies_keep_the_tile_order_and_drop_most_rings():
    world = random_world(np.random.default_rng(11), 30)
    tiled = TiledBoundary(world.boundary, world.bounds)
    T, C = tiled.tiles, len(tiled.half_lengths)
    assert C == len(boundary_tiles.HALF_LENGTH_CLASSES)
    sizes = []
    for tile in range(T * T):
        whole = _rings(tiled.copies[tile])
        row = tiled.table[tile * (C + 1):(tile + 1) * (C + 1)]
        assert row[-1] is tiled.copies[tile]
        previous = []
        for copy in row:
            rings = _rings(copy)
            assert rings[0] == whole[0]                        # the ring nearest the centre
            assert _is_subsequence(rings, whole)
            assert _is_subsequence(previous, rings)            # classes are nested
            previous = rings
        sizes.append(len(_rings(row[0])))
    assert np.mean(sizes) < 0.5 * len(world.boundary.geoms)    # pruning does prune


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pruned_copies_answer_as_the_whole_copy_bit_for_bit(seed):
    """Segments of every length class, in every tile, some with midpoints outside the map."""
    rng = np.random.default_rng(seed)
    world = random_world(rng, 25)
    tiled = TiledBoundary(world.boundary, world.bounds)
    a = rng.uniform(-5, 105, (3000, 2))
    length = np.exp(rng.uniform(np.log(0.01), np.log(150), 3000))
    angle = rng.uniform(0, 2 * np.pi, 3000)
    b = a + length[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    tile = np.clip(((a + b) * 0.5 - tiled.origin) * tiled.scale, 0, tiled.tiles - 1).astype(int)
    whole = tiled.copies[tile[:, 0] * tiled.tiles + tile[:, 1]]
    chosen = tiled.for_segments(a, b)
    assert sum(g is not w for g, w in zip(chosen, whole)) > len(a) // 2
    assert np.array_equal(shapely.get_coordinates(shapely.shortest_line(lines, chosen)),
                          shapely.get_coordinates(shapely.shortest_line(lines, whole)))


def test_pruned_copies_over_their_budget_are_left_out(monkeypatch):
    world = random_world(np.random.default_rng(3), 8)
    monkeypatch.setattr(boundary_tiles, "MAX_PRUNED_COORDINATES", 0)
    tiled = TiledBoundary(world.boundary, world.bounds)
    assert tiled.tiles == 16 and len(tiled.half_lengths) == 0
    assert all(g is c for g, c in zip(tiled.table, tiled.copies))
    a = np.array([[10.0, 10.0], [50.0, 50.0]])
    assert list(tiled.for_segments(a, a + 1)) == [tiled.copies[1 * 16 + 1], tiled.copies[8 * 16 + 8]]


def test_one_ring_or_too_many_coordinates_leave_the_boundary_as_it_is(monkeypatch):
    empty = World(box(0, 0, 10, 10))                       # the border alone: one ring
    assert TiledBoundary(empty.boundary, empty.bounds).for_segments(
        np.zeros((3, 2)), np.ones((3, 2))) is empty.boundary
    world = random_world(np.random.default_rng(2), 5)
    vertices = int(shapely.get_num_coordinates(world.boundary))
    monkeypatch.setattr(boundary_tiles, "MAX_COORDINATES", 4 * vertices - 1)   # < 2 × 2 copies
    assert TiledBoundary(world.boundary, world.bounds).for_segments(
        np.zeros((3, 2)), np.ones((3, 2))) is world.boundary
    monkeypatch.setattr(boundary_tiles, "MAX_COORDINATES", 9 * vertices)       # 3 × 3 copies
    assert TiledBoundary(world.boundary, world.bounds).tiles == 3


@pytest.mark.parametrize("radius", [0.0, 1.5])
def test_planner_clearances_still_match_a_recomputation(radius):
    """End to end on a multi-ring map: the reported safety equals an independent
    recomputation from the points (the clearance never depends on the tiles)."""
    from moea_planner.core import PlannerConfig, plan
    world = World(box(0, 0, 100, 100), random_world(np.random.default_rng(4), 8).obstacles,
                  robot_radius=radius)
    start, goal = np.array([1.0 + radius * 2, 1.0 + radius * 2]), np.array([98.0 - radius * 2, 98.0 - radius * 2])
    if not (world.is_free(start[None]).all() and world.is_free(goal[None]).all()):
        pytest.skip("random obstacles cover an endpoint")
    result = plan(world, start, goal, PlannerConfig(population_size=12, generations=8), rng=3)
    for path, objectives in zip(result.paths, result.objectives):
        lines = shapely.linestrings(np.stack([path[:-1], path[1:]], axis=1))
        assert -objectives[1] == pytest.approx(shapely.distance(lines, world.boundary).min(), rel=1e-12)
