"""Warm-start repair: an earlier plan's paths mended for a changed map."""
import numpy as np
import pytest

from moea_planner.core import World, warmstart
from moea_planner.core.objectives import turning_angles
from moea_planner.core.warmstart import DETOUR_REACH, cut_corners, repair_paths

from core_worlds import independent_clearance, independent_path_free, random_world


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
    # Round it grown by the previous clearance where there is room (0.5 from the box); the
    # cut corners (and the buffer's chords) come closer by less than a fifth of it.
    assert 0.4 <= independent_clearance(changed, straight) <= 0.5 + 1e-9
    assert np.array_equal(repaired[1], before[1])          # untouched: still free


def test_a_detour_leaves_the_old_line_early_and_turns_gently():
    """A straight path of unit steps through a new box: the detour starts DETOUR_REACH
    points before the colliding segment and rejoins as many after, and its corners are cut."""
    straight = np.column_stack([np.arange(1.0, 20.0), np.full(19, 5.0)])
    changed = World.from_coordinates([_box(9.5, 4, 10.5, 6)], bounds=[0, 0, 20, 10])
    [path] = repair_paths(changed, straight[0], straight[-1], [straight], clearances=[0.5])
    assert independent_path_free(changed, path)
    reach = DETOUR_REACH[0]
    # (10, 5) lies in the box and is dropped, so the segment (9, 5) -> (11, 5) collides; the
    # detour runs from x = 9 - reach to 11 + reach, and the corners there are cut too, so
    # the old points from x = 9 - reach + 1 ... 11 + reach - 1 are gone and those up to one
    # beyond the detour's ends kept.
    on_line = path[path[:, 1] == 5.0][:, 0]
    assert not np.any((on_line > 9 - reach) & (on_line < 11 + reach))
    assert {8.0 - reach, 12.0 + reach} <= set(on_line.tolist())
    # A hull corner turns by tens of degrees; after the cuts no turn exceeds 10 degrees.
    assert turning_angles(path).max() < 10.0


def test_corner_cutting_halves_each_turn_on_the_edges():
    points = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 1.0], [8.0, 1.0]])
    cut = cut_corners(points)
    assert len(cut) == 2 * len(points) - 2
    assert (cut[0] == points[0]).all() and (cut[-1] == points[-1]).all()
    # A quarter of the shorter edge (1) from each corner, on the edges.
    assert cut[1:5].tolist() == [[3.75, 0.0], [4.0, 0.25], [4.0, 0.75], [4.25, 1.0]]
    assert turning_angles(cut) == pytest.approx([45.0, 45.0, 45.0, 45.0])
    repeated = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    assert np.array_equal(cut_corners(repeated), repeated)       # no direction to cut along


def test_only_max_repaired_colliding_paths_are_mended_the_free_ones_all_kept(monkeypatch):
    monkeypatch.setattr(warmstart, "MAX_REPAIRED", 2)
    changed = World.from_coordinates([_box(9, 3, 11, 7)], bounds=[0, 0, 20, 10])
    start, goal = np.array([1.0, 5.0]), np.array([19.0, 5.0])
    crossing = [np.array([start, [10.0, 5.0 + dy], goal]) for dy in (-1.5, -1, 0, 1, 1.5)]
    free = [np.array([start, [10.0, 9.0], goal]), np.array([start, [10.0, 1.0], goal])]
    repaired = repair_paths(changed, start, goal, crossing[:3] + free + crossing[3:])
    assert sum(any(np.array_equal(r, f) for r in repaired) for f in free) == 2
    assert len(repaired) == 4                      # both free ones, two of the five mended
    assert all(independent_path_free(changed, p) for p in repaired)


