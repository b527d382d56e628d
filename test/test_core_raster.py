"""The raster of cells inside the obstacle core: it only ever rejects blocked segments, so
World's segment predicates answer exactly what Shapely's ``covers`` does."""
from __future__ import annotations

import numpy as np
import pytest
import shapely
from core_worlds import REPO

from moea_planner.core import World
from moea_planner.core import core_raster as raster_module
from moea_planner.core import world as world_module
from moea_planner.core.core_raster import CoreRaster
from moea_planner.maps import load_map


def _office(radius: float) -> World:
    return load_map(REPO / "moea_planner" / "data" / "office.yaml", robot_radius=radius).world


def _cell_boxes(raster: CoreRaster) -> np.ndarray:
    i, j = np.nonzero(raster.inside)
    lo = raster.origin + raster.cell * np.column_stack([i, j])
    return shapely.box(lo[:, 0], lo[:, 1], lo[:, 0] + raster.cell, lo[:, 1] + raster.cell)


def _hugging_segments(world: World, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Random segments, plus segments between vertices of the free space's boundary (along
    its edges, through its corners: where ``covers`` is decided by touching), plus those
    vertices moved by ±1 ulp-scale amounts, (n·3, 2) each."""
    x0, y0, x1, y1 = world.bounds
    a = rng.uniform((x0, y0), (x1, y1), (n, 2))
    b = a + rng.normal(0, 0.2 * (x1 - x0), (n, 2))
    vertices = shapely.get_coordinates(world.boundary)
    k = rng.integers(0, len(vertices) - 1, n)
    step = rng.integers(1, 40, n)
    va, vb = vertices[k], vertices[np.minimum(k + step, len(vertices) - 1)]
    nudge = rng.choice([-1e-12, 0.0, 1e-12], (n, 2))
    return np.vstack([a, va, va + nudge]), np.vstack([b, vb, vb - nudge])


@pytest.fixture
def any_density(monkeypatch):
    """Every map gets a raster (the bundled office map's outlines, 0.009 vertices per cell,
    are below the default density)."""
    monkeypatch.setattr(raster_module, "MIN_VERTICES_PER_CELL", 0.0)


@pytest.mark.parametrize("radius", [0.0, 0.2])
def test_every_certified_cell_lies_inside_the_obstacles(radius, any_density):
    world = _office(radius)
    raster = world._core_raster()
    boxes = _cell_boxes(raster)
    assert raster.certifies and len(boxes) > 1000
    assert not shapely.intersects(world.free, boxes).any()
    # ... and at least a hair inside them: every box's distance to the free space is positive.
    assert shapely.distance(world.free, boxes).min() > 0


def test_blocks_certify_the_same_cells_as_single_cells(any_density, monkeypatch):
    world = _office(0.2)
    core = world._obstacle_core()
    by_blocks = CoreRaster(core, world.free.bounds, 0).inside
    monkeypatch.setattr(raster_module, "BLOCK", 1)
    np.testing.assert_array_equal(CoreRaster(core, world.free.bounds, 0).inside, by_blocks)


@pytest.mark.parametrize("density", [0.0, raster_module.MIN_VERTICES_PER_CELL])
@pytest.mark.parametrize("radius", [0.0, 0.2])
def test_segment_predicates_equal_covers_on_an_occupancy_grid(radius, density, monkeypatch):
    """With the raster (density 0) and without (the default, for this map)."""
    monkeypatch.setattr(raster_module, "MIN_VERTICES_PER_CELL", density)
    world = _office(radius)
    raster = world._core_raster()
    assert raster.certifies == (density == 0)
    rng = np.random.default_rng(7)
    a, b = _hugging_segments(world, rng, 3000)
    expected = shapely.covers(world.free, shapely.linestrings(np.stack([a, b], axis=1)))
    assert 0.05 < expected.mean() < 0.95
    screened = raster.blocked(a, b)
    assert (screened.sum() > 500) == raster.certifies and not (screened & expected).any()
    assert np.array_equal(world.segments_free(a, b), expected)
    assert np.array_equal(world.chords_free(a, b), expected)


def test_a_chord_through_a_thick_obstacle_is_rejected_by_the_raster(any_density):
    world = World.from_coordinates([[[3, 3], [7, 3], [7, 7], [3, 7]]], bounds=[0, 0, 10, 10])
    raster = world._core_raster()
    a, b = np.array([[1.0, 5.0], [1.0, 1.0]]), np.array([[9.0, 5.0], [9.0, 1.0]])
    np.testing.assert_array_equal(raster.blocked(a, b), [True, False])
    # An edge of the obstacle itself is free, and its raster sample says nothing about it.
    assert not raster.blocked(np.array([[3.0, 3.0]]), np.array([[7.0, 3.0]]))[0]
    assert world.segments_free(np.array([[3.0, 3.0]]), np.array([[7.0, 3.0]]))[0]


def test_without_a_core_the_raster_certifies_nothing(any_density, monkeypatch):
    """A free space above the core's vertex limit has no core: the raster is empty and the
    predicates fall back on covers for everything."""
    monkeypatch.setattr(world_module, "_CORE_MAX_VERTICES", 0)
    world = _office(0.2)
    raster = world._core_raster()
    assert not raster.certifies and not raster.inside.any()
    rng = np.random.default_rng(1)
    a, b = _hugging_segments(world, rng, 300)
    assert not raster.blocked(a, b).any()
    expected = shapely.covers(world.free, shapely.linestrings(np.stack([a, b], axis=1)))
    assert np.array_equal(world.chords_free(a, b), expected)
    assert np.array_equal(world.segments_free(a, b), expected)


def test_a_raster_that_certifies_almost_nothing_is_not_used(monkeypatch):
    # Walls one grid cell thick, raster cells three grid cells wide: no raster cell fits in
    # a wall, so the raster is not sampled; the boundary is still dense, so vertex segments
    # still take the relate route. The answers stay those of covers.
    from moea_planner.core.occupancy import grid_world
    cells = np.zeros((300, 768), np.int8)
    cells[10:290:6, 5:760] = 100                  # dashed one-cell walls: many vertices
    cells[10:290:6, 5:760:9] = 0
    cells[100:108, 300:308] = 100                 # one block holds a few raster cells
    world = grid_world(cells, 0.05)
    raster = world._core_raster()
    assert raster.dense and raster.inside.any() and not raster.certifies
    assert raster.cell > 2.5 * 0.05
    relate_calls = []
    real_relate = shapely.relate_pattern
    monkeypatch.setattr(shapely, "relate_pattern",
                        lambda *args: relate_calls.append(1) or real_relate(*args))
    rng = np.random.default_rng(2)
    a, b = _hugging_segments(world, rng, 300)
    expected = shapely.covers(world.free, shapely.linestrings(np.stack([a, b], axis=1)))
    assert np.array_equal(world.chords_free(a, b), expected)
    assert np.array_equal(world.segments_free(a, b), expected)
    assert relate_calls or not world_module._RELATE_NG


def test_only_dense_boundaries_get_a_raster():
    world = World.from_coordinates([[[3, 3], [7, 3], [7, 7], [3, 7]]], bounds=[0, 0, 8, 8])
    assert not world._core_raster().certifies          # 5 + 5 vertices for 65 536 cells
    core = world._obstacle_core()
    assert CoreRaster(core, world.free.bounds, boundary_vertices=10_000).certifies
    assert not CoreRaster(core, world.free.bounds, boundary_vertices=1_000).certifies


def test_only_long_segments_are_screened(monkeypatch):
    monkeypatch.setattr(raster_module, "SCREEN_MIN_CELLS", 4)
    world = World.from_coordinates([[[3, 3], [7, 3], [7, 7], [3, 7]]], bounds=[0, 0, 8, 8])
    raster = CoreRaster(world._obstacle_core(), (0, 0, 8, 8), 10_000)    # 4 cells = 0.125
    a = np.zeros((2, 2))
    b = np.array([[0.1, 0.05], [0.0, 0.2]])
    np.testing.assert_array_equal(raster.worth_screening(a, b), [False, True])
