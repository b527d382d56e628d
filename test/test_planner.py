"""The MOEA run as a whole: determinism, stopping, progress, trivial and impossible requests."""
import math
import subprocess
import sys
import threading

import numpy as np
import pytest

from moea_planner.core import (AnyOf, Cancellation, ConfigError, MaxGenerations, MaxTime,
                               NoValidPathError, Planner, PlannerConfig, StartOccupiedError, World,
                               evaluate_path, nondominated_mask, plan, shortest_path)
from moea_planner.core.result import STOP_CANCELLED, STOP_GENERATIONS, STOP_TIME_BUDGET
from moea_planner.core.termination import Checkpoint, Interrupted, default_termination, polled_blocks

from core_worlds import REPO, independent_path_free, square_world, u_world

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
    polls_after_first = []
    done = []

    def cancel_inside_generation_two():   # the third poll after generation 1: between stages
        if done:
            polls_after_first.append(1)
        return len(polls_after_first) >= 3

    result = plan(square_world(), (1, 1), (9, 9), SMALL, rng=0,
                  progress=lambda p: done.append(p.generation),
                  should_cancel=cancel_inside_generation_two)
    assert done == [1]
    assert result.stop_reason == "cancelled" and result.generations == 1
    reference = plan(square_world(), (1, 1), (9, 9), SMALL.replace(generations=1), rng=0)
    assert np.array_equal(result.objectives, reference.objectives)


# --------------------------------------------------------------------------- the Planner object
def test_planner_steps_equal_plan_bit_for_bit():
    world = square_world()
    reference = plan(world, (1, 1), (9, 9), SMALL, rng=11)
    planner = Planner(world, (1, 1), (9, 9), SMALL, rng=11)
    for generation in range(1, SMALL.generations + 1):
        planner.step()
        assert planner.generation == generation
    assert not planner.has_next() and planner.stop_reason == "generations"
    assert _same(planner.result(), reference)
    assert planner.result().evaluations == reference.evaluations


def test_planner_result_is_valid_after_every_step():
    world = u_world()
    planner = Planner(world, (1, 9), (5, 5), SMALL.replace(generations=4), rng=3)
    assert len(planner.result()) == 0 and planner.result().best_index == -1   # nothing yet
    while planner.has_next():
        planner.step()
        result = planner.result()
        assert len(result) >= 1 and nondominated_mask(result.objectives).all()
        for path, objectives in zip(result.paths, result.objectives):
            assert independent_path_free(world, path)
            assert objectives == pytest.approx(evaluate_path(world, path), rel=1e-9, abs=1e-12)


def test_terminations_compose_in_order():
    world = square_world()
    never = Cancellation(lambda: False)
    result = Planner(world, (1, 1), (9, 9), SMALL, rng=0,
                     termination=AnyOf([MaxGenerations(3), never])).run()
    assert result.generations == 3 and result.stop_reason == "generations"
    # Several fire at once: the first in order gives the reason.
    result = Planner(world, (1, 1), (9, 9), SMALL, rng=0, termination=AnyOf(
        [Cancellation(lambda: True), MaxGenerations(0)])).run()
    assert result.stop_reason == "cancelled" and len(result) == 0


def test_max_time_with_an_absolute_deadline():
    """MaxTime(deadline=t): stops at clock time t however late the run starts (a request's
    arrival + budget), ``seconds`` ignored; remaining() is known before start() and negative
    once t has passed; deadline inf is no limit. A fake clock, in seconds."""
    now = [10.0]
    budget = MaxTime(5.0, clock=lambda: now[0], deadline=12.0)
    assert budget.remaining() == 2.0
    now[0] = 11.0
    budget.start()
    assert budget.remaining() == 1.0 and budget.reason(0) is None
    now[0] = 12.0
    assert budget.reason(0) == STOP_TIME_BUDGET and budget.remaining() == 0.0
    now[0] = 12.5
    assert budget.remaining() == -0.5
    unlimited = MaxTime(clock=lambda: now[0], deadline=math.inf)
    unlimited.start()
    now[0] = 1e12
    assert unlimited.reason(0) is None and unlimited.remaining() == math.inf
    # default_termination passes it on; generations, then cancellation, then the deadline.
    cancelled = [False]
    parts = default_termination(3, should_cancel=lambda: cancelled[0], clock=lambda: now[0],
                                deadline=now[0] - 1.0)
    parts.start()
    assert parts.reason(0) == STOP_TIME_BUDGET and parts.remaining() == -1.0
    cancelled[0] = True
    assert parts.reason(0) == STOP_CANCELLED and parts.reason(3) == STOP_GENERATIONS
    free = default_termination(3, clock=lambda: now[0], deadline=math.inf)
    free.start()
    assert free.reason(0) is None and free.remaining() == math.inf