def test_re_anchoring_dropping_and_no_way_round():
    wall = World.from_coordinates([_box(9, 0, 11, 10)], bounds=[0, 0, 20, 10])   # splits the map
    path = np.array([[1.0, 5.0], [10.0, 5.0], [19.0, 5.0]])        # its middle point in the wall
    assert repair_paths(wall, np.array([1.0, 5.0]), np.array([19.0, 5.0]), [path]) == []
    free = World.from_coordinates([], bounds=[0, 0, 20, 10])
    moved = repair_paths(free, np.array([1.5, 5.0]), np.array([18.0, 5.0]), [path])
    assert [p.tolist() for p in moved] == [[[1.5, 5.0], [10.0, 5.0], [18.0, 5.0]]]


def test_the_repair_polls_its_checkpoint_and_stops_when_it_fires():
    changed = World.from_coordinates([_box(9, 3, 11, 7)], bounds=[0, 0, 20, 10])
    start, goal = np.array([1.0, 5.0]), np.array([19.0, 5.0])
    crossing = [np.array([start, [10.0, 5.0 + dy], goal]) for dy in np.linspace(-1.5, 1.5, 40)]
    polls = []
    assert len(repair_paths(changed, start, goal, crossing, checkpoint=lambda: polls.append(1))) > 0
    assert len(polls) >= len(crossing) / warmstart._REPAIRS_PER_POLL

    class Fired(Exception):
        pass

    def fires_on_the_third_poll():
        polls.append(1)
        if len(polls) == 3:
            raise Fired
    polls.clear()
    with pytest.raises(Fired):
        repair_paths(changed, start, goal, crossing, checkpoint=fires_on_the_third_poll)


def test_wild_earlier_paths_come_out_feasible_anchored_and_without_repeats():
    """Random worlds and random earlier paths (doubling back, repeated points, NaN): every
    repaired path is free by an independent check, runs from the new start to the new goal
    and repeats no point consecutively (a corner that reverses once cut into two equal points)."""
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(140):   # seed 7's case 130 has such a corner
        world = random_world(rng, int(rng.integers(1, 15)), size=10.0)
        start, goal = rng.uniform(-1, 11, (2, 2))
        if not world.is_free(np.array([start, goal])).all():
            continue
        paths = []
        for _ in range(int(rng.integers(0, 12))):
            middle = int(rng.integers(0, 8))
            path = np.vstack([rng.uniform(-1, 11, 2), rng.uniform(-1, 11, (middle, 2)),
                              rng.uniform(-1, 11, 2)])
            if rng.random() < 0.1:
                path[rng.integers(len(path))] = np.nan
            if rng.random() < 0.1:
                path = np.repeat(path, 2, axis=0)
            paths.append(path)
        clearances = rng.uniform(0, 2, len(paths)) if rng.random() < 0.5 else None
        for path in repair_paths(world, start, goal, paths, clearances):
            assert np.isfinite(path).all() and independent_path_free(world, path)
            assert (path[0] == start).all() and (path[-1] == goal).all()
            assert (np.diff(path, axis=0) != 0).any(axis=1).all()
            checked += 1
    assert checked > 250


def test_a_loop_through_a_new_obstacle_is_cut_out():
    """When the detour's two ends are one point the path loops through the obstacle: the
    loop goes, and the rest is sent round the obstacle as usual."""
    changed = World.from_coordinates([_box(9, 3, 11, 7)], bounds=[0, 0, 20, 10])
    start, goal = np.array([2.0, 5.0]), np.array([19.0, 5.0])
    loop = np.array([start, [4.0, 8.0], [6.0, 8.5], [8.0, 8.0], [12.0, 5.0], [8.0, 2.0],
                     [5.0, 2.0], start, goal])
    # Segment 3 enters the box, and the widest detour would run from loop[0] to loop[7].
    assert not changed.segments_free(loop[3:4], loop[4:5])[0] and DETOUR_REACH[0] == 3
    [path] = repair_paths(changed, start, goal, [loop])
    assert independent_path_free(changed, path) and (np.diff(path, axis=0) != 0).any(axis=1).all()
    assert not any((path == point).all(axis=1).any() for point in loop[1:7])
