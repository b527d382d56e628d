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


#: PlannerConfig fields that have no node parameter yet: the follow-up issue adds
#: ``safety_measure`` (field ``safety``), ``endpoint_zone`` and the route seeds. Remove a
#: name here when its parameter lands (the test fails while one is listed and mapped).
PENDING = {"safety", "endpoint_zone", "route_seeds"}


def test_every_config_field_is_a_parameter_with_the_paper_default():
    fields = {f.name for f in dataclasses.fields(PlannerConfig)}
    mapped = {spec.field for spec in PARAMETERS if spec.field}
    assert PENDING <= fields and not PENDING & mapped
    assert mapped == fields - PENDING
    assert settings_from_values({}).config == PlannerConfig()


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
])
def test_invalid_values_name_the_parameter(name, value, text):
    with pytest.raises(ConfigError, match=text):
        settings_from_values({name: value})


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
