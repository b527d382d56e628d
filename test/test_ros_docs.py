"""The README's ROS section stays true: its service-call examples plan and select, its parameter
table is complete."""
from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from moea_planner_interfaces.srv import PlanParetoSet, SelectPath
from visualization_msgs.msg import MarkerArray

from moea_planner.ros.params import PARAMETERS
from moea_planner.core.selection import parse_preference
from ros_support import objectives, poses_xy, wait_until

pytestmark = pytest.mark.ros
DOC = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def _fill(msg, values: dict):
    """Set message fields from a YAML mapping, as `ros2 service call` does."""
    for key, value in values.items():
        if isinstance(value, dict):
            _fill(getattr(msg, key), value)
        elif isinstance(value, list):
            item_type = type(getattr(msg, key)).__name__
            assert item_type == "list", f"{key}: only lists of messages are handled"
            slot = msg.get_fields_and_field_types()[key]
            package, _, name = slot[len("sequence<"):-1].partition("/")
            module = __import__(f"{package}.msg", fromlist=[name])
            setattr(msg, key, [_fill(getattr(module, name)(), v) for v in value])
        else:
            setattr(msg, key, value)
    return msg


def _command(pattern: str) -> dict:
    found = re.search(pattern + r' "(\{.*\})"', DOC)
    assert found, f"no `{pattern}` example in README.md"
    return yaml.safe_load(found[1])


def test_documented_topic_pub_and_service_call_work(ros_graph):
    planner, probe = ros_graph(workspace=[0.0, 0.0, 10.0, 10.0])
    assert '"workspace:=[0.0, 0.0, 10.0, 10.0]"' in DOC
    markers = _fill(MarkerArray(), _command(
        r"ros2 topic pub --once /obstacles visualization_msgs/msg/MarkerArray"))
    probe.pub_obstacles.publish(markers)
    assert wait_until(lambda: len(planner._inputs.polygons) == 1)
    request = _fill(PlanParetoSet.Request(), _command(
        r"ros2 service call /planner/plan moea_planner_interfaces/srv/PlanParetoSet"))
    response = probe.call(probe.plan_client, request)
    assert response.error_code == PlanParetoSet.Response.NONE, response.error_msg
    assert 1 <= len(response.pareto_set.paths) <= 5
    xy = poses_xy(response.pareto_set.paths[0].path)
    assert tuple(xy[0]) == (1.0, 1.0) and tuple(xy[-1]) == (9.0, 9.0)


def test_documented_select_call_reselects_the_last_set(ros_graph):
    planner, probe = ros_graph(workspace=[0.0, 0.0, 10.0, 10.0])
    select = _fill(SelectPath.Request(), _command(
        r"ros2 service call /planner/select moea_planner_interfaces/srv/SelectPath"))
    assert select.preference == "safest"
    assert probe.call(probe.select_client, select).error_code == SelectPath.Response.NO_SET
    probe.pub_obstacles.publish(_fill(MarkerArray(), _command(
        r"ros2 topic pub --once /obstacles visualization_msgs/msg/MarkerArray")))
    assert wait_until(lambda: len(planner._inputs.polygons) == 1)
    request = _fill(PlanParetoSet.Request(), _command(
        r"ros2 service call /planner/plan moea_planner_interfaces/srv/PlanParetoSet"))
    request.max_paths = 0                      # the whole set, as ~/pareto_set has it
    planned = probe.call(probe.plan_client, request)
    assert planned.error_code == PlanParetoSet.Response.NONE, planned.error_msg
    answer = probe.call(probe.select_client, select)
    assert answer.error_code == SelectPath.Response.NONE, answer.error_msg
    assert answer.index == parse_preference("safest").select(objectives(planned.pareto_set))
    assert answer.path.safety == min(p.safety for p in planned.pareto_set.paths)


def test_documented_action_goal_plans_with_feedback(ros_graph):
    from action_msgs.msg import GoalStatus
    from moea_planner_interfaces.action import ComputeParetoSet

    from ros_support import GoalRun

    planner, probe = ros_graph(workspace=[0.0, 0.0, 10.0, 10.0], feedback_period=0.0)
    goal = _fill(ComputeParetoSet.Goal(), _command(
        r"ros2 action send_goal --feedback /planner/compute_pareto_set "
        r"moea_planner_interfaces/action/ComputeParetoSet"))
    run = GoalRun(probe.action_client, goal).wait()
    assert run.status == GoalStatus.STATUS_SUCCEEDED, run.result.error_msg
    assert 1 <= len(run.result.pareto_set.paths) <= 5 and run.feedback.messages


def test_parameter_table_lists_every_parameter_with_its_default():
    rows = dict(re.findall(r"^\| `([a-z_.]+)` \| [^|]+ \| ([^|]+) \|", DOC, re.MULTILINE))
    assert set(rows) >= {spec.name for spec in PARAMETERS}
    for spec in PARAMETERS:
        shown = rows[spec.name].strip().replace("−", "-")
        if isinstance(spec.default, bool):
            assert shown == str(spec.default).lower(), spec.name
        elif isinstance(spec.default, (int, float)):
            assert float(shown) == spec.default, spec.name
        elif isinstance(spec.default, str):
            assert shown == spec.default, spec.name
