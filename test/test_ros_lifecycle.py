"""The managed node (issue 20): autostart, configure/activate/deactivate/cleanup, INACTIVE.

Transitions go through the node's own lifecycle services (as lifecycle_manager sends them).
"""
from __future__ import annotations

import pytest
from action_msgs.msg import GoalStatus
from lifecycle_msgs.msg import Transition
from moea_planner_interfaces.srv import PlanParetoSet
from visualization_msgs.msg import Marker, MarkerArray

from ros_support import HeldPlanner, grid_msg, plan_request, pose, wait_until, wall_grid

pytestmark = pytest.mark.ros
Codes = PlanParetoSet.Response
START, GOAL = (0.0, 1.0), (7.0, 1.0)


def _box(x: float, y: float, size: float) -> MarkerArray:
    m = Marker(type=Marker.CUBE, ns="test", id=1, action=Marker.ADD)
    m.header.frame_id = "map"
    m.pose.position.x, m.pose.position.y = x, y
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = size
    m.scale.z = 1.0
    return MarkerArray(markers=[m])


def test_autostart_false_waits_for_lifecycle_manager(ros_graph):
    planner, probe = ros_graph(autostart=False, connect=False)
    assert probe.state() == "unconfigured"
    assert planner.worker is None and not planner.get_subscriptions_info_by_topic("/map")
    assert probe.transition(Transition.TRANSITION_CONFIGURE)
    assert probe.state() == "inactive"
    probe.wait_connected()

    inactive = probe.plan(GOAL, START)
    assert inactive.error_code == Codes.INACTIVE and "not active" in inactive.error_msg
    run = probe.send_goal(GOAL, START).wait()
    assert run.status == GoalStatus.STATUS_ABORTED and run.result.error_code == Codes.INACTIVE
    probe.pub_map.publish(grid_msg(wall_grid()))          # maps are taken while inactive
    assert probe.wait_for_log("map ready")
    probe.pub_start.publish(pose(*START))
    assert wait_until(lambda: planner._start is not None)
    probe.pub_goal.publish(pose(*GOAL))
    assert probe.wait_for_log("goal_pose ignored: the planner is not active")

    assert probe.transition(Transition.TRANSITION_ACTIVATE)
    assert probe.state() == "active"
    response = probe.plan(GOAL, START)
    assert response.error_code == Codes.NONE, response.error_msg
    assert probe.pareto_sets.wait_for(1), "an active node publishes its results"


def test_deactivate_ends_plans_with_inactive_and_activate_serves_again(ros_graph):
    held = HeldPlanner()
    planner, probe = ros_graph(held)
    probe.pub_map.publish(grid_msg(wall_grid()))
    assert probe.wait_for_log("map ready")
    running = probe.call_async(probe.plan_client, plan_request(GOAL, START))
    assert held.goals.wait_for(1)
    queued = probe.send_goal((2.0, 7.0), START)
    assert queued.accepted.wait(10)
    assert probe.transition(Transition.TRANSITION_DEACTIVATE)
    done, future = running
    assert done.wait(10), "the running request was not answered"
    assert future.result().error_code == Codes.INACTIVE
    assert "deactivated" in future.result().error_msg
    queued.wait()
    assert queued.status == GoalStatus.STATUS_ABORTED
    assert queued.result.error_code == Codes.INACTIVE
    assert probe.plan(GOAL, START).error_code == Codes.INACTIVE

    held.release.set()
    assert probe.transition(Transition.TRANSITION_ACTIVATE)
    response = probe.plan(GOAL, START)
    assert response.error_code == Codes.NONE, response.error_msg


def test_cleanup_drops_the_map_and_configure_takes_it_again(ros_graph):
    """cleanup forgets grid, markers and start; after configure the latched grid arrives
    again, the (volatile) markers do not."""
    planner, probe = ros_graph()
    probe.pub_map.publish(grid_msg(wall_grid()))
    assert probe.wait_for_log("map ready")
    probe.pub_obstacles.publish(_box(5.5, 1.0, 1.0))       # across the direct route's end
    assert wait_until(lambda: len(planner._inputs.polygons) == 1)
    probe.pub_start.publish(pose(*START))
    assert wait_until(lambda: planner._start is not None)

    assert probe.transition(Transition.TRANSITION_DEACTIVATE)
    assert probe.transition(Transition.TRANSITION_CLEANUP)
    assert probe.state() == "unconfigured"
    assert planner._inputs.grid is None and planner._inputs.polygons == ()
    assert planner._start is None and planner.worker is None or not planner.worker.is_alive()

    assert probe.transition(Transition.TRANSITION_CONFIGURE)
    assert probe.transition(Transition.TRANSITION_ACTIVATE)
    probe.wait_connected()
    assert wait_until(lambda: planner._inputs.grid is not None), "latched map not re-received"
    assert probe.plan(GOAL).error_code == Codes.INVALID_REQUEST     # the start was dropped
    response = probe.plan(GOAL, START)
    assert response.error_code == Codes.NONE, response.error_msg
    assert planner._inputs.polygons == ()


def test_invalid_parameter_fails_configure_with_the_reason(ros_graph):
    planner, probe = ros_graph(autostart=False, connect=False, operators__safety=1.5)
    assert not probe.transition(Transition.TRANSITION_CONFIGURE)
    assert probe.state() == "unconfigured"
    failed = probe.wait_for_log("configure failed")
    assert failed and "operators.safety" in failed[0].msg and "1.5" in failed[0].msg


def test_autostart_is_read_only(ros_graph):
    planner, _ = ros_graph()
    from rclpy.parameter import Parameter

    result = planner.set_parameters([Parameter("autostart", value=False)])[0]
    assert not result.successful and "read-only" in result.reason
    assert [p.value for p in planner.get_parameters(["autostart"])] == [True]
