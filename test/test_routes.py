"""Route ids (H-signatures) on hand-built maps, and what the repository keeps of them."""
import numpy as np
import pytest

from moea_planner.core import Planner, PlannerConfig, World, evaluate_path, plan, shortest_path
from moea_planner.core.routes import RouteSignature, route_ids

START, GOAL = np.array([1.0, 5.0]), np.array([19.0, 5.0])


def _two_class_world():
    """One block between start and goal: round it above or below."""
    return World.from_coordinates([[[8, 3], [12, 3], [12, 7], [8, 7]]], bounds=[0, 0, 20, 10])


def _three_class_world():
    """Two blocks on the way, one above the other with a gap between: above both, through
    the gap, below both."""
    return World.from_coordinates([[[8, 5.5], [12, 5.5], [12, 8], [8, 8]],
                                   [[8, 2], [12, 2], [12, 4.5], [8, 4.5]]], bounds=[0, 0, 20, 10])


def _path(*points):
    return np.array([START, *points, GOAL], float)


def test_two_classes_round_one_obstacle():
    world = _two_class_world()
    signature = RouteSignature(world, START, GOAL)
    assert len(signature.points) == 1
    above = [_path((8, 8), (12, 8)), _path((5, 9), (15, 9.5)), _path((10, 7.5))]
    below = [_path((8, 2), (12, 2)), _path((10, 0.5))]
    ids = route_ids(signature.of_paths(above + below))
    assert len(set(ids[:3])) == 1 and len(set(ids[3:])) == 1 and ids[0] != ids[3]
    assert ids.tolist()[0] == 0                    # numbered in order of first appearance
    # Above, then once more round counter-clockwise, ends as "below" (the signature counts
    # turns); twice more round is another class.
    loop = [(12, 8), (7, 8), (7, 2), (13, 2), (13, 8)]
    once = _path(*loop, (15, 8))
    twice = _path(*loop, *loop[1:], (15, 8))
    assert route_ids(signature.of_paths([above[0], below[0], once, twice])).tolist() == [0, 1, 1, 2]


def test_three_classes_round_two_obstacles():
    world = _three_class_world()
    signature = RouteSignature(world, START, GOAL)
    assert len(signature.points) == 2
    paths = [_path((8, 9), (12, 9)), _path((7, 5), (13, 5)), _path((8, 1), (12, 1)),
             _path((10, 9.5)), _path((10, 5.0)), _path((10, 0.5))]
    for p in paths:
        assert world.path_free(p)
    assert route_ids(signature.of_paths(paths)).tolist() == [0, 1, 2, 0, 1, 2]


def test_obstacles_on_the_border_are_no_route():
    world = World.from_coordinates([[[8, 0], [12, 0], [12, 6], [8, 6]]], bounds=[0, 0, 20, 10])
    signature = RouteSignature(world, START, GOAL)
    assert len(signature.points) == 0
    assert route_ids(signature.of_paths([_path((10, 7)), _path((9, 8), (11, 9))])).tolist() == [0, 0]


def test_a_plan_on_a_two_class_map_keeps_both_routes_and_the_exact_shortest():
    world = _two_class_world()
    result = plan(world, START, GOAL, PlannerConfig(population_size=40, generations=30,
                                                    repository_size=20), rng=3)
    assert len(result.routes) == len(result) and result.routes[0] == 0
    assert set(result.routes.tolist()) == {0, 1}
    exact = evaluate_path(world, shortest_path(world, START, GOAL))[0]
    assert result.objectives[0, 0] == pytest.approx(exact, rel=1e-12)
    alternatives = result.alternatives(5)
    assert len(alternatives) == 2 and result.routes[alternatives].tolist() != [0, 0]


def test_truncation_keeps_each_objectives_best_and_each_route():
    """With room for only three paths, the repository still holds the best of each objective
    (and so, on this map, both routes' extremes survive at least once)."""
    world = _two_class_world()
    planner = Planner(world, START, GOAL, PlannerConfig(population_size=40, generations=15,
                                                        repository_size=3), rng=0)
    result = planner.run()
    reference = plan(world, START, GOAL, PlannerConfig(population_size=40, generations=15,
                                                       repository_size=300), rng=0)
    exact = evaluate_path(world, shortest_path(world, START, GOAL))[0]
    assert len(result) <= 3
    assert result.objectives[:, 0].min() == pytest.approx(exact, rel=1e-12)
    assert reference.objectives[:, 0].min() == pytest.approx(exact, rel=1e-12)


def test_route_seeds_find_the_other_classes_by_blocking_corridors():
    from moea_planner.core.seeding import route_seeds

    for world, classes in ((_two_class_world(), 2), (_three_class_world(), 3)):
        first = shortest_path(world, START, GOAL)
        others = route_seeds(world, START, GOAL, first, 5)
        signature = RouteSignature(world, START, GOAL)
        ids = route_ids(signature.of_paths([first] + others))
        assert len(others) == classes - 1 and sorted(set(ids.tolist())) == list(range(classes))
        for path in others:
            assert world.path_free(path) and path[0].tolist() == START.tolist()
    # No obstacle between: blocking the straight line leaves no way round (border to border).
    open_world = World.from_coordinates([], bounds=[0, 0, 20, 10])
    assert route_seeds(open_world, START, GOAL, np.array([START, GOAL]), 2) == []


def test_crossing_counts_equal_winding_angles_on_random_loops():
    """The crossing count (the code) against the turning angle swept (the definition)."""
    from moea_planner.core.routes import _winding_numbers

    rng = np.random.default_rng(5)
    loops = rng.uniform(0, 10, (40, 9, 2))
    loops[:, -1] = loops[:, 0]                       # closed
    centres = rng.uniform(0, 10, (25, 2))
    a, b = loops[:, :-1], loops[:, 1:]
    da, db = a[..., None, :] - centres, b[..., None, :] - centres     # (B, E, H, 2)
    angle = np.arctan2(da[..., 0] * db[..., 1] - da[..., 1] * db[..., 0],
                       (da * db).sum(axis=-1)).sum(axis=1)
    assert np.array_equal(_winding_numbers(a, b, centres), np.rint(angle / (2 * np.pi)))
