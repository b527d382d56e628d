"""moea_planner.ros.params: the parameter table against the core config and the YAML file."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from moea_planner.core import ConfigError, PlannerConfig
from moea_planner.ros.params import PARAMETERS, SPECS, default_values, settings_from_values

pytestmark = pytest.mark.ros
CONFIG = Path(__file__).resolve().parents[1] / "config" / "planner.yaml"


#: PlannerConfig fields that have no node parameter yet (none: issue 19 added
#: ``safety_measure``, ``endpoint_zone`` and ``route_seeds``). A name listed here and mapped
#: fails the test.
PENDING: set[str] = set()


def test_every_config_field_is_a_parameter_with_the_paper_default():
    """Every PlannerConfig field has a parameter with the core's default, except the safety
    measure: the node's default is corridor (README: on real maps the paper's measure ties at
    the endpoints' clearance)."""
    fields = {f.name for f in dataclasses.fields(PlannerConfig)}
    mapped = {spec.field for spec in PARAMETERS if spec.field}
    assert PENDING <= fields and not PENDING & mapped
    assert mapped == fields - PENDING
    assert SPECS["safety_measure"].field == "safety"
    assert settings_from_values({}).config == PlannerConfig(safety="corridor")
    assert settings_from_values({"safety_measure": "path"}).config == PlannerConfig()


def test_descriptors_have_descriptions_and_ranges():
    for spec in PARAMETERS:
        d = spec.descriptor()
        assert d.description and d.name == spec.name
        if spec.name.startswith("operators."):
            assert (d.floating_point_range[0].from_value,
                    d.floating_point_range[0].to_value) == (0.0, 1.0)
        if spec.field in ("population_size", "generations", "repository_size"):
            assert d.integer_range[0].from_value == 1
    assert SPECS["frame_id"].descriptor().read_only


@pytest.mark.parametrize("name, value, text", [
    ("operators.mutation", 1.5, "operators.mutation=1.5"),
    ("velocity_fraction", 0.0, "velocity_fraction"),
    ("random_rotation_points", [2, 1], "random_rotation_points"),
    ("robot_radius", -0.1, "robot_radius"),
    ("marker_colour_by", "speed", "marker_colour_by"),
    ("workspace", [0.0, 0.0, -1.0, 5.0], "workspace"),
    ("workspace", [0.0, 0.0, 1.0], "workspace"),
    ("frame_id", "", "frame_id"),
    ("safety_measure", "clearance", r"safety_measure='clearance': must be one of"),
    ("endpoint_zone", -0.5, r"endpoint_zone=-0.5: must be a finite distance >= 0"),
    ("endpoint_zone", float("nan"), r"endpoint_zone=nan"),
    ("route_seeds", 21, r"route_seeds=21: must be an integer in 0..20"),
    ("route_seeds", -1, r"route_seeds=-1"),
    ("selection", "fastest", r"selection='fastest': unknown preference; use one of knee"),
    ("selection", "weights:0,0,0", r"selection='weights:0,0,0': weights must be"),
    ("selection", "min-clearance:-1", r"selection='min-clearance:-1'"),
    ("alternatives", -1, r"alternatives=-1: must be an integer >= 0"),
])
def test_invalid_values_name_the_parameter(name, value, text):
    with pytest.raises(ConfigError, match=text):
        settings_from_values({name: value})


def test_issue_19_parameters_are_accepted_and_reach_the_settings():
    s = settings_from_values({"safety_measure": "path", "endpoint_zone": 0.0, "route_seeds": 0,
                              "selection": "min-clearance:0.4", "alternatives": 0})
    assert (s.config.safety, s.config.endpoint_zone, s.config.route_seeds) == ("path", 0.0, 0)
    assert s.selection.kind == "min-clearance" and s.selection.value == 0.4
    assert s.alternatives == 0
    d = settings_from_values({})
    assert (d.config.safety, d.config.endpoint_zone, d.config.route_seeds) == ("corridor", 1.0, 2)
    assert (d.selection.kind, d.alternatives) == ("knee", 3)
    most = settings_from_values({"route_seeds": 20, "selection": "weights:1,2,0"})
    assert most.config.route_seeds == 20 and most.selection.weights == (1.0, 2.0, 0.0)
    r = SPECS["route_seeds"].descriptor().integer_range[0]
    assert (r.from_value, r.to_value) == (0, 20)
    assert SPECS["alternatives"].descriptor().integer_range[0].from_value == 0
    assert "knee" in SPECS["selection"].descriptor().additional_constraints
    assert "corridor" in SPECS["safety_measure"].descriptor().additional_constraints


