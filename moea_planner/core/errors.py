"""Typed errors of the planning core.

Every error carries the offending value in its message, in the spirit of nav2's
``nav2_core/planner_exceptions.hpp``; the CLI and the ROS node each map them to an exit
code / error code in one place.
"""
from __future__ import annotations


class PlannerError(Exception):
    """Base class of every error the core raises on bad input or an impossible request."""


class InvalidMapError(PlannerError, ValueError):
    """The map cannot be turned into a workspace (non-finite coordinate, empty free space...)."""


class ConfigError(PlannerError, ValueError):
    """A configuration field holds an invalid value; ``field`` and ``value`` name it."""

    def __init__(self, field: str, value: object, reason: str):
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"invalid config {field}={value!r}: {reason}")


def format_point(point) -> str:
    """``(x, y)`` with up to 15 significant digits: enough that a point just outside a bound
    (10.0000001 against 10) does not print as the bound itself, as ``:g`` would."""
    return f"({float(point[0]):.15g}, {float(point[1]):.15g})"


class EndpointError(PlannerError, ValueError):
    """Start or goal is unusable; ``which`` is ``"start"`` or ``"goal"``, ``point`` its (x, y)."""

    kind = "unusable"

    def __init__(self, which: str, point, detail: str = ""):
        self.which = which
        self.point = tuple(float(v) for v in point)
        msg = f"{which} {format_point(self.point)} is {self.kind}"
        super().__init__(msg + (f": {detail}" if detail else ""))


class EndpointInvalidError(EndpointError):
    """Start or goal has a NaN/inf coordinate or the wrong shape."""

    kind = "not a finite 2-D point"


class EndpointOutsideError(EndpointError):
    """Start or goal lies outside the workspace border."""

    kind = "outside the workspace"


class EndpointOccupiedError(EndpointError):
    """Start or goal lies inside an (inflated) obstacle."""

    kind = "inside an obstacle"


class StartOutsideError(EndpointOutsideError):
    def __init__(self, point, detail: str = ""):
        super().__init__("start", point, detail)


class GoalOutsideError(EndpointOutsideError):
    def __init__(self, point, detail: str = ""):
        super().__init__("goal", point, detail)


class StartOccupiedError(EndpointOccupiedError):
    def __init__(self, point, detail: str = ""):
        super().__init__("start", point, detail)


class GoalOccupiedError(EndpointOccupiedError):
    def __init__(self, point, detail: str = ""):
        super().__init__("goal", point, detail)


class NoValidPathError(PlannerError):
    """No collision-free path joins start and goal (they lie in different free-space components)."""
