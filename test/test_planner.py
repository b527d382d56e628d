"""The MOEA run as a whole: determinism, stopping, progress, trivial and impossible requests."""
import subprocess
import sys
import threading

import numpy as np
import pytest

from moea_planner.core import (ConfigError, NoValidPathError, PlannerConfig, StartOccupiedError,
                               World, evaluate_path, nondominated_mask, plan, shortest_path)

from core_worlds import REPO, independent_path_free, square_world

SMALL = PlannerConfig(population_size=30, generations=15)


def _same(a, b):
    return (len(a.paths) == len(b.paths)
            and all(np.array_equal(p, q) for p, q in zip(a.paths, b.paths))
            and np.array_equal(a.objectives, b.objectives) and a.best_index == b.best_index)


def test_same_seed_gives_identical_result_and_different_seeds_differ():
    world = square_world()
    a = plan(world, (1, 1), (9, 9), SMALL, rng=7)
    b = plan(world, (1, 1), (9, 9), SMALL, rng=np.random.default_rng(7))
    c = plan(world, (1, 1), (9, 9), SMALL, rng=8)
    assert _same(a, b)
    assert not _same(a, c)


def test_result_is_a_feasible_nondominated_set_with_exact_objectives():
    world = square_world()
    result = plan(world, (1, 1), (9, 9), SMALL, rng=1)
    assert result.stop_reason == "generations" and result.generations == 15
    assert 1 <= len(result) <= SMALL.repository_size
    assert nondominated_mask(result.objectives).all()
    for path, objectives in zip(result.paths, result.objectives):
        assert path.dtype == np.float64 and path.shape[1] == 2
        assert path[0].tolist() == [1, 1] and path[-1].tolist() == [9, 9]
        assert independent_path_free(world, path)
        assert objectives == pytest.approx(evaluate_path(world, path), rel=1e-6, abs=1e-12)
    assert 0 <= result.best_index < len(result)


def test_min_length_reaches_the_exact_shortest_path():
    world = square_world()
    result = plan(world, (1, 1), (9, 9), SMALL, rng=2)
    exact = evaluate_path(world, shortest_path(world, np.array([1.0, 1]), np.array([9.0, 9])))[0]
    assert exact == pytest.approx(2 * np.hypot(3, 5))       # via a corner of the square
    assert result.objectives[:, 0].min() == pytest.approx(exact, rel=1e-9)


def test_start_equal_goal_gives_the_trivial_path():
    result = plan(square_world(), (2, 2), (2, 2), rng=0)
    assert result.stop_reason == "trivial" and len(result) == 1
    assert result.paths[0].tolist() == [[2, 2], [2, 2]]
    assert result.objectives[0].tolist() == [0.0, -2.0, 0.0]


def test_straight_line_when_unobstructed():
    world = World.from_coordinates([], bounds=[0, 0, 10, 10])
    result = plan(world, (1, 1), (9, 9), SMALL, rng=0)
    assert result.objectives[:, 0].min() == pytest.approx(np.hypot(8, 8))


def test_no_valid_path_is_found_by_seeding_not_after_a_full_run():
    wall = [[4, -1], [6, -1], [6, 11], [4, 11]]
    world = World.from_coordinates([wall], bounds=[0, 0, 10, 10])
    calls = []
    with pytest.raises(NoValidPathError, match="no valid path"):
        plan(world, (1, 5), (9, 5), rng=0, progress=calls.append)
    assert calls == []


def test_plans_through_the_point_where_two_obstacles_meet():
    world = World.from_coordinates([[[4, 0], [6, 0], [5, 5]], [[5, 5], [4, 10], [6, 10]]],
                                   bounds=[0, 0, 10, 10])
    result = plan(world, (1, 2), (9, 2), SMALL, rng=0)
    shortest = result.paths[int(np.argmin(result.objectives[:, 0]))]
    np.testing.assert_allclose(shortest, [[1, 2], [5, 5], [9, 2]])
    assert all(world.path_free(p) for p in result.paths)


