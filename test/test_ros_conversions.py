"""moea_planner.ros.conversions: messages <-> core, without spinning anything."""
from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import Point
from moea_planner_interfaces.srv import PlanParetoSet
from std_msgs.msg import Header
from visualization_msgs.msg import Marker, MarkerArray

from moea_planner.core import (ConfigError, EndpointInvalidError, GoalOccupiedError,
                               GoalOutsideError, InvalidMapError, NoValidPathError, PlanResult,
                               StartOccupiedError, StartOutsideError)
from moea_planner.core.selection import (extremes, keep_representative, parse_preference,
                                         route_alternatives)
from moea_planner.ros.conversions import (InputError, MarkerObstacles, NodeInactive, NoMapError,
                                          PlanCancelled,
                                          PlanTimeout, error_code, grid_from_msg, marker_polygons,
                                          keep_paths, limit_paths, markers_msg, pareto_set_msg,
                                          path_msg, pose_xy, reselect, to_duration, yaw_of)
from ros_support import grid_msg, objectives, pose, poses_xy, wall_grid

pytestmark = pytest.mark.ros
Codes = PlanParetoSet.Response


def test_grid_is_read_as_int8_with_unknown_kept():
    grid = wall_grid()
    data = grid_from_msg(grid_msg(grid), "map")
    assert data.data.dtype == np.int8 and data.data.shape == (40, 40)
    np.testing.assert_array_equal(data.data, grid)
    assert data.data.min() == -1 and data.origin == (-1.0, -2.0) and data.resolution == 0.25


@pytest.mark.parametrize("change, text", [
    (lambda m: setattr(m.header, "frame_id", "odom"), "frame 'odom'"),
    (lambda m: setattr(m.info, "resolution", 0.0), "resolution"),
    (lambda m: setattr(m.info, "width", 39), "1600 cells, expected"),
    (lambda m: setattr(m.info.origin.position, "x", math.inf), "non-finite"),
    (lambda m: m.data.__setitem__(30 * 40 + 5, 120),
     r"map value 120 at row 30, column 5 \(data\[1205\]\) is outside -1..100"),
    (lambda m: m.data.__setitem__(7, -5), r"map value -5 at row 0, column 7 .*; 1 such cells"),
])
def test_bad_grid_message_is_rejected_with_the_value(change, text):
    msg = grid_msg(wall_grid())
    change(msg)
    with pytest.raises(InputError, match=text):
        grid_from_msg(msg, "map")


def test_pose_checks_frame_and_finiteness():
    np.testing.assert_array_equal(pose_xy(pose(1.5, -2.0), "map", "goal"), [1.5, -2.0])
    with pytest.raises(InputError, match="frame 'odom'.*frame 'map'"):
        pose_xy(pose(1, 2, frame="odom"), "map", "goal")
    with pytest.raises(InputError, match="non-finite"):
        pose_xy(pose(float("nan"), 2), "map", "goal")
    assert math.isclose(yaw_of(pose(0, 0, yaw=2.5).pose.orientation), 2.5)


def _marker(kind, *, points=(), x=0.0, y=0.0, yaw=0.0, sx=1.0, sy=1.0, ns="", mid=0,
            frame="map"):
    m = Marker(type=kind, ns=ns, id=mid, action=Marker.ADD)
    m.header.frame_id = frame
    m.pose = pose(x, y, yaw=yaw).pose
    m.scale.x, m.scale.y = sx, sy
    m.points = [Point(x=float(a), y=float(b)) for a, b in points]
    return m


def test_marker_shapes_become_the_right_polygons():
    cube = marker_polygons(_marker(Marker.CUBE, x=2, y=3, sx=2, sy=4, yaw=math.pi / 2))
    assert len(cube) == 1 and math.isclose(cube[0].area, 8.0)
    np.testing.assert_allclose(cube[0].bounds, (0, 2, 4, 4), atol=1e-12)   # rotated 90 deg
    cyl = marker_polygons(_marker(Marker.CYLINDER, x=1, y=1, sx=2, sy=2))[0]
    assert math.isclose(cyl.area, math.pi, rel_tol=0.01) and cyl.contains(
        cyl.centroid) and np.allclose(cyl.centroid.coords[0], (1, 1))
    strip = marker_polygons(_marker(Marker.LINE_STRIP, points=[(0, 0), (2, 0), (2, 2)],
                                    x=10, y=0))[0]
    assert math.isclose(strip.area, 2.0) and strip.bounds == (10, 0, 12, 2)   # pose applied
    square = [(0, 0), (1, 0), (1, 0), (1, 1), (1, 1), (0, 1), (0, 1), (0, 0)]
    lines = marker_polygons(_marker(Marker.LINE_LIST, points=square))
    assert len(lines) == 1 and math.isclose(lines[0].area, 1.0)
    tris = marker_polygons(_marker(Marker.TRIANGLE_LIST,
                                   points=[(0, 0), (1, 0), (0, 1), (5, 5), (6, 5), (5, 6)]))
    assert len(tris) == 2 and all(math.isclose(t.area, 0.5) for t in tris)


