"""planner_node in-process: topics, services, errors, parameters, preemption, shutdown.

Issue 3 tests (a)-(g). Every node lives in its own rclpy Context; executors spin in a thread
(test/ros_support.py); waits are Event/Condition waits with a generous deadline.
"""
from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np
import pytest
from geometry_msgs.msg import Point, PoseWithCovarianceStamped
from moea_planner_interfaces.srv import PlanParetoSet
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import Log
from rclpy.parameter import Parameter
from visualization_msgs.msg import Marker, MarkerArray

from moea_planner.core import Planner, evaluate_path
from moea_planner.core.occupancy import grid_world
from ros_support import (ORIGIN, RESOLUTION, TIMEOUT, HeldPlanner, blocked_samples, grid_msg,
                         plan_request, pose, poses_xy, recording_planner,
                         remote_parameter_setter, wait_until, wall_grid)
from test_ros_select import _graph as select_graph
from test_ros_select import _plan as plan_ok

pytestmark = pytest.mark.ros
Codes = PlanParetoSet.Response
START, GOAL = (0.0, 1.0), (7.0, 1.0)
PREEMPTING_GOAL = (2.0, 7.0)


def test_topics_map_start_goal_publish_every_output(ros_graph):
    """(a) OccupancyGrid + initialpose + goal_pose -> ParetoSet, Paths, plan, markers."""
    planner, probe = ros_graph()
    grid = wall_grid()
    probe.pub_map.publish(grid_msg(grid))
    assert wait_until(lambda: planner._inputs.grid is not None), "map not received"
    initial = PoseWithCovarianceStamped()
    initial.header.frame_id = "map"
    initial.pose.pose = pose(*START).pose
    probe.pub_initialpose.publish(initial)
    assert wait_until(lambda: planner._start is not None), "initialpose not received"
    probe.pub_goal.publish(pose(*GOAL, yaw=math.pi / 2))

    assert probe.pareto_sets.wait_for(1) and probe.plans.wait_for(1) and probe.markers.wait_for(1)
    pareto = probe.pareto_sets.messages[0]
    n = len(pareto.paths)
    assert n >= 1 and pareto.header.frame_id == "map"
    assert probe.paths.wait_for(n)
    assert len(probe.paths.messages) == n
    assert len({(p.header.stamp.sec, p.header.stamp.nanosec) for p in probe.paths.messages}) == 1

    world = grid_world(grid.astype(np.int8), RESOLUTION, ORIGIN)
    lengths = []
    for item, published in zip(pareto.paths, probe.paths.messages):
        xy = poses_xy(item.path)
        np.testing.assert_allclose(xy, poses_xy(published))
        np.testing.assert_allclose(xy[0], START)
        np.testing.assert_allclose(xy[-1], GOAL)
        assert len(blocked_samples(xy, grid)) == 0, f"path crosses an obstacle: {xy}"
        length, safety, smoothness_deg = evaluate_path(world, xy)   # the core's degrees
        np.testing.assert_allclose([length, safety, math.radians(smoothness_deg)],
                                   [item.length, item.safety, item.smoothness], atol=1e-6)
        last = item.path.poses[-1].pose.orientation
        assert math.isclose(2 * math.atan2(last.z, last.w), math.pi / 2, abs_tol=1e-9)
        lengths.append(item.length)
    assert lengths == sorted(lengths)
    # The wall forces a detour through the gap: every path is longer than the straight line.
    assert min(lengths) > math.dist(START, GOAL) + 1.0

    # plan: the selected path (the selection parameter's default, knee = the best compromise).
    assert pareto.preference == "knee" and pareto.selected_index == pareto.best_index
    selected = poses_xy(pareto.paths[pareto.selected_index].path)
    np.testing.assert_allclose(poses_xy(probe.plans.messages[0]), selected)
    markers = probe.markers.messages[0].markers
    assert markers[0].action == Marker.DELETEALL
    strips = markers[1:]
    assert len(strips) == n and all(m.type == Marker.LINE_STRIP for m in strips)
    widths = [m.scale.x for m in strips]
    assert widths[pareto.selected_index] == max(widths) and widths.count(max(widths)) == 1


def _marker(kind, mid, *, x=0.0, y=0.0, sx=0.0, sy=0.0, points=(), ns="obstacles"):
    m = Marker(type=kind, id=mid, ns=ns, action=Marker.ADD)
    m.header.frame_id = "map"
    m.pose.position.x, m.pose.position.y = x, y
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = sx, sy, 1.0
    m.points = [Point(x=float(px), y=float(py)) for px, py in points]
    return m


