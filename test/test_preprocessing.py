"""prepare_world: map preprocessing done once, interruptible, and equal to not doing it."""
import numpy as np
import pytest

from moea_planner.core import (Cancellation, MaxTime, PlannerConfig, World, plan,
                               prepare_world)
from moea_planner.core.termination import Checkpoint, Interrupted, WouldOverrun

CONFIG = PlannerConfig(population_size=10, generations=4)
START, GOAL = (0.5, 0.5), (19.5, 9.5)


def many_boxes() -> World:
    """A 20 × 10 workspace with 40 staggered 0.6 m boxes (enough vertices for the seeding's
    graph steps to poll the checkpoint many times)."""
    boxes = [[[x, y], [x + 0.6, y], [x + 0.6, y + 0.6], [x, y + 0.6]]
             for x in np.arange(2.0, 18.0, 2.0) for y in np.arange(1.0 + x % 4 / 2, 9.0, 2.0)]
    return World.from_coordinates(boxes, bounds=[0, 0, 20, 10])


class CountingCancel:
    """``should_cancel`` that answers true from its ``fire_at``-th call on."""

    def __init__(self, fire_at: int):
        self.calls, self.fire_at = 0, fire_at

    def __call__(self) -> bool:
        self.calls += 1
        return self.calls >= self.fire_at


def test_preparation_times_each_part_and_leaves_plans_unchanged():
    prepared = many_boxes()
    done = prepare_world(prepared, CONFIG)
    assert list(done.seconds) == ["seeding", "boundary tiles", "free-space tiles", "safety grid",
                                  "erosion timing"]
    assert done.total_s == pytest.approx(sum(done.seconds.values()))
    on_prepared = plan(prepared, START, GOAL, CONFIG, rng=3)
    on_fresh = plan(many_boxes(), START, GOAL, CONFIG, rng=3)
    assert np.array_equal(on_prepared.objectives, on_fresh.objectives)


def test_preparation_polls_its_checkpoint_and_stops_where_it_fires():
    polls = CountingCancel(fire_at=10**9)
    prepare_world(many_boxes(), CONFIG, checkpoint=Checkpoint(Cancellation(polls)))
    assert polls.calls > 3          # between the parts and inside the seeding's graph steps
    for fire_at in (1, 2, polls.calls // 2):
        world = many_boxes()
        stop = CountingCancel(fire_at)
        with pytest.raises(Interrupted) as info:
            prepare_world(world, CONFIG, checkpoint=Checkpoint(Cancellation(stop)))
        assert info.value.reason == "cancelled" and stop.calls == fire_at
        # What was cached before the interruption is valid: a plan gives the same set.
        after = plan(world, START, GOAL, CONFIG, rng=3)
        assert np.array_equal(after.objectives,
                              plan(many_boxes(), START, GOAL, CONFIG, rng=3).objectives)


def test_a_time_budget_on_a_fake_clock_stops_preparation_before_an_uninterruptible_step():
    now = [0.0]
    budget = MaxTime(1.0, clock=lambda: now[0])
    budget.start()
    check = Checkpoint(budget)
    check.reserve(0.5)                              # 1 s left: the step may start
    now[0] = 0.8
    with pytest.raises(WouldOverrun) as info:       # 0.2 s left for a 0.5 s step
        check.reserve(0.5)
    assert info.value.needed == 0.5 and info.value.left == pytest.approx(0.2)
    now[0] = 1.5
    with pytest.raises(Interrupted):
        prepare_world(many_boxes(), CONFIG, checkpoint=check)
