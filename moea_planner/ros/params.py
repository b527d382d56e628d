"""The node's parameters: one table, descriptors, validate then apply (STYLE.md §5).

:data:`PARAMETERS` lists every parameter once: its default (the paper's §4.8 values, floats
written as floats), its description and range, and the :class:`PlannerConfig` field it sets.
:func:`settings_from_values` turns a {name: value} mapping into an immutable, validated
:class:`NodeSettings` (the core's ``PlannerConfig.validate()`` checks the MOEA fields);
:class:`ParameterGate` declares the parameters on a node and keeps the current snapshot,
rejecting invalid updates with a reason and swapping the snapshot after accepted ones. Each
plan copies the snapshot when it is queued, so a change applies from the next plan.

The node is a managed (lifecycle) node: its constructor declares ``autostart``, and the
first successful ``configure`` transition builds the gate, which declares the rest and
validates every value (a bad one fails the transition, naming it); a later ``configure``
(after ``cleanup``) keeps the gate, whose values every change validated.
"""
from __future__ import annotations

import math
import re
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..core import OBJECTIVE_NAMES, ConfigError, PlannerConfig
from ..core.config import SAFEST_SEEDS, SAFETY_MEASURES, SIZE_LIMITS, TOOL_SAFETY
from ..core.selection import PREFERENCE_FORMS, Preference, parse_preference

