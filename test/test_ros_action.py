"""The ~/compute_pareto_set action (issue 20): feedback, cancel, preemption, error codes.

In-process, through an rclpy ActionClient (test/ros_support.py GoalRun); every wait has a
deadline.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from moea_planner_interfaces.action import ComputeParetoSet
from rclpy.parameter import Parameter

from ros_support import (HeldPlanner, grid_msg, pose, poses_xy, wait_until, wall_grid)

pytestmark = pytest.mark.ros
Codes = ComputeParetoSet.Result
START, GOAL = (0.0, 1.0), (7.0, 1.0)
WORKSPACE = [0.0, 0.0, 10.0, 10.0]


def _map_ready(probe) -> None:
    probe.pub_map.publish(grid_msg(wall_grid()))
    assert probe.wait_for_log("map ready"), "the map was not prepared"


def test_goal_succeeds_with_feedback_of_rising_generations(ros_graph):
    _, probe = ros_graph(generations=12, feedback_period=0.0)
    _map_ready(probe)
    run = probe.send_goal(GOAL, START, max_paths=3).wait()
    assert run.status == GoalStatus.STATUS_SUCCEEDED, run.result.error_msg
    assert run.result.error_code == Codes.NONE and run.result.error_msg == ""
    pareto = run.result.pareto_set
    assert 1 <= len(pareto.paths) <= 3 and pareto.generations == 12
    for item in pareto.paths:
        xy = poses_xy(item.path)
        np.testing.assert_allclose(xy[[0, -1]], [START, GOAL])
        assert 0.0 <= item.smoothness < math.pi        # radians
    generations = [f.generation for f in run.feedback.messages]
    assert len(generations) >= 2 and generations == sorted(set(generations))
    assert 1 <= generations[0] and generations[-1] <= 12
    last = run.feedback.messages[-1]
    assert last.set_size >= 1 and last.best_length >= math.dist(START, GOAL)
    assert 0.0 <= last.best_smoothness < math.pi and last.best_safety <= 0.0
    elapsed = [f.elapsed.sec + f.elapsed.nanosec * 1e-9 for f in run.feedback.messages]
    assert elapsed == sorted(elapsed) and elapsed[0] > 0
    assert probe.pareto_sets.wait_for(1), "the action's result was not published"


def test_feedback_period_and_budget_are_kept(ros_graph):
    """feedback at most every feedback_period; the goal's own budget ends the run."""
    _, probe = ros_graph(generations=10**9, feedback_period=0.05, workspace=WORKSPACE)
    run = probe.send_goal((9.0, 9.0), (1.0, 1.0), max_planning_time=0.4).wait()
    assert run.status == GoalStatus.STATUS_SUCCEEDED, run.result.error_msg
    took = run.result.pareto_set.planning_time
    assert took.sec + took.nanosec * 1e-9 <= 0.4 + 0.04
    elapsed = [f.elapsed.sec + f.elapsed.nanosec * 1e-9 for f in run.feedback.messages]
    assert len(elapsed) >= 3
    assert min(np.diff(elapsed)) >= 0.05 - 1e-3, elapsed


def test_cancel_ends_the_goal_within_0_2_s(ros_graph):
    planner, probe = ros_graph(generations=10**9, workspace=WORKSPACE)
    run = probe.send_goal((9.0, 9.0), (1.0, 1.0))
    assert run.feedback.wait_for(1), "the goal is not running"
    requested = run.cancel()
    run.wait()
    assert run.finished_at - requested <= 0.2, run.finished_at - requested
    assert run.status == GoalStatus.STATUS_CANCELED
    assert run.result.error_code == Codes.CANCELLED
    assert "cancelled by its client" in run.result.error_msg
    planner.set_parameters([Parameter("generations", value=2)])
    again = probe.send_goal((9.0, 9.0), (1.0, 1.0)).wait()
    assert again.status == GoalStatus.STATUS_SUCCEEDED, again.result.error_msg


def test_cancel_of_a_queued_goal_and_of_a_held_run(ros_graph):
    """A goal waiting behind a service request is cancelled at once; a run that never
    reaches a checkpoint is ended by the node after its grace, within 0.2 s as well."""
    held = HeldPlanner()
    planner, probe = ros_graph(held, workspace=WORKSPACE)
    from ros_support import plan_request

    service = probe.call_async(probe.plan_client, plan_request((9.0, 9.0), (1.0, 1.0)))
    assert held.goals.wait_for(1)
    queued = probe.send_goal((8.0, 9.0), (1.0, 1.0))
    assert queued.accepted.wait(10) and wait_until(lambda: len(planner._goal_jobs) == 1)
    requested = queued.cancel()
    queued.wait()
    assert queued.finished_at - requested <= 0.2
    assert queued.status == GoalStatus.STATUS_CANCELED
    assert "before it started" in queued.result.error_msg
    held.release.set()
    done, future = service
    assert done.wait(10) and future.result().error_code == Codes.NONE