def test_unusable_markers_are_named():
    with pytest.raises(InputError, match="id=4 has type 2"):
        marker_polygons(_marker(Marker.SPHERE, mid=4))
    with pytest.raises(InputError, match="encloses no area"):
        marker_polygons(_marker(Marker.LINE_STRIP, points=[(0, 0), (1, 1)]))
    with pytest.raises(InputError, match="non-finite scale"):
        marker_polygons(_marker(Marker.CUBE, sx=math.nan))


def test_marker_store_add_delete_deleteall_by_namespace():
    store = MarkerObstacles()
    problems = store.apply(MarkerArray(markers=[
        _marker(Marker.CUBE, ns="a", mid=1), _marker(Marker.CUBE, ns="a", mid=2, x=5),
        _marker(Marker.CUBE, ns="b", mid=1, x=9), _marker(Marker.CUBE, ns="b", mid=2, frame="odom"),
    ]), "map")
    assert len(store.polygons()) == 3 and len(problems) == 1 and "'odom'" in problems[0]
    store.apply(MarkerArray(markers=[Marker(ns="a", id=1, action=Marker.DELETE)]), "map")
    assert len(store.polygons()) == 2
    store.apply(MarkerArray(markers=[Marker(ns="b", action=Marker.DELETEALL)]), "map")
    assert [p.bounds[0] for p in store.polygons()] == [4.5]
    store.apply(MarkerArray(markers=[Marker(action=Marker.DELETEALL)]), "map")
    assert store.polygons() == ()


@pytest.mark.parametrize("exc, code", [
    (NoMapError("x"), Codes.NO_MAP), (InvalidMapError("x"), Codes.NO_MAP),
    (InputError("x"), Codes.INVALID_REQUEST),
    (EndpointInvalidError("goal", (math.nan, 0)), Codes.INVALID_REQUEST),
    (ConfigError("generations", 0, "must be >= 1"), Codes.INVALID_REQUEST),
    (StartOutsideError((1, 2)), Codes.START_OUTSIDE_MAP),
    (GoalOutsideError((1, 2)), Codes.GOAL_OUTSIDE_MAP),
    (StartOccupiedError((1, 2)), Codes.START_OCCUPIED),
    (GoalOccupiedError((1, 2)), Codes.GOAL_OCCUPIED),
    (NoValidPathError("x"), Codes.NO_VALID_PATH), (PlanTimeout("x"), Codes.TIMEOUT),
    (PlanCancelled("x"), Codes.CANCELLED), (NodeInactive("x"), Codes.INACTIVE),
    (RuntimeError("boom"), Codes.UNKNOWN),
])
def test_every_error_maps_to_its_code_with_the_message(exc, code):
    got, text = error_code(exc)
    assert got == code and str(exc) in text


def test_an_error_text_that_starts_with_its_label_is_not_labelled_twice():
    exc = NoValidPathError("no valid path: start (0, 1) and goal (7, 1) lie in different "
                           "connected regions of the free space")
    assert error_code(exc) == (Codes.NO_VALID_PATH, str(exc))
    assert error_code(NoValidPathError("x")) == (Codes.NO_VALID_PATH, "no valid path: x")


def _result(n=5, best=2, routes=None):
    """n paths whose objectives come in reverse length order (the message sorts them: message
    path i has length 10 + i, safety -1 - i, smoothness 5 i deg, so path 1 is the knee);
    ``best`` is the message index claimed as best compromise; ``routes`` per message path."""
    paths = [np.array([[0.0, 0.0], [1.0, n - k], [3.0, 0.0]]) for k in range(n)]
    objectives = np.array([[10.0 + n - 1 - k, -n + k, 5.0 * (n - 1 - k)] for k in range(n)])
    routes = np.zeros(n, np.int64) if routes is None else np.asarray(routes)[::-1]
    return PlanResult(paths, objectives, n - 1 - best, 7, 1.25, "generations", routes=routes)


def test_pareto_set_carries_routes_selection_and_alternatives():
    header = Header(frame_id="map")
    msg = pareto_set_msg(_result(routes=[0, 1, 0, 2, 1]), header, alternatives=2)
    assert [p.route for p in msg.paths] == [0, 1, 0, 2, 1]
    assert msg.best_index == 2 and msg.selected_index == 1 and msg.preference == "knee"
    expected = route_alternatives(objectives(msg), np.array([0, 1, 0, 2, 1]), 2)
    assert list(msg.alternatives) == expected and len(expected) == 2
    assert len({msg.paths[k].route for k in msg.alternatives}) == 2
    safest = pareto_set_msg(_result(), header, preference=parse_preference("safest"))
    assert safest.selected_index == 4 and safest.preference == "safest"
    assert list(safest.alternatives) == [1]            # one route: its best compromise
    assert list(pareto_set_msg(_result(), header, alternatives=0).alternatives) == []


