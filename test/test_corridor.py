"""Corridor safety: clearance counted only outside the endpoint zones (issue 19)."""
import numpy as np
import pytest
import shapely

from moea_planner.core import ConfigError, PlannerConfig, World, evaluate_path, plan
from moea_planner.core.corridor import INSIDE, PARTIAL, WHOLE, CorridorMeasure
from moea_planner.core.seeding import clearance_bottleneck, widest_path

from core_worlds import independent_path_free, square_world


def _sampled_corridor_clearance(world, points, start, goal, zone, samples=20_001):
    """Brute force: the least clearance of densely sampled path points farther than the zone
    from both endpoints, and the sample spacing (the exact value lies within it below)."""
    line = shapely.LineString(points)
    xy = shapely.get_coordinates(shapely.line_interpolate_point(line, np.linspace(0, line.length, samples)))
    far = (np.hypot(*(xy - start).T) > zone) & (np.hypot(*(xy - goal).T) > zone)
    return float(world.point_clearance(xy[far]).min()), line.length / (samples - 1)


def _nook_world():
    """Start and goal in nooks 0.3 wide, joined by a corridor 2 wide."""
    return World.from_coordinates([[[0, 0], [3, 0], [3, 4.35], [0, 4.35]],
                                   [[0, 4.65], [3, 4.65], [3, 10], [0, 10]],
                                   [[17, 0], [20, 0], [20, 4.35], [17, 4.35]],
                                   [[17, 4.65], [20, 4.65], [20, 10], [17, 10]],
                                   [[3, 0], [17, 0], [17, 4], [3, 4]],
                                   [[3, 6], [17, 6], [17, 10], [3, 10]]], bounds=[0, 0, 20, 10])


def test_corridor_clearance_equals_a_sampled_reference():
    world = square_world()
    start, goal = np.array([1.0, 5.0]), np.array([9.0, 5.0])
    measure = CorridorMeasure(start, goal, 1.5)
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(150):
        points = np.vstack([start, rng.uniform(0, 10, (int(rng.integers(0, 4)), 2)), goal])
        if not world.path_free(points):
            continue
        reference, spacing = _sampled_corridor_clearance(world, points, start, goal, 1.5)
        value = measure.path_clearance(world, points)
        assert reference - spacing - 1e-12 <= value <= reference + 1e-12
        checked += 1
    assert checked > 20


def test_segment_kinds_and_zone_radius():
    measure = CorridorMeasure((0, 0), (10, 0), 1.0)
    a = np.array([[0, 0], [0.2, 0.2], [3, 3], [0, 0], [-0.5, 0]])
    b = np.array([[0.5, 0], [2, 0], [5, 3], [10, 0], [0.5, 0.3]])
    assert measure.kinds(a, b).tolist() == [INSIDE, PARTIAL, WHOLE, PARTIAL, INSIDE]
    assert CorridorMeasure((0, 0), (2, 0), 1.0).zone == 0.5          # a quarter of the distance


def test_segment_kinds_agree_with_the_pieces_outside_the_zones():
    # kinds() decides from the zone intervals alone; clearance() cuts the pieces: the same
    # segments must come out partial and inside, tangents and zero-length segments included.
    measure = CorridorMeasure((0, 0), (10, 0), 1.0)
    rng = np.random.default_rng(3)
    a = np.vstack([rng.uniform(-2, 12, (400, 2)), [[-1, 1], [9, -1], [0.5, 0], [4, 4]]])
    b = np.vstack([rng.uniform(-2, 12, (400, 2)), [[1, 1], [11, -1], [0.5, 0], [6, 4]]])
    _, _, _, partial, inside = measure._pieces(a, b)
    expected = np.full(len(a), WHOLE)
    expected[partial], expected[inside] = PARTIAL, INSIDE
    kinds = measure.kinds(a, b)
    assert kinds.tolist() == expected.tolist()
    assert {WHOLE, PARTIAL, INSIDE} <= set(kinds.tolist())
    assert kinds[-4:].tolist() == [WHOLE, WHOLE, INSIDE, WHOLE]       # tangent at (0, 1), (10, -1)


