"""Choosing from the Pareto set over ROS (issue 19): preferences in requests and the
``selection`` parameter, ``~/select`` without replanning, route ids and alternatives, and the
representative ``max_paths`` subset.

In-process as the other node tests (test/ros_support.py); every expectation is recomputed
from the returned message with the core's own functions (``parse_preference(...).select`` on
the message's objectives, smoothness in radians, as a client would).
"""
from __future__ import annotations

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from lifecycle_msgs.msg import Transition
from moea_planner_interfaces.srv import PlanParetoSet, SelectPath
from nav_msgs.srv import GetPlan
from rclpy.parameter import Parameter
from visualization_msgs.msg import Marker, MarkerArray

from moea_planner.core import Planner
from moea_planner.core.selection import (extremes, keep_representative, parse_preference,
                                         route_alternatives)
from ros_support import HeldPlanner, objectives, plan_request, pose, poses_xy, wait_until

pytestmark = pytest.mark.ros
Codes = PlanParetoSet.Response
SelectCodes = SelectPath.Response
WORKSPACE = [0.0, 0.0, 10.0, 10.0]
#: A box across the straight line from start to goal: two routes, one round each side of it,
#: both in the FAST set (seed 7: 20 paths, 2 routes, distinct extremes).
START, GOAL = (1.0, 4.0), (9.0, 4.5)


def _box() -> MarkerArray:
    m = Marker(type=Marker.CUBE, ns="box", id=1, action=Marker.ADD)
    m.header.frame_id = "map"
    m.pose.position.x, m.pose.position.y = 5.0, 4.25
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = 2.0, 1.5, 1.0
    return MarkerArray(markers=[m])


class CountingPlanner:
    """``planner=`` stand-in: the core's Planner, counting the runs it starts."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, *args, **kwargs):
        self.calls += 1
        return Planner(*args, **kwargs)


def _graph(ros_graph, planner=None, **params):
    node, probe = ros_graph(planner, workspace=WORKSPACE, **params)
    probe.pub_obstacles.publish(_box())
    assert wait_until(lambda: len(node._inputs.polygons) == 1), "the box did not arrive"
    return node, probe


def _plan(probe, **kwargs):
    response = probe.plan(GOAL, START, **kwargs)
    assert response is not None and response.error_code == Codes.NONE, response.error_msg
    return response.pareto_set


def _same_path(a, b) -> bool:
    return np.array_equal(poses_xy(a), poses_xy(b))


def _latest_plan_is(probe, path) -> bool:
    return wait_until(lambda: bool(probe.plans.messages)
                      and _same_path(probe.plans.messages[-1], path))


def test_a_request_preference_selects_and_publishes_its_path(ros_graph):
    """A ~/plan request's preference: selected_index is the path the core's parse_preference
    picks from the returned objectives, the set says which preference it was, and `plan` is
    republished with that path; best_index stays the knee. (Every form of the grammar on a
    set: test_ros_conversions.)"""
    _, probe = _graph(ros_graph)
    knee = _plan(probe)
    objs = objectives(knee)
    assert knee.preference == "knee"
    assert knee.selected_index == knee.best_index == parse_preference("knee").select(objs)
    clearance = np.sort(-objs[:, 1])
    picked = {knee.selected_index}
    for text in ("  Safest  ", f"min-clearance:{clearance[len(clearance) // 2]:.6f}"):
        pareto = _plan(probe, preference=text)
        expected = parse_preference(text).select(objectives(pareto))
        assert pareto.selected_index == expected, text
        assert pareto.preference == text.strip() and pareto.best_index == knee.best_index
        assert _latest_plan_is(probe, pareto.paths[expected].path), text
        picked.add(expected)
    assert len(picked) == 3, "the preferences should pick different paths here"


def test_bad_preference_in_a_plan_request_is_invalid_request(ros_graph):
    counting = CountingPlanner()
    _, probe = _graph(ros_graph, counting)
    for text, reason in [("fastest", "unknown preference"), ("weights:1,2", "weights must be"),
                         ("min-clearance:x", "min-clearance needs a number")]:
        response = probe.plan(GOAL, START, preference=text)
        assert response.error_code == Codes.INVALID_REQUEST, response.error_msg
        assert f"preference {text!r} is not valid: {reason}" in response.error_msg
        assert len(response.pareto_set.paths) == 0
    assert counting.calls == 0, "a bad request was planned"


def test_selection_parameter_for_goal_pose_get_plan_and_empty_preferences(ros_graph):
    """selection = safest: goal_pose plans publish the safest path, ~/get_plan returns it, a
    request with an empty preference selects it; a request's own preference wins."""
    node, probe = _graph(ros_graph, selection="safest")
    probe.pub_start.publish(pose(*START))
    assert wait_until(lambda: node._start is not None), "start not received"
    probe.pub_goal.publish(pose(*GOAL))
    assert probe.pareto_sets.wait_for(1)
    pareto = probe.pareto_sets.messages[-1]
    safest = parse_preference("safest").select(objectives(pareto))
    assert pareto.selected_index == safest and pareto.preference == "safest"
    assert _latest_plan_is(probe, pareto.paths[safest].path)

    got = probe.call(probe.get_plan_client, GetPlan.Request(start=pose(*START), goal=pose(*GOAL)))
    assert _same_path(got.plan, pareto.paths[safest].path)      # same seed: the same set
    empty = _plan(probe)
    assert empty.selected_index == safest and empty.preference == "safest"
    own = _plan(probe, preference="smoothest")
    assert own.selected_index == parse_preference("smoothest").select(objectives(own)) != safest