def test_marker_obstacles_polygon_only_workspace(ros_graph):
    """(b) MarkerArray polygons with the workspace parameter; DELETE and DELETEALL."""
    planner, probe = ros_graph(workspace=[0.0, 0.0, 10.0, 10.0])
    # A CUBE wall across the straight line, a CYLINDER and a LINE_STRIP triangle beside it.
    probe.pub_obstacles.publish(MarkerArray(markers=[
        _marker(Marker.CUBE, 1, x=5.0, y=4.0, sx=1.0, sy=8.0),
        _marker(Marker.CYLINDER, 2, x=2.5, y=8.5, sx=1.0, sy=1.0),
        _marker(Marker.LINE_STRIP, 3, points=[(7, 6), (9, 6), (8, 9)]),
    ]))
    assert wait_until(lambda: len(planner._inputs.polygons) == 3)
    response = probe.plan((9.0, 1.0), (1.0, 1.0))
    assert response.error_code == Codes.NONE, response.error_msg
    for item in response.pareto_set.paths:
        xy = poses_xy(item.path)
        np.testing.assert_allclose(xy[[0, -1]], [(1.0, 1.0), (9.0, 1.0)])
        samples = np.concatenate([np.linspace(a, b, 200) for a, b in zip(xy[:-1], xy[1:])])
        in_cube = (np.abs(samples[:, 0] - 5.0) < 0.5 - 1e-6) & (samples[:, 1] < 8.0 - 1e-6)
        assert not in_cube.any(), "path crosses the CUBE"
        assert (np.hypot(samples[:, 0] - 2.5, samples[:, 1] - 8.5) > 0.49).all()
        assert ((samples >= -1e-9) & (samples <= 10 + 1e-9)).all(), "path leaves the workspace"
        assert xy[:, 1].max() >= 8.0 - 1e-6   # the wall spans y 0..8: around its top end

    delete = Marker(ns="obstacles", id=1, action=Marker.DELETE)
    probe.pub_obstacles.publish(MarkerArray(markers=[delete]))
    assert wait_until(lambda: len(planner._inputs.polygons) == 2)
    probe.pub_obstacles.publish(MarkerArray(markers=[Marker(action=Marker.DELETEALL)]))
    assert wait_until(lambda: len(planner._inputs.polygons) == 0)
    response = probe.plan((9.0, 1.0), (1.0, 1.0))
    assert response.error_code == Codes.NONE, response.error_msg
    shortest = response.pareto_set.paths[0]
    assert math.isclose(shortest.length, 8.0, rel_tol=1e-9)   # the straight line is back


def test_services_plan_and_get_plan(ros_graph):
    """(c) ~/plan returns the set (max_paths honoured); ~/get_plan the selected path."""
    planner, probe = ros_graph()
    grid = wall_grid()
    probe.pub_map.publish(grid_msg(grid))
    assert wait_until(lambda: planner._inputs.grid is not None)
    full = probe.plan(GOAL, START)
    assert full.error_code == Codes.NONE and full.error_msg == ""
    assert full.pareto_set.generations == 4
    assert full.pareto_set.planning_time.sec + full.pareto_set.planning_time.nanosec > 0
    assert len(full.pareto_set.paths) >= 2, "need a set of several paths for max_paths"
    limited = probe.plan(GOAL, START, max_paths=1)
    assert limited.error_code == Codes.NONE and len(limited.pareto_set.paths) == 1
    assert limited.pareto_set.best_index == limited.pareto_set.selected_index == 0
    # Same seed parameter -> identical set, so the single path is the selected one of the
    # full set (knee: the best compromise).
    best = full.pareto_set.paths[full.pareto_set.selected_index]
    np.testing.assert_allclose(poses_xy(limited.pareto_set.paths[0].path), poses_xy(best.path))

    request = GetPlan.Request(start=pose(*START), goal=pose(*GOAL))
    got = probe.call(probe.get_plan_client, request)
    assert got.plan.header.frame_id == "map"
    np.testing.assert_allclose(poses_xy(got.plan), poses_xy(best.path))
    # use_start false and GetPlan with an empty start frame use the latest start topic.
    probe.pub_start.publish(pose(*START))
    assert wait_until(lambda: planner._start is not None)
    assert probe.plan(GOAL).error_code == Codes.NONE
    request = GetPlan.Request(goal=pose(*GOAL))
    assert len(probe.call(probe.get_plan_client, request).plan.poses) >= 2


