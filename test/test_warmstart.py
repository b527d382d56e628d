"""Warm-start repair: an earlier plan's paths mended for a changed map."""
import numpy as np
import pytest

from moea_planner.core import World
from moea_planner.core.warmstart import repair_paths

from core_worlds import independent_path_free


def _box(x0, y0, x1, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def test_a_segment_crossing_a_new_obstacle_goes_round_it():
    before = [np.array([[1.0, 5.0], [19.0, 5.0]]), np.array([[1.0, 5.0], [10.0, 9.0], [19.0, 5.0]])]
    changed = World.from_coordinates([_box(9, 3, 11, 7)], bounds=[0, 0, 20, 10])
    repaired = repair_paths(changed, np.array([1.0, 5.0]), np.array([19.0, 5.0]), before,
                            clearances=[0.5, 0.5])
    assert len(repaired) == 2
    assert all(independent_path_free(changed, p) for p in repaired)
    straight = repaired[0]
    assert len(straight) > 2 and (straight[0] == [1, 5]).all() and (straight[-1] == [19, 5]).all()
    # Round it at the previous clearance where there is room: 0.5 from the box.
    assert changed.segment_clearance(straight[:-1], straight[1:]).min() == pytest.approx(0.5, rel=0.1)
    assert np.array_equal(repaired[1], before[1])          # untouched: still free


def test_re_anchoring_dropping_and_no_way_round():
    wall = World.from_coordinates([_box(9, 0, 11, 10)], bounds=[0, 0, 20, 10])   # splits the map
    path = np.array([[1.0, 5.0], [10.0, 5.0], [19.0, 5.0]])        # its middle point in the wall
    assert repair_paths(wall, np.array([1.0, 5.0]), np.array([19.0, 5.0]), [path]) == []
    free = World.from_coordinates([], bounds=[0, 0, 20, 10])
    moved = repair_paths(free, np.array([1.5, 5.0]), np.array([18.0, 5.0]), [path])
    assert [p.tolist() for p in moved] == [[[1.5, 5.0], [10.0, 5.0], [18.0, 5.0]]]
