"""ErosionTimes: an erosion's time predicted from the ones timed before, reserved first."""
import numpy as np
import pytest
import shapely

from moea_planner.core import MaxTime, World, prepare_world
from moea_planner.core import erosion
from moea_planner.core.erosion import (CALIBRATION_DEPTH, PREDICTION_MARGIN, ErosionTimes,
                                       eroded_free_space)
from moea_planner.core.termination import Checkpoint, WouldOverrun


def boxes() -> World:
    return World.from_coordinates([[[2, 2], [4, 2], [4, 4], [2, 4]], [[6, 5], [8, 5], [8, 8], [6, 8]]],
                                  bounds=[0, 0, 10, 10])


def test_erosion_equals_eroding_the_free_space_at_once():
    world = boxes()
    for c in (0.1, 0.5, 1.2):
        ours, direct = eroded_free_space(world, c), world.free.buffer(-c, quad_segs=4)
        assert ours.symmetric_difference(direct).area < 1e-9 * world.free.area


def _staircase(steps: int, x0: float = 1.0, y0: float = 1.0, cell: float = 0.25) -> shapely.Polygon:
    """A rectilinear staircase of ``steps`` columns of cells, with coordinates from integer
    cell indices as an occupancy grid's outline at robot radius 0 has them."""
    columns = shapely.union_all([shapely.box(k, 0, k + 1, k + 1) for k in range(steps)])
    return shapely.transform(columns, lambda xy: np.array([x0, y0]) + xy * cell)


def test_long_rectilinear_obstacles_are_dilated_in_pieces_that_make_them_up():
    stairs = _staircase(30, cell=0.2)                                # 63 vertices, rectilinear
    round_one = shapely.Point(8.5, 2).buffer(1.0, quad_segs=16)      # 65 vertices, not rectilinear
    small = shapely.box(1, 8, 2, 9)
    assert stairs.is_valid and shapely.get_num_coordinates(stairs) > erosion.DILATION_PIECE_VERTICES
    pieces = erosion.dilation_pieces([stairs, round_one, small])
    from_stairs = list(pieces[:-2])
    assert len(from_stairs) >= 2 and pieces[-2] is round_one and pieces[-1] is small
    assert all(shapely.get_num_coordinates(p) <= erosion.DILATION_PIECE_VERTICES for p in from_stairs)
    assert shapely.union_all(from_stairs).symmetric_difference(stairs).area <= 1e-12 * stairs.area
    # Below a rectangle's vertices the cutting stops at rectangles or at a bounded depth.
    tiny = erosion.dilation_pieces([stairs], max_vertices=4)
    assert len(from_stairs) < len(tiny) <= 2 ** erosion._MAX_CUT_DEPTH
    assert shapely.union_all(tiny).symmetric_difference(stairs).area <= 1e-12 * stairs.area


def test_erosion_in_pieces_is_the_free_space_eroded_at_once():
    world = World(shapely.box(0, 0, 10, 10), [_staircase(30, cell=0.2), shapely.box(1, 8, 2, 9)])
    assert erosion.dilation_pieces(world.obstacles).size > 2
    for c in (0.1, 0.5, 1.2):
        ours, direct = eroded_free_space(world, c), world.free.buffer(-c, quad_segs=4)
        # Both approximate the arcs by chords of pi/8, here and there by other ones: they
        # differ by less than the arcs' sagitta along the eroded boundary.
        sagitta = c * (1 - np.cos(np.pi / 16))
        assert ours.symmetric_difference(direct).area <= sagitta * direct.boundary.length
        assert ours.area == pytest.approx(direct.area, rel=1e-3)


def test_pieces_of_random_grid_obstacles_make_them_up_holes_included():
    # Occupancy grids at robot radius 0: obstacles with holes, notches and cells touching at
    # corners. Every obstacle's pieces cover exactly it, and the erosion matches.
    from moea_planner.core.occupancy import grid_world
    rng = np.random.default_rng(7)
    for density in (0.35, 0.55):
        cells = np.where(rng.random((48, 48)) < density, 100, 0).astype(np.int8)
        cells[20:28, 20:28] = 0                                     # a free hole in a blob
        cells[18:30, 18] = cells[18:30, 29] = cells[18, 18:30] = cells[29, 18:30] = 100
        world = grid_world(cells, 0.1)
        pieces = erosion.dilation_pieces(world.obstacles)
        assert len(pieces) > len(world.obstacles)
        for obstacle in world.obstacles:
            mine = [p for p in pieces if p.intersects(obstacle.representative_point())
                    or obstacle.contains(p.representative_point())]
            assert shapely.union_all(mine).symmetric_difference(obstacle).area <= 1e-12 * obstacle.area
        assert float(np.sum(shapely.area(pieces))) == pytest.approx(
            float(np.sum(shapely.area(np.array(world.obstacles, dtype=object)))), rel=1e-12)
        ours, direct = eroded_free_space(world, 0.25), world.free.buffer(-0.25, quad_segs=4)
        assert ours.symmetric_difference(direct).area <= 0.25 * (1 - np.cos(np.pi / 16)) * direct.boundary.length


def test_prediction_scales_the_deepest_shallower_erosion_and_is_capped_by_a_deeper_one():
    times = ErosionTimes(boxes(), 4)
    with pytest.raises(RuntimeError, match="calibrate"):
        times.predict(1.0)
    times._depths, times._seconds = [0.5, 2.0], [0.010, 0.030]
    assert times.predict(1.0) == pytest.approx(PREDICTION_MARGIN * 0.020)     # 0.010 * 1/0.5
    assert times.predict(1.8) == pytest.approx(PREDICTION_MARGIN * 0.030)     # capped by 2.0's
    assert times.predict(0.25) == pytest.approx(PREDICTION_MARGIN * 0.010)    # only deeper ones
    assert times.predict(4.0) == pytest.approx(PREDICTION_MARGIN * 0.060)


def test_erode_calibrates_once_records_every_depth_and_lives_in_the_world():
    world = boxes()
    times = ErosionTimes.of(world)
    assert ErosionTimes.of(world) is times and ErosionTimes.of(world, 16) is not times
    times.erode(1.0)
    assert len(times) == 2 and times._depths == sorted([CALIBRATION_DEPTH * 10, 1.0])
    times.erode(1.0)
    assert len(times) == 2
    assert all(s > 0 for s in times._seconds)


def test_an_erosion_predicted_to_overrun_the_budget_is_refused_before_it_starts(monkeypatch):
    world = boxes()
    times = ErosionTimes.of(world)
    times._depths, times._seconds = [0.2], [0.4]           # a slow map: 0.4 s at 0.2
    now = [0.0]
    budget = MaxTime(1.0, clock=lambda: now[0])
    budget.start()
    started = []
    monkeypatch.setattr(erosion, "eroded_free_space", lambda *a: started.append(a) or shapely.Point())
    times.erode(0.2, Checkpoint(budget))                    # 0.6 s predicted, 1 s left
    assert len(started) == 1
    with pytest.raises(WouldOverrun) as info:               # 1.2 s predicted at 0.4
        times.erode(0.4, Checkpoint(budget))
    assert info.value.needed == pytest.approx(PREDICTION_MARGIN * 0.8) and len(started) == 1


def test_preparation_calibrates_the_world_a_plan_will_erode():
    world = boxes()
    done = prepare_world(world)
    assert "erosion timing" in done.seconds and len(ErosionTimes.of(world)) == 1
    assert np.isfinite(ErosionTimes.of(world).predict(3.0))