def test_bad_inputs_give_their_error_code_and_node_keeps_serving(ros_graph):
    """(d) no map, start occupied, goal outside, wrong frame, NaN pose, no path."""
    planner, probe = ros_graph()
    no_map = probe.plan(GOAL, START)
    assert no_map.error_code == Codes.NO_MAP and "map" in no_map.error_msg
    assert probe.plan(GOAL).error_code == Codes.INVALID_REQUEST   # no start topic yet
    probe.pub_map.publish(grid_msg(wall_grid()))
    assert wait_until(lambda: planner._inputs.grid is not None)

    cases = [
        ((GOAL, (4.0, 1.0)), Codes.START_OCCUPIED, "start (4, 1)"),
        (((20.0, 1.0), START), Codes.GOAL_OUTSIDE_MAP, "goal (20, 1)"),
        (((7.5, -1.5), START), Codes.GOAL_OCCUPIED, "goal (7.5, -1.5)"),   # unknown cells
        (((float("nan"), 1.0), START), Codes.INVALID_REQUEST, "nan"),
    ]
    for (goal, start), code, text in cases:
        response = probe.plan(goal, start)
        assert response.error_code == code, (goal, start, response.error_msg)
        assert text in response.error_msg and len(response.pareto_set.paths) == 0
    wrong = probe.plan(GOAL, START, frame="odom")
    assert wrong.error_code == Codes.INVALID_REQUEST and "'odom'" in wrong.error_msg
    bad_budget = probe.plan(GOAL, START, max_planning_time=-1.0)
    assert bad_budget.error_code == Codes.INVALID_REQUEST

    probe.pub_map.publish(grid_msg(wall_grid(gap=False)))
    assert wait_until(lambda: not (planner._inputs.grid.data[30:34, 18:22] == 0).any())
    no_path = probe.plan(GOAL, START)
    assert no_path.error_code == Codes.NO_VALID_PATH, no_path.error_msg

    probe.pub_map.publish(grid_msg(wall_grid()))
    assert wait_until(lambda: (planner._inputs.grid.data[30:34, 18:22] == 0).all())
    assert probe.plan(GOAL, START).error_code == Codes.NONE   # still serving
    assert planner.worker.is_alive()


def test_map_in_wrong_frame_is_rejected(ros_graph):
    planner, probe = ros_graph()
    probe.pub_map.publish(grid_msg(wall_grid(), frame="odom"))
    probe.pub_map.publish(grid_msg(wall_grid()))
    assert wait_until(lambda: planner._inputs.grid is not None)
    assert planner._inputs.grid_version == 1   # only the 'map' one was taken


def test_set_parameters_rejects_with_reason_and_applies_to_next_plan(ros_graph):
    """(e) operators.safety = 1.5 rejected with a reason; 0.2 accepted and used next."""
    seen = []
    planner, probe = ros_graph(recording_planner(seen), workspace=[0.0, 0.0, 10.0, 10.0])
    set_remote = remote_parameter_setter(probe)

    rejected = set_remote("operators.safety", 1.5)
    assert not rejected.successful and "operators.safety" in rejected.reason
    assert planner.gate.settings.config.p_safety == 0.5
    bad_pair = set_remote("random_rotation_points", [3, 1])
    assert not bad_pair.successful and "random_rotation_points" in bad_pair.reason
    colour = set_remote("marker_colour_by", "colour")
    assert not colour.successful and "marker_colour_by" in colour.reason
    frame = set_remote("frame_id", "odom")
    assert not frame.successful and "read-only" in frame.reason
    assert set_remote("operators.safety", 0.2).successful
    assert set_remote("generations", 2).successful

    response = probe.plan((9.0, 9.0), (1.0, 1.0))
    assert response.error_code == Codes.NONE, response.error_msg
    assert seen[-1].p_safety == 0.2 and seen[-1].generations == 2
    assert response.pareto_set.generations == 2