def test_reselect_copies_and_shares_the_paths():
    full = pareto_set_msg(_result(), Header(frame_id="map"))
    other = reselect(full, parse_preference("min-clearance:3.5"))
    assert other is not full and other.paths[0] is full.paths[0]
    assert other.selected_index == 3 and other.preference == "min-clearance:3.5"
    assert full.selected_index == 1 and full.preference == "knee"    # unchanged
    assert (other.best_index, list(other.alternatives), other.generations) == (
        full.best_index, list(full.alternatives), full.generations)


@pytest.mark.parametrize("text", ["knee", "shortest", "safest", "smoothest", "weights:1,2,0",
                                  "weights:0,0,1", "min-clearance:3.5", "min-clearance:99",
                                  "max-length:12.5", "max-length:1", " SAFEST "])
def test_every_preference_selects_what_the_core_picks_from_the_message(text):
    """selected_index = parse_preference(text).select on the message's objectives (smoothness
    in radians), for sets built from a result and re-selected from a message alike."""
    header = Header(frame_id="map")
    preference = parse_preference(text)
    built = pareto_set_msg(_result(7, routes=[0, 1, 0, 2, 1, 0, 2]), header,
                           preference=preference)
    assert built.selected_index == preference.select(objectives(built))
    assert built.preference == text.strip()
    again = reselect(pareto_set_msg(_result(7), header), preference)
    assert again.selected_index == built.selected_index


def test_limit_paths_keeps_a_representative_subset_with_its_indices():
    """max_paths: the core's keep_representative on the message's objectives and routes;
    best_index, selected_index and alternatives index the paths kept."""
    routes = [0, 1, 0, 2, 1, 0, 2]
    full = pareto_set_msg(_result(7, best=3, routes=routes), Header(frame_id="map"),
                          preference=parse_preference("smoothest"), alternatives=3)
    assert limit_paths(full, 0) is full and limit_paths(full, 7) is full
    objs = objectives(full)
    for k in range(1, 7):
        keep = keep_paths(full, k)
        assert keep == keep_representative(objs, np.array(routes), k, full.selected_index)
        sub = limit_paths(full, k)
        assert [p is full.paths[i] for p, i in zip(sub.paths, keep)] == [True] * k
        assert sub.paths[sub.selected_index] is full.paths[full.selected_index]
        assert [sub.paths[a] for a in sub.alternatives] == [
            full.paths[a] for a in full.alternatives if a in keep]
        if k >= 3:          # the selected path and the three extremes (two are one here)
            assert set(extremes(objs)) <= set(keep)
        if full.best_index in keep:
            assert sub.paths[sub.best_index] is full.paths[full.best_index]
        assert (sub.generations, sub.preference, sub.header.frame_id) == (7, "smoothest", "map")
    one = limit_paths(full, 1)
    assert len(one.paths) == 1 and one.best_index == one.selected_index == 0


def test_limit_paths_without_the_best_compromise_points_at_the_nearest_kept():
    full = pareto_set_msg(_result(), Header(frame_id="map"), preference=parse_preference("safest"))
    assert (full.best_index, full.selected_index) == (2, 4)
    two = limit_paths(full, 2)      # the safest and the shortest (= smoothest) paths
    assert [p.length for p in two.paths] == [10.0, 14.0]
    assert two.selected_index == 1
    # Distances to the ideal point over the whole set: path 0 -> 1.0, path 4 -> 1.41.
    assert two.best_index == 0


def test_pareto_set_and_markers_messages():
    header = Header(frame_id="map")
    msg = pareto_set_msg(_result(), header, goal_yaw=1.0)
    assert len(msg.paths) == 5 and msg.best_index == 2 and msg.generations == 7
    assert msg.selected_index == 1 and list(msg.alternatives) == [1]
    assert [p.length for p in msg.paths] == [10.0, 11.0, 12.0, 13.0, 14.0]
    assert poses_xy(msg.paths[4].path)[1, 1] == 5.0   # path with input index 0
    assert (msg.planning_time.sec, msg.planning_time.nanosec) == (1, 250_000_000)
    assert msg.paths[3].length == 13.0 and msg.paths[3].safety == -4.0
    first = msg.paths[0].path.poses
    assert math.isclose(yaw_of(first[0].pose.orientation), math.atan2(1, 1))
    assert math.isclose(yaw_of(first[-1].pose.orientation), 1.0)
    markers = markers_msg(msg, "safety", 0.1).markers
    assert markers[0].action == Marker.DELETEALL and len(markers) == 6
    # safety: most negative (path 4) is best -> green; path 0 worst -> red.
    assert markers[5].color.g == 1.0 and markers[5].color.r == 0.0
    assert markers[1].color.r == 1.0 and markers[1].color.g == 0.0
    # The selected path (1, marker 2) is 3x as wide; best_index alone changes nothing.
    assert markers[2].scale.x == pytest.approx(0.3) and markers[3].scale.x == pytest.approx(0.1)
    two_routes = pareto_set_msg(_result(routes=[0, 1, 0, 1, 1]), header)
    assert list(two_routes.alternatives) == [1, 2]      # route 1's best, then route 0's
    widths = [m.scale.x for m in markers_msg(two_routes, "length", 0.1).markers[1:]]
    assert widths == pytest.approx([0.1, 0.3, 0.2, 0.1, 0.1])     # alternatives 2x
    with pytest.raises(ValueError, match="colour_by"):
        markers_msg(msg, "colour", 0.1)