def test_errors_propagate_typed():
    with pytest.raises(StartOccupiedError):
        plan(square_world(), (5, 5), (9, 9))
    with pytest.raises(ConfigError, match="population_size=0"):
        plan(square_world(), (1, 1), (9, 9), PlannerConfig(population_size=0))


def test_progress_callback_every_generation():
    seen = []
    plan(square_world(), (1, 1), (9, 9), SMALL, rng=0, progress=seen.append)
    assert [p.generation for p in seen] == list(range(1, 16))
    assert all(p.repository_size >= 1 and p.best.shape == (3,) for p in seen)
    assert all(a.elapsed_s <= b.elapsed_s for a, b in zip(seen, seen[1:]))


def test_cancel_returns_current_repository_with_reason():
    seen = []
    result = plan(square_world(), (1, 1), (9, 9), SMALL, rng=0, progress=seen.append,
                  should_cancel=lambda: len(seen) >= 3)
    assert result.stop_reason == "cancelled" and result.generations == 3 and len(result) >= 1


def test_cancel_from_another_thread():
    stop = threading.Event()
    result_box = []
    worker = threading.Thread(target=lambda: result_box.append(
        plan(square_world(), (1, 1), (9, 9), PlannerConfig(generations=100000), rng=0,
             should_cancel=stop.is_set)))
    worker.start()
    stop.set()
    worker.join(timeout=60)
    assert not worker.is_alive()
    assert result_box[0].stop_reason == "cancelled"


def test_time_budget_stops_early():
    config = PlannerConfig(generations=100000, max_planning_time=0.2)
    result = plan(square_world(), (1, 1), (9, 9), config, rng=0)
    assert result.stop_reason == "time_budget" and 0 < result.generations < 100000


@pytest.mark.parametrize("field, value", [
    ("population_size", 0), ("generations", -1), ("repository_size", 2.5), ("grid_divisions", True),
    ("p_safety", 1.5), ("p_mutation", -0.1), ("p_shortest", float("nan")),
    ("velocity_fraction", 0.0), ("max_planning_time", -1.0), ("safety_grid", 0),
    ("random_rotation_points", (3, 1)), ("seed_safest_path", "yes"), ("safest_seed", "fast"),
    ("safety_bottleneck_only", 1), ("population_size", 100_001), ("repository_size", 10**20),
    ("safety_grid", 4_001), ("grid_divisions", 10**6), ("random_rotation_points", (1, 10**9)),
])
def test_config_validation_names_field_and_value(field, value):
    with pytest.raises(ConfigError) as info:
        PlannerConfig().replace(**{field: value})
    assert info.value.field == field and f"{field}=" in str(info.value)


def test_config_defaults_are_the_papers():
    c = PlannerConfig()
    assert (c.population_size, c.generations, c.repository_size, c.grid_divisions) == (80, 100, 300, 12)
    assert c.operator_probabilities() == (0.5, 0.1, 0.5, 0.5, 0.5, 0.5)
    assert (c.velocity_fraction, c.safety_grid, c.random_rotation_points) == (0.01, 400, (1, 3))


def test_core_never_imports_rclpy():
    code = ("import sys, moea_planner.core, moea_planner.core.occupancy, moea_planner.maps; "
            "bad = [m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.') "
            "or m.endswith('_msgs') or m.startswith('moea_planner.ros')]; "
            "assert not bad, bad; print('clean')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert "clean" in out.stdout


def test_cancel_inside_a_generation_keeps_the_last_complete_repository():
    polls = []

    def cancel_on_tenth_poll():
        polls.append(1)
        return len(polls) >= 10          # 7 polls per generation: stops inside generation 2

    result = plan(square_world(), (1, 1), (9, 9), SMALL, rng=0, should_cancel=cancel_on_tenth_poll)
    assert result.stop_reason == "cancelled" and result.generations == 1
    reference = plan(square_world(), (1, 1), (9, 9), SMALL.replace(generations=1), rng=0)
    assert np.array_equal(result.objectives, reference.objectives)