def test_action_goal_preference_selects_in_the_subset_it_returns(ros_graph):
    _, probe = _graph(ros_graph)
    full = probe.send_goal(GOAL, START, preference="smoothest").wait()
    assert full.status == GoalStatus.STATUS_SUCCEEDED, full.result.error_msg
    whole = full.result.pareto_set
    smoothest = parse_preference("smoothest").select(objectives(whole))
    assert whole.selected_index == smoothest and whole.preference == "smoothest"
    run = probe.send_goal(GOAL, START, preference="smoothest", max_paths=4).wait()
    assert run.status == GoalStatus.STATUS_SUCCEEDED, run.result.error_msg
    sub = run.result.pareto_set
    assert len(sub.paths) == 4
    assert _same_path(sub.paths[sub.selected_index].path, whole.paths[smoothest].path)
    kept = {tuple(poses_xy(p.path).ravel()) for p in sub.paths}
    for k in extremes(objectives(whole)):
        assert tuple(poses_xy(whole.paths[k].path).ravel()) in kept


def test_select_reselects_from_the_last_set_without_replanning(ros_graph):
    """After a plan, ~/select 'shortest' answers the shortest path's index and republishes
    ~/pareto_set (selected_index), plan and ~/markers; no plan runs, ~/pareto_paths is not
    resent, the set's stamp, generations and planning time are those of the plan."""
    counting = CountingPlanner()
    _, probe = _graph(ros_graph, counting)
    pareto = _plan(probe, preference="safest")
    assert probe.pareto_sets.wait_for(1) and probe.markers.wait_for(1) and probe.plans.wait_for(1)
    assert wait_until(lambda: len(probe.paths.messages) == len(pareto.paths))
    runs, sets = counting.calls, len(probe.pareto_sets.messages)
    markers = len(probe.markers.messages)
    published = probe.pareto_sets.messages[-1]

    answer = probe.select("shortest")
    assert answer.error_code == SelectCodes.NONE and answer.error_msg == ""
    shortest = parse_preference("shortest").select(objectives(pareto))
    assert answer.index == shortest == int(np.argmin(objectives(pareto)[:, 0]))
    assert _same_path(answer.path.path, pareto.paths[shortest].path)
    assert (answer.path.length, answer.path.route) == (pareto.paths[shortest].length,
                                                       pareto.paths[shortest].route)
    assert _latest_plan_is(probe, pareto.paths[shortest].path)
    assert probe.pareto_sets.wait_for(sets + 1) and probe.markers.wait_for(markers + 1)
    again = probe.pareto_sets.messages[-1]
    assert (again.selected_index, again.preference) == (shortest, "shortest")
    assert (again.best_index, list(again.alternatives)) == (published.best_index,
                                                            list(published.alternatives))
    assert (again.header, again.generations, again.planning_time) == (
        published.header, published.generations, published.planning_time)
    assert [p.length for p in again.paths] == [p.length for p in published.paths]
    widths = [m.scale.x for m in probe.markers.messages[-1].markers[1:]]
    assert widths[shortest] == max(widths) and widths.count(max(widths)) == 1
    assert counting.calls == runs, "~/select ran a plan"
    assert len(probe.paths.messages) == len(pareto.paths), "~/pareto_paths was resent"

    back = probe.select("")                       # the selection parameter: knee
    assert back.error_code == SelectCodes.NONE and back.index == pareto.best_index
    assert probe.pareto_sets.wait_for(sets + 2)
    assert probe.pareto_sets.messages[-1].preference == "knee"
    assert counting.calls == runs