def test_path_and_duration_helpers():
    path = path_msg(np.array([[0.0, 0.0], [0.0, 2.0]]), Header(frame_id="map"))
    assert [p.pose.position.y for p in path.poses] == [0.0, 2.0]
    assert math.isclose(yaw_of(path.poses[1].pose.orientation), math.pi / 2)
    assert (to_duration(2.5e-9).sec, to_duration(2.5e-9).nanosec) == (0, 2)


def test_path_poses_are_built_through_the_public_api():
    """path_msg's poses equal (and serialise like) messages built with the constructors;
    every pose shares the header; setters still work on them."""
    from geometry_msgs.msg import Pose, PoseStamped, Quaternion
    from rclpy.serialization import serialize_message

    header = Header(frame_id="map")
    path = path_msg(np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 3.0]]), header)
    assert all(p.header is header for p in path.poses)
    assert [(p.pose.position.x, p.pose.position.y) for p in path.poses] == [(0, 0), (1, 1), (1, 3)]
    yaw = math.atan2(1.0, 1.0)
    expected = PoseStamped(header=header, pose=Pose(
        position=Point(x=0.0, y=0.0),
        orientation=Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2))))
    assert path.poses[0] == expected
    assert serialize_message(path.poses[0]) == serialize_message(expected)
    path.poses[0].pose.position.x = 2.0
    assert path.poses[0] != expected


def test_action_result_has_the_service_error_codes():
    from moea_planner_interfaces.action import ComputeParetoSet

    from moea_planner.ros.conversions import ERROR_NAMES

    assert ERROR_NAMES[Codes.INACTIVE] == "INACTIVE" and len(ERROR_NAMES) == 12
    for code, name in ERROR_NAMES.items():
        assert getattr(ComputeParetoSet.Result, name) == code == getattr(Codes, name)


def test_select_path_codes_share_the_plan_service_values():
    from moea_planner_interfaces.srv import SelectPath

    from moea_planner.ros.conversions import ERROR_NAMES

    for name in ("NONE", "UNKNOWN", "INVALID_REQUEST", "INACTIVE"):
        assert getattr(SelectPath.Response, name) == getattr(Codes, name)
    assert SelectPath.Response.NO_SET not in ERROR_NAMES     # its own code, no clash


def test_smoothness_is_radians_on_messages():
    """REP-103: ParetoPath.smoothness and the feedback's best_smoothness are radians (the
    core reports degrees)."""
    from moea_planner.core import Progress
    from moea_planner.ros.conversions import feedback_msg

    msg = pareto_set_msg(_result(), Header(frame_id="map"))
    assert [p.smoothness for p in msg.paths] == pytest.approx(
        [math.radians(v) for v in (0.0, 5.0, 10.0, 15.0, 20.0)])
    fb = feedback_msg(Progress(3, 12, np.array([10.5, -0.25, 90.0]), 0.5), 1.25)
    assert (fb.generation, fb.set_size, fb.best_length, fb.best_safety) == (3, 12, 10.5, -0.25)
    assert fb.best_smoothness == pytest.approx(math.pi / 2)
    assert (fb.elapsed.sec, fb.elapsed.nanosec) == (1, 250_000_000)


def test_preference_and_budget_checks_name_the_value():
    from moea_planner.ros.conversions import check_budget, check_preference

    default = parse_preference("safest")
    assert check_preference("", default) is default and check_preference("  ", default) is default
    assert check_preference("max-length:12", default) == parse_preference("max-length:12")
    with pytest.raises(InputError, match="preference 'fastest' is not valid: unknown preference"):
        check_preference("fastest", default)
    with pytest.raises(InputError, match=r"preference 'weights:1,2' is not valid: weights"):
        check_preference("weights:1,2", default)
    assert check_budget(0.5) == 0.5
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(InputError, match="max_planning_time"):
            check_budget(bad)
