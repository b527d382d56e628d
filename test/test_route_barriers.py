"""Barriers across corridors (route seeds): where they end, and whether they cut start off
from goal, against the visibility graph's exhaustive search on hand-built and random maps."""
import numpy as np
import pytest
import shapely

from fuzz_cases import Knobs, make_case
from moea_planner.core import InvalidMapError, NoValidPathError, PlannerError, World, shortest_path
from moea_planner.core.route_barriers import OVERSHOOT, barrier_across, separates
from moea_planner.core.seeding import route_seeds
from moea_planner.core.visibility import VisibilityGraph

START, GOAL = np.array([1.0, 5.0]), np.array([19.0, 5.0])


def _block_world():
    """One block between start and goal: round it above or below."""
    return World.from_coordinates([[[8, 3], [12, 3], [12, 7], [8, 7]]], bounds=[0, 0, 20, 10])


def _searched(world, start, goal, barriers) -> bool:
    """Whether the visibility graph's search finds a path avoiding the barriers."""
    try:
        VisibilityGraph.of(world).shortest_path(start, goal, barriers=np.asarray(barriers, float))
    except NoValidPathError:
        return False
    return True


def test_barriers_across_both_corridors_separate_and_one_does_not():
    world = _block_world()
    above = [[10, 7], [10, 10]]          # from the block's top edge to the border
    below = [[10, 3], [10, 0]]
    for barriers, cut in (([above], False), ([below], False), ([above, below], True)):
        assert separates(world, START, GOAL, np.array(barriers, float)) is cut
        assert _searched(world, START, GOAL, barriers) is not cut


def test_a_barrier_between_two_obstacles_does_not_cut_the_region():
    """Two blocks with a gap between: closing the gap (block to block) leaves the ways above
    and below; closing those two as well cuts start off."""
    world = World.from_coordinates([[[8, 5.5], [12, 5.5], [12, 8], [8, 8]],
                                    [[8, 2], [12, 2], [12, 4.5], [8, 4.5]]], bounds=[0, 0, 20, 10])
    gap, top, bottom = [[10, 4.5], [10, 5.5]], [[10, 8], [10, 10]], [[10, 2], [10, 0]]
    for barriers, cut in (([gap], False), ([gap, top], False), ([gap, top, bottom], True)):
        assert separates(world, START, GOAL, np.array(barriers, float)) is cut
        assert _searched(world, START, GOAL, barriers) is not cut


def test_a_pinch_joins_the_faces_unless_a_barrier_touches_it():
    """Free space: the lower-left and upper-right quadrants, which touch at (5, 5) only."""
    world = World.from_coordinates([[[0, 5], [5, 5], [5, 10], [0, 10]],
                                    [[5, 0], [10, 0], [10, 5], [5, 5]]], bounds=[0, 0, 10, 10])
    assert world.pinches.tolist() == [[5.0, 5.0]]
    start, goal = np.array([3.0, 1.5]), np.array([8.0, 8.0])
    corner = [[0, 2.5], [2.5, 0]]       # cuts off the corner at (0, 0), not the start
    around_start = [[0, 4.75], [4.75, 0]]  # cuts the start off from the pinch
    through_pinch = [[0, 0], [5, 5]]     # the only way through touches it
    for barriers, cut in (([corner], False), ([around_start], True), ([through_pinch], True)):
        assert separates(world, start, goal, np.array(barriers, float)) is cut
        assert _searched(world, start, goal, barriers) is not cut


def test_barrier_reaches_past_the_boundary_at_its_ray_end():
    world = _block_world()
    first = shortest_path(world, START, GOAL)
    barrier = barrier_across(world, first)
    bend = first[1:-1]
    # It starts at a bend of the taut path (an obstacle corner) and ends beyond the border.
    assert any(np.array_equal(barrier[0], corner) for corner in bend)
    diagonal = float(np.hypot(*world.extent))
    end = shapely.Point(barrier[1])
    assert not world.is_free(barrier[1][None])[0]
    assert 0 < shapely.distance(end, world.boundary) <= 1.01 * OVERSHOOT * diagonal
    # A path without bends: both ends come from the ray and both reach past the boundary.
    straight = barrier_across(World.from_coordinates([], bounds=[0, 0, 20, 10]),
                              np.array([START, GOAL]))
    assert not World.from_coordinates([], bounds=[0, 0, 20, 10]).is_free(straight).any()


def test_route_seeds_do_not_search_once_the_barriers_cut_start_off(monkeypatch):
    world = _block_world()
    first = shortest_path(world, START, GOAL)
    searches = []
    search = VisibilityGraph.shortest_path

    def counted(self, start, goal, checkpoint=None, barriers=None):
        searches.append(0 if barriers is None else len(barriers))
        return search(self, start, goal, checkpoint, barriers) if checkpoint else \
            search(self, start, goal, barriers=barriers)

    monkeypatch.setattr(VisibilityGraph, "shortest_path", counted)
    others = route_seeds(world, START, GOAL, first, 5)
    # One other route (round the block the other way); the barrier across it leaves no way,
    # which is seen without a second search.
    assert len(others) == 1 and searches == [1]


@pytest.mark.parametrize("seed", range(40))
def test_separation_agrees_with_the_exhaustive_search_on_random_maps(seed):
    """On the fuzzer's hostile worlds (slits, pinches, touching and holed obstacles, extents
    from 1e-6 to 1e6), barriers put as the route seeds put them: whenever they are said to
    cut start off, the search finds no way either; and it finds one whenever they are not."""
    rng = np.random.default_rng(seed)
    knobs = Knobs(scale_exp=float(rng.uniform(-6, 6)), aspect_exp=0.0, origin="zero",
                  border="box", features=tuple(rng.choice(["wall", "pinch", "grid", "convex",
                                                           "donut", "touch_edge", "narrow_pair"],
                                                          size=4)),
                  start="free", goal="free", radius=False)
    case = make_case(knobs, rng)
    try:
        world = case.world()
        start, goal = world.check_endpoints(case.start, case.goal)
        last = shortest_path(world, start, goal)
    except (InvalidMapError, PlannerError):
        pytest.skip("no connected free endpoints in this world")
    barriers = []
    for _ in range(6):
        barrier = barrier_across(world, last)
        if barrier is None:
            break
        barriers.append(barrier)
        cut = separates(world, start, goal, np.array(barriers))
        assert _searched(world, start, goal, barriers) is not cut
        if cut:
            break
        last = VisibilityGraph.of(world).shortest_path(start, goal, barriers=np.array(barriers))


def test_an_overlay_geos_cannot_node_leaves_the_answer_to_the_search(monkeypatch):
    from shapely.errors import GEOSException

    world = _block_world()
    both = np.array([[[10, 7], [10, 10]], [[10, 3], [10, 0]]], float)
    assert separates(world, START, GOAL, both)

    def fails(*args, **kwargs):
        raise GEOSException("TopologyException: side location conflict")

    monkeypatch.setattr(shapely, "polygonize", fails)
    assert separates(world, START, GOAL, both) is False
    first = shortest_path(world, START, GOAL)
    assert len(route_seeds(world, START, GOAL, first, 5)) == 1     # the search said it instead