class _JumpingClock:
    """A fake clock (no sleeps): reads 0 s until ``jump_after`` reads after ``armed`` is
    set, then 100 s."""

    def __init__(self, jump_after: int):
        self.jump_after = jump_after
        self.armed = False
        self.now = 0.0

    def __call__(self) -> float:
        if self.armed:
            self.jump_after -= 1
            if self.jump_after == 0:
                self.now = 100.0
        return self.now


def test_time_budget_is_checked_between_operator_stages():
    """Once the budget runs out inside a generation, that generation is abandoned at the next
    stage: the result is the repository of the generations completed."""
    clock = _JumpingClock(jump_after=5)          # two operator stages into generation 2
    done = []

    def arm(progress):
        done.append(progress.generation)
        clock.armed = True

    config = SMALL.replace(max_planning_time=10.0)
    result = Planner(square_world(), (1, 1), (9, 9), config, rng=0, clock=clock).run(progress=arm)
    assert done == [1] and result.stop_reason == "time_budget" and result.generations == 1
    assert result.elapsed_s == pytest.approx(100.0)
    reference = plan(square_world(), (1, 1), (9, 9), SMALL.replace(generations=1), rng=0)
    assert np.array_equal(result.objectives, reference.objectives)


def test_cancel_during_seeding_returns_the_seeds_found_so_far():
    """A counting should_cancel stops the run at every possible poll in turn: whenever it
    stops, the result is valid; the seeding polls more than once; and stopping inside the
    seeding keeps the seeds computed before (the exact shortest path first)."""
    world = u_world()
    start, goal = (1, 9), (5, 5)
    config = SMALL.replace(generations=1)
    polls = []
    plan(world, start, goal, config, rng=0, should_cancel=lambda: polls.append(1) and False)
    seeds_only = 0
    for stop_at in range(1, len(polls) + 1):
        count = []
        result = plan(World(world.original_border, world.original_obstacles), start, goal,
                      config, rng=0, should_cancel=lambda: len(count.append(1) or count) >= stop_at)
        assert result.stop_reason == "cancelled"
        for path in result.paths:
            assert independent_path_free(world, path)
        if result.generations == 0 and len(result):
            seeds_only += 1
            exact = evaluate_path(world, shortest_path(world, np.array(start, float),
                                                       np.array(goal, float)))[0]
            assert result.objectives[:, 0].min() == pytest.approx(exact)
    assert seeds_only >= 1


def test_degenerate_bottleneck_terminates_and_honours_cancel():
    """Issue 21: an endpoint ~1e-16 off an obstacle edge made the widest-path bisection loop
    for ever (hi shrinking to a subnormal) before any budget was checked."""
    q = [[35.68836226363474, 12.67328755205264], [34.833266574162245, 13.201068646676521],
         [36.21686244384082, 13.921407536540702], [37.11880481468053, 14.224057752305384]]
    world = World.from_coordinates([q], bounds=[30.579376540173655, 11.186140587975622,
                                                39.57299484877573, 24.082585825623475])
    start, goal = (35.26081441889849, 12.93717809936458), (36.21686244468107, 13.921407537082898)
    cancelled = plan(world, start, goal, PlannerConfig(max_planning_time=1), should_cancel=lambda: True)
    assert cancelled.stop_reason == "cancelled" and len(cancelled) == 0
    result = plan(world, start, goal, SMALL.replace(generations=2), rng=0)
    assert result.generations == 2 and len(result) >= 1
    assert all(world.path_free(p) for p in result.paths)


def test_warm_start_drops_or_repairs_paths_that_now_collide():
    square = [[4, 4], [6, 4], [6, 6], [4, 6]]
    before = plan(square_world(), (1, 1), (9, 9), SMALL, rng=0)
    changed = World.from_coordinates([square, [[6.5, 6.5], [8, 6.5], [8, 8], [6.5, 8]],
                                      [[1, 5], [3, 5], [3, 7], [1, 7]]], bounds=[0, 0, 10, 10])
    crossing = [p for p in before.paths if not changed.path_free(p)]
    assert crossing                                   # the new obstacles cut some old paths
    warm = Planner(changed, (1, 1), (9, 9), SMALL.replace(generations=1), rng=0,
                   initial_paths=before.paths).run()
    assert len(warm) >= 1
    for path, objectives in zip(warm.paths, warm.objectives):
        assert independent_path_free(changed, path)
        assert objectives == pytest.approx(evaluate_path(changed, path), rel=1e-9, abs=1e-12)