def test_select_error_codes_no_set_bad_preference_inactive(ros_graph):
    planner, probe = _graph(ros_graph)
    none_yet = probe.select("safest")
    assert none_yet.error_code == SelectCodes.NO_SET and "no Pareto set" in none_yet.error_msg
    assert none_yet.index == 0 and len(none_yet.path.path.poses) == 0
    bad = probe.select("fastest")
    assert bad.error_code == SelectCodes.INVALID_REQUEST
    assert "preference 'fastest' is not valid: unknown preference" in bad.error_msg
    assert probe.plan(GOAL, START, preference="weights:0,0,0").error_code == Codes.INVALID_REQUEST
    assert probe.select("safest").error_code == SelectCodes.NO_SET    # a failed plan sets none
    _plan(probe)
    assert probe.select("max-length:0").error_code == SelectCodes.INVALID_REQUEST
    assert probe.select("safest").error_code == SelectCodes.NONE

    assert probe.transition(Transition.TRANSITION_DEACTIVATE)
    inactive = probe.select("safest")
    assert inactive.error_code == SelectCodes.INACTIVE and "not active" in inactive.error_msg
    assert probe.transition(Transition.TRANSITION_ACTIVATE)
    assert probe.select("safest").error_code == SelectCodes.NONE      # the set is kept
    assert probe.transition(Transition.TRANSITION_DEACTIVATE)
    assert probe.transition(Transition.TRANSITION_CLEANUP)            # drops it
    assert probe.transition(Transition.TRANSITION_CONFIGURE)
    assert probe.transition(Transition.TRANSITION_ACTIVATE)
    assert wait_until(lambda: planner._action_server is not None)
    assert probe.select_client.wait_for_service(timeout_sec=10)
    assert probe.select("safest").error_code == SelectCodes.NO_SET


def test_select_is_answered_while_a_plan_runs(ros_graph):
    held = HeldPlanner()
    held.release.set()                            # the first plan goes straight through
    _, probe = _graph(ros_graph, held)
    pareto = _plan(probe)
    held.release.clear()                          # the next one holds
    running = probe.call_async(probe.plan_client,
                               plan_request(GOAL, START, preference="safest"))
    assert held.goals.wait_for(2), "the second plan did not start"
    answer = probe.select("safest")
    assert answer is not None and answer.error_code == SelectCodes.NONE
    assert answer.index == parse_preference("safest").select(objectives(pareto))
    assert not running[0].is_set(), "the held plan did not hold"
    held.release.set()
    done, future = running
    assert done.wait(30) and future.result().error_code == Codes.NONE


def test_routes_and_alternatives_are_filled_consistently(ros_graph):
    node, probe = _graph(ros_graph)
    pareto = _plan(probe)
    routes = np.array([p.route for p in pareto.paths])
    assert len(set(routes.tolist())) >= 2, "the scenario should give two routes"
    assert routes[0] == 0                                      # route 0: the shortest path's
    assert sorted(set(routes.tolist())) == list(range(len(set(routes.tolist()))))
    objs = objectives(pareto)
    assert list(pareto.alternatives) == route_alternatives(objs, routes, 3)
    assert len({int(routes[k]) for k in pareto.alternatives}) == len(pareto.alternatives)
    assert pareto.alternatives[0] == pareto.best_index       # the knee's route comes first

    node.set_parameters([Parameter("alternatives", value=1)])
    assert len(_plan(probe).alternatives) == 1
    node.set_parameters([Parameter("alternatives", value=0)])
    assert len(_plan(probe).alternatives) == 0


def test_max_paths_returns_a_representative_subset_with_its_indices(ros_graph):
    """max_paths K: the paths of keep_representative(objectives, routes, K, selected) of the
    whole set (same seed: the same set), in order; best_index, selected_index and alternatives
    index the subset; it holds the selected path and, for K >= 4, the three extremes. With
    'safest' and K = 3 the knee is left out: best_index is then the kept path nearest the
    ideal point."""
    _, probe = _graph(ros_graph)
    for preference, sizes in (("", (2,)), ("safest", (1, 3, 5))):
        whole = _plan(probe, preference=preference)
        objs = objectives(whole)
        routes = np.array([p.route for p in whole.paths])
        assert len(whole.paths) >= 8
        for k in sizes:
            sub = _plan(probe, preference=preference, max_paths=k)
            keep = keep_representative(objs, routes, k, whole.selected_index)
            assert len(sub.paths) == k == len(keep)
            for item, index in zip(sub.paths, keep):
                assert _same_path(item.path, whole.paths[index].path)
                assert (item.length, item.route) == (whole.paths[index].length, routes[index])
            assert keep[sub.selected_index] == whole.selected_index
            assert sub.preference == whole.preference
            if whole.best_index in keep:
                assert keep[sub.best_index] == whole.best_index
            else:
                distance = np.linalg.norm((objs - objs.min(0)) / np.ptp(objs, axis=0), axis=1)
                assert keep[sub.best_index] == min(keep, key=lambda i: distance[i])
            assert [keep[a] for a in sub.alternatives] == [
                a for a in whole.alternatives if a in keep]
            if k >= 4:
                assert set(extremes(objs)) <= set(keep)