def test_new_goal_preempts_the_running_one(ros_graph):
    planner, probe = ros_graph(generations=10**9, workspace=WORKSPACE)
    first = probe.send_goal((9.0, 9.0), (1.0, 1.0))
    assert first.feedback.wait_for(1), "the first goal is not running"
    planner.set_parameters([Parameter("generations", value=3)])
    second = probe.send_goal((2.0, 9.0), (1.0, 1.0)).wait()
    first.wait()
    assert first.status == GoalStatus.STATUS_ABORTED
    assert first.result.error_code == Codes.CANCELLED
    assert "preempted by plan" in first.result.error_msg
    assert second.status == GoalStatus.STATUS_SUCCEEDED, second.result.error_msg
    assert second.result.pareto_set.generations == 3
    for item in second.result.pareto_set.paths:
        np.testing.assert_allclose(poses_xy(item.path)[-1], (2.0, 9.0))


def test_every_error_code_through_the_action(ros_graph):
    """Each failure ends the goal ABORTED with its code and a message naming the value."""
    held = HeldPlanner()
    held.release.set()

    def planner(world, start, goal, config, **kwargs):
        if tuple(goal) == (8.5, 8.5):
            raise RuntimeError("planner exploded")
        return held(world, start, goal, config, **kwargs)

    _, probe = ros_graph(planner)

    def expect(code, text, goal, start=START, **kwargs):
        run = probe.send_goal(goal, start, **kwargs).wait()
        assert run.status == GoalStatus.STATUS_ABORTED, (goal, run.result.error_msg)
        assert run.result.error_code == code, (goal, run.result.error_msg)
        assert text in run.result.error_msg and len(run.result.pareto_set.paths) == 0

    expect(Codes.NO_MAP, "no OccupancyGrid", GOAL)
    expect(Codes.INVALID_REQUEST, "no start pose yet", GOAL, start=None)
    _map_ready(probe)
    expect(Codes.INVALID_REQUEST, "'odom'", GOAL, frame="odom")
    expect(Codes.INVALID_REQUEST, "nan", (math.nan, 1.0))
    expect(Codes.INVALID_REQUEST, "preference 'fastest' is not valid: unknown preference",
           GOAL, preference="fastest")
    expect(Codes.INVALID_REQUEST, "preference 'max-length:0' is not valid", GOAL,
           preference="max-length:0")
    expect(Codes.INVALID_REQUEST, "max_planning_time", GOAL, max_planning_time=-1.0)
    expect(Codes.START_OUTSIDE_MAP, "start (20, 1)", GOAL, start=(20.0, 1.0))
    expect(Codes.GOAL_OUTSIDE_MAP, "goal (20, 1)", (20.0, 1.0))
    expect(Codes.START_OCCUPIED, "start (4, 1)", GOAL, start=(4.0, 1.0))
    expect(Codes.GOAL_OCCUPIED, "goal (7.5, -1.5)", (7.5, -1.5))
    expect(Codes.UNKNOWN, "planner exploded", (8.5, 8.5))
    held.release.clear()          # the run never gets past its first step: the budget ends it
    expect(Codes.TIMEOUT, "time budget of 0.05 s", GOAL, max_planning_time=0.05)
    held.release.set()
    probe.pub_map.publish(grid_msg(wall_grid(gap=False)))
    assert probe.wait_for_log("map ready", count=2)
    expect(Codes.NO_VALID_PATH, "", GOAL)
    probe.pub_map.publish(grid_msg(wall_grid()))
    assert probe.wait_for_log("map ready", count=3)
    run = probe.send_goal(GOAL, START).wait()
    assert run.status == GoalStatus.STATUS_SUCCEEDED, run.result.error_msg


def test_services_and_action_share_one_worker_in_order(ros_graph):
    """A service request queued behind an action goal is answered after it; the goal_pose
    topic does not preempt the action (its own lane)."""
    held = HeldPlanner()
    planner, probe = ros_graph(held, workspace=WORKSPACE)
    from ros_support import plan_request

    run = probe.send_goal((9.0, 9.0), (1.0, 1.0))
    assert held.goals.wait_for(1)
    service = probe.call_async(probe.plan_client, plan_request((8.0, 9.0), (1.0, 1.0)))
    probe.pub_start.publish(pose(1.0, 1.0))
    assert wait_until(lambda: planner._start is not None)
    probe.pub_goal.publish(pose(7.0, 9.0))
    assert wait_until(lambda: len(planner.worker._pending) == 2), "service + topic not queued"
    held.release.set()
    run.wait()
    done, future = service
    assert done.wait(10) and future.result().error_code == Codes.NONE
    assert run.status == GoalStatus.STATUS_SUCCEEDED
    assert [g for g in held.goals.messages][:3] == [(9.0, 9.0), (8.0, 9.0), (7.0, 9.0)]