def test_warm_start_on_an_unchanged_map_keeps_the_previous_front():
    world = square_world()
    before = plan(world, (1, 1), (9, 9), SMALL, rng=0)
    roomy = SMALL.replace(generations=1, repository_size=2000)
    warm = Planner(world, (1, 1), (9, 9), roomy, rng=5, initial_paths=before.paths).run()
    for objectives in before.objectives:      # every old path is matched or beaten
        assert (warm.objectives <= objectives + 1e-12).all(axis=1).any()
    # Re-anchored to a moved start: still feasible, starting there.
    moved = Planner(world, (1.2, 0.8), (9, 9), roomy, rng=5, initial_paths=before.paths).run()
    assert all(p[0].tolist() == [1.2, 0.8] and world.path_free(p) for p in moved.paths)


def test_a_seed_that_would_overrun_the_budget_is_skipped_not_overrun(monkeypatch):
    """Checkpoint.reserve refuses an uninterruptible step (an erosion of the widest-path
    bisection) when less time is left than it needs: the planner skips that seed and goes on."""
    from moea_planner.core import erosion, termination

    class Tight(termination.Termination):       # one generation, with "10 µs left" all the time
        def reason(self, generation):
            return "generations" if generation >= 1 else None

        def remaining(self):
            return 1e-5

    erosions = []
    monkeypatch.setattr(erosion, "eroded_free_space",
                        lambda *a, **k: erosions.append(1) or pytest.fail("erosion started"))
    world = u_world()
    world.tiled_boundary()      # built: so the population's evaluation is not refused too
    result = Planner(world, (1, 9), (5, 5), SMALL, rng=0, termination=Tight()).run()
    assert erosions == [] and result.generations == 1 and len(result) >= 1
    assert all(independent_path_free(u_world(), p) for p in result.paths)

    # Unbuilt, the boundary tiles (one uninterruptible step) are not started either: the
    # run stops with its seeds, evaluated against the plain boundary.
    world = u_world()
    result = Planner(world, (1, 9), (5, 5), SMALL, rng=0, termination=Tight()).run()
    assert result.generations == 0 and result.stop_reason == "time_budget" and len(result) >= 1
    assert not world.is_cached("tiled_boundary")
    for path, objectives in zip(result.paths, result.objectives):
        assert independent_path_free(world, path)
        assert objectives == pytest.approx(evaluate_path(world, path), rel=1e-12)


def test_a_generation_the_budget_cannot_hold_is_not_started(monkeypatch):
    """Under a time budget a generation starts only when the time left exceeds the last one's
    time (with GENERATION_MARGIN); the first generation of a later run on the same world is
    judged by the first generation of the run before. A fake clock: each generation takes
    0.1 s, the seeding none."""
    from moea_planner.core import algorithm

    now = [0.0]
    generation = algorithm.Planner._generation

    def slow_generation(self):
        generation(self)
        now[0] += 0.1

    monkeypatch.setattr(algorithm.Planner, "_generation", slow_generation)
    world = square_world()
    budget = SMALL.replace(generations=100, max_planning_time=0.36)
    result = Planner(world, (1, 1), (9, 9), budget, rng=0, clock=lambda: now[0]).run()
    # 0.06 s left after three generations: a fourth (0.15 s with the margin) is not started.
    assert result.generations == 3 and result.stop_reason == "time_budget"
    assert result.elapsed_s == pytest.approx(0.3)
    now[0] = 0.0
    short = Planner(world, (1, 1), (9, 9), budget.replace(max_planning_time=0.12), rng=0,
                    clock=lambda: now[0]).run()
    assert short.generations == 0 and short.stop_reason == "time_budget" and len(short) >= 1
    now[0] = 0.0                                          # without a budget nothing changes
    free = Planner(world, (1, 1), (9, 9), SMALL, rng=0, clock=lambda: now[0]).run()
    assert free.generations == SMALL.generations


def test_polled_blocks_cover_the_range_and_poll_before_each():
    polls = []

    class Counting(Cancellation):
        def reason(self, generation):
            polls.append(generation)
            return "cancelled" if len(polls) > 3 else None

    assert [(s.start, s.stop) for s in polled_blocks(10, 4)] == [(0, 4), (4, 8), (8, 12)]
    assert list(polled_blocks(0, 4)) == []
    done = []
    with pytest.raises(Interrupted):
        for part in polled_blocks(100, 10, Checkpoint(Counting(lambda: False))):
            done.append(part.start)
    assert done == [0, 10, 20] and len(polls) == 4        # the fourth poll stops it