def test_invalid_startup_parameter_is_a_clear_error(ros_context):
    from moea_planner.core import ConfigError
    from ros_support import make_planner

    with pytest.raises(ConfigError, match="velocity_fraction=0.0: must be in"):
        make_planner(ros_context, velocity_fraction=0.0)
    with pytest.raises(ConfigError, match=r"operators.safety=1.5: .*out of range"):
        make_planner(ros_context, operators__safety=1.5)
    with pytest.raises(ConfigError, match=r"workspace=\[0, 0, 1, 1\]: wrong type.*DOUBLE_ARRAY"):
        make_planner(ros_context, workspace=[0, 0, 1, 1])


def test_new_goal_preempts_a_long_plan(ros_graph):
    """(f) a goal during a long topic-started plan cancels it; the newer result arrives."""
    planner, probe = ros_graph(workspace=[0.0, 0.0, 10.0, 10.0], generations=10**9)
    probe.pub_start.publish(pose(1.0, 1.0))
    assert wait_until(lambda: planner._start is not None)
    probe.pub_goal.publish(pose(9.0, 9.0))
    assert planner.worker.wait_busy(TIMEOUT), "the first plan did not start"
    planner.set_parameters([Parameter("generations", value=3)])
    probe.pub_goal.publish(pose(2.0, 9.0))
    assert probe.pareto_sets.wait_for(1), "no result after preemption"
    pareto = probe.pareto_sets.messages[0]
    assert pareto.generations == 3
    for item in pareto.paths:
        np.testing.assert_allclose(poses_xy(item.path)[-1], (2.0, 9.0))


def test_shutdown_mid_plan_answers_cancelled_within_a_second(ros_graph):
    """(g) destroying the node mid-plan cancels it: the waiting request gets CANCELLED and
    the worker thread is gone when shutdown() returns (it joins with a 1 s deadline)."""
    planner, probe = ros_graph(workspace=[0.0, 0.0, 10.0, 10.0], generations=10**9)
    from ros_support import plan_request

    done, future = probe.call_async(probe.plan_client, plan_request((9.0, 9.0), (1.0, 1.0)))
    assert planner.worker.wait_busy(TIMEOUT)
    queued, queued_future = probe.call_async(probe.plan_client,
                                             plan_request((8.0, 9.0), (1.0, 1.0)))
    assert planner.shutdown(timeout=1.0), "worker or service callbacks still running"
    assert not planner.worker.is_alive()
    assert done.wait(TIMEOUT)
    assert future.result().error_code == Codes.CANCELLED
    assert queued.wait(TIMEOUT)
    assert queued_future.result().error_code == Codes.CANCELLED


def test_request_is_answered_even_if_the_plan_ignores_cancel(ros_graph):
    """A planner stuck in a step that polls no cancel flag still gets its request answered
    with CANCELLED at shutdown; shutdown() reports that the worker did not end in time."""
    release = threading.Event()
    entered = threading.Event()

    def stuck_plan(*args, **kwargs):
        entered.set()
        release.wait(TIMEOUT)
        return Planner(*args, **kwargs)

    planner, probe = ros_graph(stuck_plan, workspace=[0.0, 0.0, 10.0, 10.0])
    from ros_support import plan_request

    try:
        done, future = probe.call_async(probe.plan_client, plan_request((9.0, 9.0), (1.0, 1.0)))
        assert entered.wait(TIMEOUT)
        assert not planner.shutdown(timeout=0.5)
        assert done.wait(TIMEOUT) and future.result().error_code == Codes.CANCELLED
    finally:
        release.set()
    assert wait_until(lambda: not planner.worker.is_alive())


# ----------------------------------------------------------------------- issue 21
def _plan_on_goal_topic(probe, held, goal) -> None:
    """Publish ``goal`` on goal_pose until the (held) planner starts planning it: the start
    published just before may arrive after the goal, which is then logged as not planned."""
    started = len(held.goals.messages)
    for _ in range(5):
        rejected = len(probe.log_lines("goal not planned"))
        probe.pub_goal.publish(pose(*goal))
        assert wait_until(lambda: len(held.goals.messages) > started
                          or len(probe.log_lines("goal not planned")) > rejected), \
            "the goal was neither planned nor rejected"
        if len(held.goals.messages) > started:
            return
    raise AssertionError(f"the planner never started planning the goal {goal}")


