"""Map preparation in the worker (issue 18) and warm-start replanning (issue 20).

``HeldPreparation`` (test/ros_support.py) holds a map's preparation, polling its checkpoint,
so the tests decide when the map is ready.
"""
from __future__ import annotations

import time

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from moea_planner_interfaces.srv import PlanParetoSet
from rclpy.parameter import Parameter
from shapely.geometry import LineString, box

from ros_support import (HeldPlanner, HeldPreparation, grid_msg, plan_request, pose, poses_xy,
                         wait_until, wall_grid)
from test_ros_lifecycle import _box

pytestmark = pytest.mark.ros
Codes = PlanParetoSet.Response
START, GOAL = (0.0, 1.0), (7.0, 1.0)


def test_map_is_prepared_on_arrival_and_the_time_logged(ros_graph):
    _, probe = ros_graph(robot_radius=0.2)
    probe.pub_map.publish(grid_msg(wall_grid()))
    ready = probe.wait_for_log("map ready")
    assert ready, "no 'map ready' line"
    for part in ("world", "seeding", "boundary tiles", "safety grid"):
        assert part in ready[0].msg
    assert "prepared in" in ready[0].msg


def test_requests_during_preparation_wait_or_get_their_budget(ros_graph):
    """A request with a budget is answered within it while the map is still being prepared
    (the preparation yields to the queue, then resumes); a goal waiting for the map is
    cancelled within 0.2 s; a request without a budget waits for the map."""
    held = HeldPreparation()
    planner, probe = ros_graph(prepare=held)
    probe.pub_map.publish(grid_msg(wall_grid()))
    assert held.started.wait(10), "the preparation did not start"

    sent = time.monotonic()
    budgeted = probe.plan(GOAL, START, max_planning_time=0.3)
    took = time.monotonic() - sent
    assert budgeted.error_code in (Codes.NONE, Codes.TIMEOUT), budgeted.error_msg
    assert took <= 0.3 + 0.05, took
    goal = probe.send_goal(GOAL, START)
    assert goal.accepted.wait(10) and wait_until(lambda: len(planner._goal_jobs) == 1)
    requested = goal.cancel()
    goal.wait()
    assert goal.finished_at - requested <= 0.2 and goal.status == GoalStatus.STATUS_CANCELED
    done, future = probe.call_async(probe.plan_client, plan_request(GOAL, START))
    assert wait_until(lambda: len(planner.worker._pending) == 1)
    assert not done.wait(0.2), "a request without a budget did not wait for the map"

    held.release.set()
    assert done.wait(10) and future.result().error_code == Codes.NONE
    ready = probe.wait_for_log("map ready")
    assert ready and "yielded" in ready[0].msg


def test_only_a_map_parameter_change_rebuilds_the_map(ros_graph):
    """Parameters the World does not depend on (selection, seed, feedback_period) leave a
    preparation under way alone; robot_radius rebuilds and prepares the map again."""
    held = HeldPreparation()
    planner, probe = ros_graph(prepare=held)
    probe.pub_map.publish(grid_msg(wall_grid()))
    assert held.started.wait(10), "the preparation did not start"
    results = planner.set_parameters([Parameter("selection", value="safest"),
                                      Parameter("seed", value=11),
                                      Parameter("feedback_period", value=0.5)])
    assert all(r.successful for r in results)
    assert planner.worker._new_map is None, "a non-map parameter set a new map"
    held.release.set()
    ready = probe.wait_for_log("map ready")
    assert ready and "yielded" not in ready[0].msg, ready[0].msg

    assert planner.set_parameters([Parameter("robot_radius", value=0.1)])[0].successful
    assert len(probe.wait_for_log("map ready", count=2)) == 2, "robot_radius did not rebuild"
    assert planner.worker._world.robot_radius == 0.1


def test_budget_counts_from_arrival_behind_a_long_job(ros_graph):
    """A request queued behind a held plan gets TIMEOUT when its budget (counted from its
    arrival) ends, even though the worker never started it."""
    held = HeldPlanner()
    _, probe = ros_graph(held, workspace=[0.0, 0.0, 10.0, 10.0])
    first = probe.call_async(probe.plan_client, plan_request((9.0, 9.0), (1.0, 1.0)))
    assert held.goals.wait_for(1)
    sent = time.monotonic()
    late = probe.plan((8.0, 9.0), (1.0, 1.0), max_planning_time=0.2)
    assert late.error_code == Codes.TIMEOUT and "0.2 s" in late.error_msg
    assert time.monotonic() - sent <= 0.2 + 0.05
    held.release.set()
    done, future = first
    assert done.wait(10) and future.result().error_code == Codes.NONE


def _crosses(path_xy: np.ndarray, obstacle) -> bool:
    """Whether the path enters the obstacle's interior (touching its boundary is allowed)."""
    return LineString(path_xy).relate_pattern(obstacle, "T********")


def test_map_change_replans_the_standing_goal_warm_started(ros_graph):
    held = HeldPlanner()
    held.release.set()
    planner, probe = ros_graph(held)
    probe.pub_map.publish(grid_msg(wall_grid()))
    assert probe.wait_for_log("map ready")
    probe.pub_start.publish(pose(*START))
    assert wait_until(lambda: planner._start is not None)
    probe.pub_goal.publish(pose(*GOAL))
    assert probe.pareto_sets.wait_for(1), "the goal_pose plan was not published"
    first = probe.pareto_sets.messages[0]
    assert held.initial[0] is None

    # A box across the best route, beyond the gap: the old set collides there.
    best = poses_xy(first.paths[first.best_index].path)
    centre = best[-2] + 0.5 * (best[-1] - best[-2])
    assert np.linalg.norm(centre - GOAL) > 1.0
    probe.pub_obstacles.publish(_box(*centre, 0.6))
    obstacle = box(*(centre - 0.3), *(centre + 0.3))
    assert probe.pareto_sets.wait_for(2), "no replan after the map change"
    replanned = probe.pareto_sets.messages[1]
    assert len(held.initial) == 2 and len(held.initial[1].paths) == len(first.paths)
    for item in replanned.paths:
        xy = poses_xy(item.path)
        np.testing.assert_allclose(xy[[0, -1]], [START, GOAL])
        assert not _crosses(xy, obstacle), "a replanned path crosses the new box"
    line = probe.wait_for_log("(replan): the map changed")
    assert line and f"warm-started from {len(first.paths)} paths" in line[0].msg

    # The same markers again change nothing; with replan_on_change off, nothing replans.
    probe.pub_obstacles.publish(_box(*centre, 0.6))
    planner.set_parameters([Parameter("replan_on_change", value=False)])
    probe.pub_obstacles.publish(_box(*(centre + 0.2), 0.6))
    assert wait_until(lambda: planner._inputs.markers_version == 2)
    assert probe.plan(GOAL, START).error_code == Codes.NONE     # the queue is empty now
    assert len(probe.log_lines("(replan): the map changed")) == 1
    assert len(held.initial) == 3