_INT_MAX = 2**31 - 1


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, default, description, range and the config field it sets."""

    name: str
    default: object
    description: str
    field: str | None = None          # PlannerConfig field, None for node settings
    range: tuple[float, float] | None = None
    read_only: bool = False
    constraints: str = ""

    def descriptor(self) -> ParameterDescriptor:
        """The ParameterDescriptor announced to ROS tools (ros2 param describe, rqt)."""
        d = ParameterDescriptor(name=self.name, description=self.description,
                                read_only=self.read_only, additional_constraints=self.constraints)
        if self.range is not None:
            lo, hi = self.range
            if isinstance(self.default, bool):
                pass
            elif isinstance(self.default, int):
                d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
            elif isinstance(self.default, float):
                d.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                             to_value=float(hi), step=0.0)]
        return d


def _probability(op: str, default: float, what: str) -> ParamSpec:
    return ParamSpec(f"operators.{op}", default,
                     f"probability that the {what} operator refines an individual each "
                     "generation (paper §4.2-4.7)", field=f"p_{op}", range=(0.0, 1.0))


#: Every parameter of the node; defaults = the paper's (Xue & Sun 2018, §4.8), except where a
#: description says "beyond the paper" (safety_measure's default is corridor: see README).
PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec("population_size", 80, "NP: individuals in the population",
              field="population_size", range=(1, SIZE_LIMITS["population_size"])),
    ParamSpec("generations", 100, "maximum number of generations",
              field="generations", range=(1, _INT_MAX)),
    ParamSpec("repository_size", 300, "capacity of the non-dominated repository REP",
              field="repository_size", range=(1, SIZE_LIMITS["repository_size"])),
    ParamSpec("grid_divisions", 12, "divisions per objective of REP's adaptive grid",
              field="grid_divisions", range=(1, SIZE_LIMITS["grid_divisions"])),
    _probability("safety", 0.5, "safety"),
    _probability("shortest", 0.1, "shortest-path"),
    _probability("mutation", 0.5, "mutation"),
    _probability("smoothness", 0.5, "smoothness"),
    _probability("shortness", 0.5, "shortness"),
    _probability("position_update", 0.5, "position-update"),
    ParamSpec("velocity_fraction", 0.01,
              "position-update velocity bound as a fraction of the workspace extent per axis",
              field="velocity_fraction", range=(0.0, 1.0), constraints="0 < value <= 1"),
    ParamSpec("safety_grid", 400, "cells per axis of the safety operator's grid",
              field="safety_grid", range=(1, SIZE_LIMITS["safety_grid"])),
    ParamSpec("random_rotation_points", [1, 3],
              "[min, max] rotation points of a random initial path",
              field="random_rotation_points",
              constraints=f"0 <= min <= max <= {SIZE_LIMITS['random_rotation_points']}"),
    ParamSpec("max_shrink_steps", 20,
              "eq. (8) shrink steps before position update keeps the old point",
              field="max_shrink_steps", range=(1, _INT_MAX)),
    ParamSpec("seed_safest_path", True,
              "seed the initial population with the clearance-grid safest path",
              field="seed_safest_path"),
    ParamSpec("seed_shortest_path", True,
              "seed the initial population with the exact visibility-graph shortest path",
              field="seed_shortest_path"),
    ParamSpec("safest_seed", "widest",
              "how the safest initial path is built: grid (paper §4.8, Dijkstra on a clearance "
              "grid) or widest (beyond the paper: shortest path in the most eroded free space "
              "that still joins start and goal)", field="safest_seed",
              constraints="one of: " + ", ".join(SAFEST_SEEDS)),
    ParamSpec("safety_bottleneck_only", False,
              "beyond the paper: the safety operator refines only the segments that set the "
              "path's clearance (paper: every segment, false)", field="safety_bottleneck_only"),
    ParamSpec("safety_measure", TOOL_SAFETY,
              "beyond the paper: how the safety objective measures clearance: corridor (the "
              "least clearance outside the zones of radius endpoint_zone round start and "
              "goal: robots start and stop near walls, and on real maps the paper's measure "
              "ties every path at the endpoints' clearance) or path (paper eq. 3: the least "
              "clearance over the whole path)", field="safety",
              constraints="one of: " + ", ".join(SAFETY_MEASURES)),
    ParamSpec("endpoint_zone", 1.0,
              "radius of the zones round start and goal that corridor safety leaves out, "
              "metres (at most a quarter of the start-goal distance is used); ignored by "
              "safety_measure path", field="endpoint_zone", constraints="finite, >= 0"),
    ParamSpec("route_seeds", 2,
              "beyond the paper: shortest paths of other routes (homotopy classes) added to "
              "the initial population, found by blocking the corridors of those found before; "
              "0 = none", field="route_seeds", range=(0, SIZE_LIMITS["route_seeds"])),
    ParamSpec("max_planning_time", 0.0,
              "wall-time budget of one plan, seconds; 0 = unlimited (generations only)",
              field="max_planning_time", range=(0.0, 86400.0)),
    ParamSpec("seed", -1, "random seed of each plan; -1 = fresh entropy every plan",
              range=(-1, _INT_MAX)),
    ParamSpec("robot_radius", 0.0,
              "obstacle inflation and border shrink, metres (the robot is planned as a point)",
              constraints="finite, >= 0"),
    ParamSpec("frame_id", "map", "frame of every input and output (no TF lookups)",
              read_only=True, constraints="non-empty; set at start-up only"),
    ParamSpec("occupied_threshold", 65, "OccupancyGrid cells with a value >= this are obstacles",
              range=(1, 100)),
    ParamSpec("unknown_is_obstacle", True, "treat unknown (-1) OccupancyGrid cells as obstacles"),
    ParamSpec("workspace", [0.0, 0.0, 0.0, 0.0],
              "[xmin, ymin, xmax, ymax] of the workspace, metres, used when no OccupancyGrid "
              "has arrived (polygon-only maps from the obstacles topic); all zero = unset",
              constraints="all zero, or xmax > xmin and ymax > ymin"),
    ParamSpec("plan_on_goal", True,
              "plan as soon as a goal arrives on goal_pose (preempting a topic-started plan)"),
    ParamSpec("marker_colour_by", "length",
              "objective that colours the ~/markers line strips (green best, red worst)",
              constraints="one of: " + ", ".join(OBJECTIVE_NAMES)),
    ParamSpec("feedback_period", 0.1,
              "shortest interval between two feedback messages of a ~/compute_pareto_set "
              "goal, seconds (feedback follows a generation); 0 = after every generation",
              range=(0.0, 3600.0)),
    ParamSpec("selection", "knee",
              "which path of a set is selected (ParetoSet.selected_index, published on plan, "
              "returned by ~/get_plan) for goal_pose plans and requests with an empty "
              "preference: knee (the paper's best compromise) | shortest | safest | smoothest "
              "| weights:a,b,c | min-clearance:X | max-length:X (X in metres)",
              constraints="a preference: " + " | ".join(PREFERENCE_FORMS)),
    ParamSpec("alternatives", 3,
              "how many route alternatives (each route's best compromise, best first) a "
              "ParetoSet lists; 0 = none", range=(0, _INT_MAX)),
    ParamSpec("replan_on_change", True,
              "when the map or the obstacles change while the last goal_pose goal stands, "
              "replan it warm-started from the previous set and republish"),
    ParamSpec("autostart", True,
              "configure and activate the managed node at start-up (false: wait for "
              "lifecycle transitions, e.g. from nav2's lifecycle_manager)",
              read_only=True, constraints="set at start-up only"),
)

SPECS: dict[str, ParamSpec] = {spec.name: spec for spec in PARAMETERS}

#: The default preference (the paper's best compromise).
KNEE = parse_preference("knee", field="selection")


@dataclass(frozen=True)
class NodeSettings:
    """An immutable, validated snapshot of all parameters.

    Attributes:
        config: the MOEA settings.
        seed: random seed, -1 = fresh entropy for every plan.
        robot_radius: metres. frame_id: frame of all messages.
        occupied_threshold: 1..100. unknown_is_obstacle: -1 cells are obstacles.
        workspace: (xmin, ymin, xmax, ymax) metres, or None.
        plan_on_goal: plan when a goal arrives. marker_colour_by: an OBJECTIVE_NAMES entry.
        feedback_period: seconds between action feedback messages (0 = every generation).
        replan_on_change: replan the standing goal_pose goal when the map changes.
        selection: the preference (parsed ``selection`` parameter) for goal_pose plans and
            requests whose preference is empty.
        alternatives: route alternatives a ParetoSet lists (>= 0).
    """

    config: PlannerConfig
    seed: int
    robot_radius: float
    frame_id: str
    occupied_threshold: int
    unknown_is_obstacle: bool
    workspace: tuple[float, float, float, float] | None
    plan_on_goal: bool
    marker_colour_by: str
    feedback_period: float = 0.1
    replan_on_change: bool = True
    selection: Preference = KNEE
    alternatives: int = 3

    @property
    def rng_seed(self) -> int | None:
        """Seed for ``numpy.random.default_rng`` (None = fresh entropy)."""
        return None if self.seed < 0 else self.seed

    @property
    def map_key(self) -> tuple:
        """The settings a World is built with: a change means building it again."""
        return (self.workspace, self.robot_radius, self.occupied_threshold,
                self.unknown_is_obstacle)


def default_values() -> dict[str, object]:
    """{name: default} of every parameter."""
    return {spec.name: spec.default for spec in PARAMETERS}


def settings_from_values(values: Mapping[str, object]) -> NodeSettings:
    """Build and validate settings from {parameter name: value}; missing names take defaults.

    Raises ConfigError naming the *parameter* (e.g. ``operators.safety``) and the value.
    """
    v = {**default_values(), **values}
    fields = {}
    for spec in PARAMETERS:
        if spec.field is not None:
            value = v[spec.name]
            if spec.field == "random_rotation_points":
                value = tuple(int(x) for x in value)
            fields[spec.field] = value
    try:
        config = PlannerConfig(**fields).validate()
    except ConfigError as exc:
        name = next(s.name for s in PARAMETERS if s.field == exc.field)
        raise ConfigError(name, v[name], exc.reason) from None
    radius = v["robot_radius"]
    if not (isinstance(radius, float) and math.isfinite(radius) and radius >= 0):
        raise ConfigError("robot_radius", radius, "must be a finite number of metres >= 0")
    if not isinstance(v["frame_id"], str) or not v["frame_id"]:
        raise ConfigError("frame_id", v["frame_id"], "must be a non-empty frame name")
    period = v["feedback_period"]
    if not (isinstance(period, float) and math.isfinite(period) and period >= 0):
        raise ConfigError("feedback_period", period, "must be a finite number of seconds >= 0")
    if v["marker_colour_by"] not in OBJECTIVE_NAMES:
        raise ConfigError("marker_colour_by", v["marker_colour_by"],
                          f"must be one of {', '.join(OBJECTIVE_NAMES)}")
    selection = parse_preference(v["selection"], field="selection")   # ConfigError naming it
    alternatives = v["alternatives"]
    if isinstance(alternatives, bool) or not isinstance(alternatives, int) or alternatives < 0:
        raise ConfigError("alternatives", alternatives, "must be an integer >= 0")
    workspace = tuple(float(x) for x in v["workspace"])
    if len(workspace) != 4 or not all(math.isfinite(x) for x in workspace):
        raise ConfigError("workspace", list(workspace), "must be 4 finite numbers "
                          "[xmin, ymin, xmax, ymax]")
    if any(workspace) and not (workspace[2] > workspace[0] and workspace[3] > workspace[1]):
        raise ConfigError("workspace", list(workspace), "needs xmax > xmin and ymax > ymin "
                          "(or all zero = unset)")
    return NodeSettings(config=config, seed=int(v["seed"]), robot_radius=radius,
                        frame_id=v["frame_id"], occupied_threshold=int(v["occupied_threshold"]),
                        unknown_is_obstacle=bool(v["unknown_is_obstacle"]),
                        workspace=workspace if any(workspace) else None,
                        plan_on_goal=bool(v["plan_on_goal"]),
                        marker_colour_by=v["marker_colour_by"],
                        feedback_period=float(v["feedback_period"]),
                        replan_on_change=bool(v["replan_on_change"]),
                        selection=selection, alternatives=alternatives)


class _Shown(str):
    """A value as rclpy printed it (shown without quotes in ConfigError's message)."""

    def __repr__(self) -> str:
        return str(self)


def _value_and_reason(exc: ParameterException) -> tuple[object, str]:
    """Value and reason out of rclpy's start-up parameter exceptions (message text only)."""
    text = str(exc)
    typed = re.match(r"Trying to set parameter '[^']*' to '(.*)' of type '(\w+)', "
                     r"expecting type '(\w+)'", text)
    if typed:
        return _Shown(typed[1]), f"wrong type {typed[2]}, expected {typed[3]}"
    valued = re.match(r"Invalid parameter value \((.*)\) for parameter\. Reason: (.*): [^:]*$",
                      text, re.DOTALL)
    if valued:
        return _Shown(valued[1]), valued[2]
    return _Shown("?"), text


def _plain(value: object) -> object:
    """Parameter values as plain Python (rclpy hands arrays over as array.array)."""
    return list(value) if not isinstance(value, (str, bytes, bool, int, float)) else value


def declare(node: Node, spec: ParamSpec) -> object:
    """Declare one parameter (unless it already is) and return its value as plain Python.

    Raises ConfigError naming it if the start-up value has the wrong type or is out of range.
    """
    if node.has_parameter(spec.name):
        return _plain(node.get_parameter(spec.name).value)
    try:
        declared = node.declare_parameter(spec.name, spec.default, spec.descriptor())
    except ParameterException as exc:  # wrong type or out of range at start-up
        raise ConfigError(spec.name, *_value_and_reason(exc)) from None
    return _plain(declared.value)


class ParameterGate:
    """Declares :data:`PARAMETERS` on a node and guards the current :class:`NodeSettings`.

    Construction declares every parameter not declared yet (overrides from
    ``--ros-args``/``parameter_overrides`` apply), validates the values (ConfigError naming
    the first invalid one), then registers the on-set (validate) and post-set (swap the
    snapshot) callbacks; ``on_apply(settings)`` is called after each accepted change.
    """

    def __init__(self, node: Node, on_apply: Callable[[NodeSettings], None] | None = None):
        values = {spec.name: declare(node, spec) for spec in PARAMETERS}
        self._on_apply = on_apply
        self._lock = threading.Lock()
        self._values = values
        self._settings = settings_from_values(self._values)
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)

    @property
    def settings(self) -> NodeSettings:
        """The snapshot in force now (immutable; copy the reference, not the fields)."""
        with self._lock:
            return self._settings

    def _updated(self, parameters: list[Parameter]) -> dict[str, object]:
        changes = {p.name: _plain(p.value) for p in parameters if p.name in SPECS}
        with self._lock:
            return {**self._values, **changes}

    def _validate(self, parameters: list[Parameter]) -> SetParametersResult:
        try:
            settings_from_values(self._updated(parameters))
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply(self, parameters: list[Parameter]) -> None:
        values = self._updated(parameters)
        settings = settings_from_values(values)
        with self._lock:
            self._values, self._settings = values, settings
        if self._on_apply is not None:
            self._on_apply(settings)