def test_plain_segments_are_measured_whole_in_the_same_query():
    world = square_world()
    start, goal = np.array([1.0, 5.0]), np.array([9.0, 5.0])
    measure = CorridorMeasure(start, goal, 1.5)
    a = np.array([[1.0, 5.0], [1.5, 5.5], [3.0, 2.0], [8.0, 5.0], [1.5, 3.8]])
    b = np.array([[2.8, 5.0], [2.0, 5.0], [7.0, 2.0], [9.0, 5.0], [8.5, 3.8]])
    plain = np.array([True, False, False, True, False])
    clear, critical = measure.clearance(world, a, b, plain=plain)
    own_clear, own_critical = measure.clearance(world, a[~plain], b[~plain])
    whole_critical, whole_clear = world.critical_points(a[plain], b[plain])
    np.testing.assert_array_equal(clear[~plain], own_clear)
    np.testing.assert_array_equal(critical[~plain], own_critical)
    np.testing.assert_array_equal(clear[plain], whole_clear)
    np.testing.assert_array_equal(critical[plain], whole_critical)
    # Without plain the first (partial: 1 from the border at its start, 1.2 from the square
    # outside the zone) and the fourth (inside) segment count only outside the zones.
    corridor, _ = measure.clearance(world, a, b)
    assert clear[0] == pytest.approx(1.0) and corridor[0] == pytest.approx(1.2)
    assert corridor[3] == np.inf and clear[3] == pytest.approx(1.0)
    empty = measure.clearance(world, a[:0], b[:0], plain=plain[:0])
    assert empty[0].shape == (0,) and empty[1].shape == (0, 2)


def test_plans_with_corridor_safety_report_it_exactly_and_beat_the_endpoints():
    world = _nook_world()
    start, goal = np.array([1.5, 4.5]), np.array([18.5, 4.5])
    config = PlannerConfig(population_size=30, generations=12, safety="corridor", endpoint_zone=3.0)
    result = plan(world, start, goal, config, rng=0)
    measure = CorridorMeasure(start, goal, 3.0)
    for path, objectives in zip(result.paths, result.objectives):
        assert independent_path_free(world, path)
        assert objectives == pytest.approx(evaluate_path(world, path, measure), rel=1e-12, abs=1e-12)
    # The nooks cap the paper's measure at 0.15; the corridor's middle is 1 away from walls.
    assert -result.objectives[:, 1].min() == pytest.approx(1.0, rel=0.05)
    paper = plan(world, start, goal, PlannerConfig(population_size=30, generations=12), rng=0)
    assert -paper.objectives[:, 1].min() <= 0.15 + 1e-9


def test_the_corridor_bottleneck_ignores_the_zones_and_the_widest_seed_reaches_it():
    world = _nook_world()
    start, goal = np.array([1.5, 4.5]), np.array([18.5, 4.5])
    measure = CorridorMeasure(start, goal, 3.0)
    plain, _ = clearance_bottleneck(world, start, goal)
    corridor, _ = clearance_bottleneck(world, start, goal, measure=measure)
    assert plain == pytest.approx(0.15, rel=2e-3) and corridor == pytest.approx(1.0, rel=2e-3)
    seed = widest_path(world, start, goal, measure=measure)
    assert world.path_free(seed)
    assert measure.path_clearance(world, seed) >= 0.95 * corridor


def test_bad_corridor_settings_are_rejected():
    with pytest.raises(ConfigError, match="safety"):
        PlannerConfig(safety="tube").validate()
    with pytest.raises(ConfigError, match="endpoint_zone"):
        PlannerConfig(endpoint_zone=-1.0).validate()
    with pytest.raises(ConfigError, match="endpoint_zone"):
        PlannerConfig(endpoint_zone=float("inf")).validate()