def _preempt_a_topic_plan(probe, held) -> None:
    """Start a held plan from goal_pose and preempt it with a second goal_pose, whose plan
    is then held in turn; return once the first plan's CANCELLED outcome is logged (info)."""
    probe.pub_start.publish(pose(*START))
    _plan_on_goal_topic(probe, held, GOAL)
    probe.pub_goal.publish(pose(*PREEMPTING_GOAL))
    assert held.goals.wait_for(2), "the preempting goal was not planned"
    cancelled = probe.wait_for_log("(topic) CANCELLED")
    assert cancelled and cancelled[0].level == Log.INFO and "preempted" in cancelled[0].msg


def _map_ready(probe, grid) -> None:
    probe.pub_map.publish(grid_msg(grid))
    assert probe.wait_for_log("map: 40 x 40 cells"), "map not received"


def test_rejected_request_after_a_preempted_goal_is_answered(ros_graph):
    """Issue 21 (a): a preempted topic plan (its outcome logged at info), then a ~/plan
    request in frame 'odom' (rejected, logged at warning): the request is answered and the
    node keeps planning."""
    held = HeldPlanner()
    _, probe = ros_graph(held, robot_radius=0.2)
    _map_ready(probe, wall_grid())
    _preempt_a_topic_plan(probe, held)

    wrong = probe.plan(GOAL, START, frame="odom")
    assert wrong is not None, "no answer to the request rejected after the preemption"
    assert wrong.error_code == Codes.INVALID_REQUEST and "'odom'" in wrong.error_msg
    held.release.set()
    assert probe.pareto_sets.wait_for(1), "the preempting goal's result was not published"
    for item in probe.pareto_sets.messages[0].paths:
        np.testing.assert_allclose(poses_xy(item.path)[-1], PREEMPTING_GOAL)
    response = probe.plan(GOAL, START)
    assert response is not None and response.error_code == Codes.NONE


def test_occupied_goal_after_a_preempted_goal_keeps_the_node_serving(ros_graph):
    """Issue 21 (b): the same preemption, then a goal_pose inside an obstacle (its outcome
    logged at warning): the node keeps answering requests."""
    held = HeldPlanner()
    _, probe = ros_graph(held, robot_radius=0.2)
    _map_ready(probe, wall_grid())
    _preempt_a_topic_plan(probe, held)
    held.release.set()
    assert probe.pareto_sets.wait_for(1), "the preempting goal's result was not published"

    probe.pub_goal.publish(pose(4.0, 1.0))   # inside the wall
    occupied = probe.wait_for_log("(topic) GOAL_OCCUPIED")
    answers = [probe.plan(GOAL, START) for _ in range(2)]
    assert all(a is not None for a in answers), f"requests left unanswered: {answers}"
    assert [a.error_code for a in answers] == [Codes.NONE] * 2
    assert occupied and occupied[0].level == Log.WARN and "goal (4, 1)" in occupied[0].msg


def test_requests_queued_at_shutdown_after_an_error_answer_get_cancelled(ros_graph):
    """Issue 21 (c): after a request answered with an error code, shutdown answers the
    running and every queued request within its one-second deadline (CANCELLED; an empty
    path for ~/get_plan)."""
    held = HeldPlanner()
    planner, probe = ros_graph(held, workspace=[0.0, 0.0, 10.0, 10.0])
    wrong = probe.plan((9.0, 9.0), (1.0, 1.0), frame="odom")
    assert wrong.error_code == Codes.INVALID_REQUEST

    running = probe.call_async(probe.plan_client, plan_request((9.0, 9.0), (1.0, 1.0)))
    assert held.goals.wait_for(1), "the first request was not planned"
    queued = [probe.call_async(probe.plan_client, plan_request((8.0, y), (1.0, 1.0)))
              for y in (8.0, 9.0)]
    queued_get_plan = probe.call_async(
        probe.get_plan_client, GetPlan.Request(start=pose(1.0, 1.0), goal=pose(7.0, 9.0)))
    closed = []   # shutdown() in a thread of its own, as main() runs it
    closer = threading.Thread(target=lambda: closed.append(planner.shutdown(timeout=1.0)))
    closer.start()
    for done, future in [running, *queued]:
        assert done.wait(TIMEOUT), "a request was never answered"
        assert future.result().error_code == Codes.CANCELLED, future.result().error_msg
    done, future = queued_get_plan
    assert done.wait(TIMEOUT), "the ~/get_plan request was never answered"
    assert len(future.result().plan.poses) == 0
    closer.join(TIMEOUT)
    assert closed == [True], "worker or service callbacks still running after 1 s"