def test_issue_19_parameters_through_ros(ros_graph):
    """Set remotely: each new parameter rejected with a reason naming it, or accepted and
    used by the next plan."""
    from moea_planner.core.selection import parse_preference
    from ros_support import objectives, recording_planner, remote_parameter_setter

    seen = []
    planner, probe = ros_graph(recording_planner(seen), workspace=[0.0, 0.0, 10.0, 10.0])
    set_remote = remote_parameter_setter(probe)

    for name, bad, reason in [("safety_measure", "both", "must be one of"),
                              ("endpoint_zone", -1.0, "must be a finite distance >= 0"),
                              ("route_seeds", 21, "out of range"),   # the descriptor's range
                              ("selection", "fastest", "unknown preference"),
                              ("alternatives", -2, "out of range")]:
        rejected = set_remote(name, bad)
        assert not rejected.successful, (name, bad)
        assert reason in rejected.reason and name in rejected.reason, rejected.reason
    assert set_remote("endpoint_zone", 1).successful is False    # an int for a double
    for name, good in [("safety_measure", "path"), ("endpoint_zone", 0.5), ("route_seeds", 0),
                       ("selection", "safest"), ("alternatives", 1)]:
        assert set_remote(name, good).successful, name
    s = planner.gate.settings
    assert (s.config.safety, s.config.endpoint_zone, s.config.route_seeds) == ("path", 0.5, 0)
    assert (s.selection.kind, s.alternatives) == ("safest", 1)
    response = probe.plan((9.0, 9.0), (1.0, 1.0))
    assert response.error_code == 0, response.error_msg
    assert (seen[-1].safety, seen[-1].endpoint_zone, seen[-1].route_seeds) == ("path", 0.5, 0)
    pareto = response.pareto_set
    assert pareto.preference == "safest" and len(pareto.alternatives) <= 1
    assert pareto.selected_index == parse_preference("safest").select(objectives(pareto))


def test_invalid_issue_19_startup_values_name_the_parameter(ros_context):
    from ros_support import make_planner

    with pytest.raises(ConfigError, match=r"safety_measure='both': must be one of"):
        make_planner(ros_context, safety_measure="both")
    with pytest.raises(ConfigError, match=r"selection='shortest:3': unknown preference"):
        make_planner(ros_context, selection="shortest:3")
    with pytest.raises(ConfigError, match=r"route_seeds=30: .*out of range"):
        make_planner(ros_context, route_seeds=30)


def test_node_settings_from_values():
    s = settings_from_values({"operators.safety": 0.2, "seed": 3, "workspace": [0.0, 0.0, 4.0, 2.0]})
    assert s.config.p_safety == 0.2 and s.rng_seed == 3 and s.workspace == (0.0, 0.0, 4.0, 2.0)
    assert settings_from_values({}).rng_seed is None and settings_from_values({}).workspace is None


def test_config_file_holds_every_parameter_with_its_default():
    data = yaml.safe_load(CONFIG.read_text())
    params = data["planner"]["ros__parameters"]

    def flatten(d, prefix=""):
        for key, value in d.items():
            if isinstance(value, dict):
                yield from flatten(value, f"{prefix}{key}.")
            else:
                yield f"{prefix}{key}", value

    flat = dict(flatten(params))
    assert flat == default_values()
    for name, value in flat.items():   # rclpy rejects an int for a double parameter
        assert type(value) is type(SPECS[name].default), name