def test_unexpected_exception_in_a_service_callback_is_answered(ros_graph):
    """An exception raised while a response is built is logged and answered (UNKNOWN for
    ~/plan, an empty path for ~/get_plan); the node keeps serving."""
    broken = [2]   # the first two plans claim a best path that does not exist

    class BadBestIndex(Planner):
        def result(self):
            result = super().result()
            if broken[0]:
                broken[0] -= 1
                result = dataclasses.replace(result, best_index=len(result.paths))
            return result

    bad_best_index = BadBestIndex

    _, probe = ros_graph(bad_best_index, workspace=[0.0, 0.0, 10.0, 10.0])
    failed = probe.plan((9.0, 9.0), (1.0, 1.0))
    assert failed is not None, "no answer after the exception"
    assert failed.error_code == Codes.UNKNOWN and "ValueError" in failed.error_msg
    got = probe.call(probe.get_plan_client,
                     GetPlan.Request(start=pose(1.0, 1.0), goal=pose(9.0, 9.0)))
    assert got is not None and len(got.plan.poses) == 0
    logged = probe.wait_for_log("Traceback")
    assert logged and logged[0].level == Log.ERROR and "ValueError" in logged[0].msg
    assert probe.plan((9.0, 9.0), (1.0, 1.0)).error_code == Codes.NONE


@pytest.mark.parametrize("value", [120, -5])
def test_grid_with_a_value_outside_the_occupancy_range_keeps_the_good_map(ros_graph, value):
    """Issue 21 item 4: a grid with a value outside -1..100 is rejected on arrival with an
    error naming the value and its cell; plans keep using the previous good map."""
    _, probe = ros_graph()
    _map_ready(probe, wall_grid())
    bad = wall_grid()
    bad[30, 5] = value
    probe.pub_map.publish(grid_msg(bad))
    assert wait_until(lambda: probe.log_lines("map rejected")
                      or len(probe.log_lines("map: 40 x 40 cells")) > 1)
    rejected = probe.log_lines("map rejected")
    assert rejected, "the bad grid was taken"
    assert rejected[0].level == Log.ERROR
    assert f"map value {value} at row 30, column 5" in rejected[0].msg
    response = probe.plan(GOAL, START)
    assert response.error_code == Codes.NONE, response.error_msg
    for item in response.pareto_set.paths:
        assert len(blocked_samples(poses_xy(item.path), wall_grid())) == 0


def test_bad_requests_are_answered_at_once_while_a_plan_runs(ros_graph):
    """Issue 20: five concurrent requests during a long plan: the bad ones are answered at
    once (they no longer queue behind the plan); the good ones in order when it ends."""
    held = HeldPlanner()
    _, probe = ros_graph(held, workspace=[0.0, 0.0, 10.0, 10.0])
    running = probe.call_async(probe.plan_client, plan_request((9.0, 9.0), (1.0, 1.0)))
    assert held.goals.wait_for(1)
    good = probe.call_async(probe.plan_client, plan_request((8.0, 9.0), (1.0, 1.0)))
    bad = [probe.call_async(probe.plan_client, request) for request in (
        plan_request((9.0, 9.0), (1.0, 1.0), frame="odom"),
        plan_request((math.nan, 9.0), (1.0, 1.0)),
        plan_request((9.0, 9.0), (1.0, 1.0), max_planning_time=-1.0))]
    for done, future in bad:
        assert done.wait(TIMEOUT) and future.result().error_code == Codes.INVALID_REQUEST
    assert not running[0].is_set() and not good[0].is_set(), "the held plan did not hold"
    held.release.set()
    for done, future in (running, good):
        assert done.wait(TIMEOUT) and future.result().error_code == Codes.NONE
    assert held.goals.messages == [(9.0, 9.0), (8.0, 9.0)]


def test_a_request_budget_tells_the_planner_how_much_time_is_left(ros_graph):
    """The node's termination reports the time left of a request's budget (so the planner
    can refuse a step that would overrun it); without a budget there is no limit."""
    left = []

    def recording(*args, termination, **kwargs):
        left.append(termination.remaining())
        return Planner(*args, termination=termination, **kwargs)

    _, probe = select_graph(ros_graph, recording)
    plan_ok(probe, max_planning_time=5.0)
    plan_ok(probe)
    assert 0.0 < left[0] <= 5.0 and left[1] == math.inf
