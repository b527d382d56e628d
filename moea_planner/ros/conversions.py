"""ROS messages <-> planning core: the only module where both meet.

Inputs: poses (``geometry_msgs``), ``nav_msgs/OccupancyGrid`` and ``visualization_msgs``
markers become NumPy points, a :class:`GridData` snapshot and Shapely polygons; a request's
``preference`` string is parsed by :func:`check_preference`, the one place that validates a
request's preference (the grammar is the core's, :mod:`moea_planner.core.selection`).
Outputs: a :class:`~moea_planner.core.PlanResult` becomes ``nav_msgs/Path``, ``ParetoSet``
(routes, the selected path, the route alternatives) and an RViz ``MarkerArray``, a
:class:`~moea_planner.core.Progress` the action's feedback; :func:`limit_paths` cuts a set to
a client's ``max_paths`` and :func:`reselect` selects another of its paths (``~/select``),
both from the message alone. :func:`error_code` maps every error the core (or this module)
raises to an error code (the same constants in ``PlanParetoSet.Response`` and
``ComputeParetoSet.Result``), in one place (STYLE.md §4, after nav2's planner_server).

Everything here is a pure function of its arguments (no node, no rclpy entity), so the
worker thread may call the input-side helpers and tests can call all of them directly.
Units on every ROS message are SI (REP-103): metres and radians. The core reports smoothness
in degrees; the messages carry radians (:func:`pareto_set_msg`, :func:`feedback_msg`).
Messages are built through the generated classes' public constructors and setters.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Pose, PoseStamped, Quaternion
from moea_planner_interfaces.action import ComputeParetoSet
from moea_planner_interfaces.msg import ParetoPath, ParetoSet
from moea_planner_interfaces.srv import PlanParetoSet
from nav_msgs.msg import OccupancyGrid, Path
from shapely.geometry import Polygon
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ..core import (ConfigError, EndpointInvalidError, GoalOccupiedError, GoalOutsideError,
                    InvalidMapError, NoValidPathError, OBJECTIVE_NAMES, PlannerError, PlanResult,
                    Progress, StartOccupiedError, StartOutsideError)
from ..core.selection import Preference, keep_representative, normalised, parse_preference
from .params import KNEE

Codes = PlanParetoSet.Response

#: Marker types that become obstacle polygons.
OBSTACLE_MARKER_TYPES = {Marker.LINE_STRIP: "LINE_STRIP", Marker.LINE_LIST: "LINE_LIST",
                         Marker.TRIANGLE_LIST: "TRIANGLE_LIST", Marker.CUBE: "CUBE",
                         Marker.CYLINDER: "CYLINDER"}
#: Vertices of the polygon that approximates a CYLINDER footprint (an ellipse).
CYLINDER_VERTICES = 32


class InputError(ValueError):
    """A message cannot be used: wrong frame, non-finite value, malformed grid or marker."""


class NoMapError(PlannerError):
    """No map yet: neither an OccupancyGrid nor a ``workspace`` parameter defines the bounds."""


class PlanCancelled(PlannerError):
    """The plan was cancelled (by its client, a preempting goal, or the node shutting down)."""


class PlanTimeout(PlannerError):
    """The time budget ran out before a first path was found."""


class NodeInactive(PlannerError):
    """The managed node is not active (unconfigured or inactive): it serves no plans."""


# --------------------------------------------------------------------------- error codes
_ERROR_CODES = (  # checked in order: subclasses before their bases
    (NoMapError, Codes.NO_MAP, "no map"),
    (InvalidMapError, Codes.NO_MAP, "map unusable"),
    (InputError, Codes.INVALID_REQUEST, "invalid request"),
    (EndpointInvalidError, Codes.INVALID_REQUEST, "invalid request"),
    (ConfigError, Codes.INVALID_REQUEST, "invalid request"),
    (StartOutsideError, Codes.START_OUTSIDE_MAP, "start outside map"),
    (GoalOutsideError, Codes.GOAL_OUTSIDE_MAP, "goal outside map"),
    (StartOccupiedError, Codes.START_OCCUPIED, "start occupied"),
    (GoalOccupiedError, Codes.GOAL_OCCUPIED, "goal occupied"),
    (NoValidPathError, Codes.NO_VALID_PATH, "no valid path"),
    (PlanTimeout, Codes.TIMEOUT, "timeout"),
    (PlanCancelled, Codes.CANCELLED, "cancelled"),
    (NodeInactive, Codes.INACTIVE, "inactive"),
)

#: error code -> constant name, for logs. ComputeParetoSet.Result defines the same constants
#: (test_ros_conversions checks that they agree).
ERROR_NAMES = {getattr(Codes, name): name for name in
               ("NONE", "UNKNOWN", "NO_MAP", "START_OUTSIDE_MAP", "GOAL_OUTSIDE_MAP",
                "START_OCCUPIED", "GOAL_OCCUPIED", "NO_VALID_PATH", "TIMEOUT", "CANCELLED",
                "INVALID_REQUEST", "INACTIVE")}


def error_code(exc: BaseException) -> tuple[int, str]:
    """The error code and message for an error raised while planning (the values of
    ``PlanParetoSet.Response`` and ``ComputeParetoSet.Result``).

    The message is the code's label and the exception's text (the label once: some texts
    already start with it). Anything unexpected maps to UNKNOWN with the exception's type and
    text, never a traceback.
    """
    for kind, code, label in _ERROR_CODES:
        if isinstance(exc, kind):
            text = str(exc)
            return code, text if text.startswith(label) else f"{label}: {text}"
    return Codes.UNKNOWN, f"unexpected error {type(exc).__name__}: {exc}"


# --------------------------------------------------------------------------- inputs
def check_preference(preference: str, default: Preference) -> Preference:
    """Parse a request's ``preference`` (the core's grammar: knee | shortest | safest |
    smoothest | weights:a,b,c | min-clearance:X | max-length:X); an empty (or blank) one is
    ``default``, the ``selection`` parameter. InputError naming the text otherwise."""
    if not preference.strip():
        return default
    try:
        return parse_preference(preference)
    except ConfigError as exc:
        raise InputError(f"preference {preference!r} is not valid: {exc.reason}") from None


def check_budget(seconds: float) -> float:
    """Validate a request's ``max_planning_time`` (s); InputError naming a bad value."""
    if not (math.isfinite(seconds) and seconds >= 0):
        raise InputError(f"max_planning_time must be a finite number of seconds >= 0, "
                         f"got {seconds}")
    return float(seconds)


def check_frame(header: Header, frame_id: str, what: str) -> None:
    """Raise InputError unless ``header.frame_id`` is ``frame_id`` (the node does no TF)."""
    if header.frame_id != frame_id:
        raise InputError(f"{what} is in frame '{header.frame_id}', but the planner works in "
                         f"frame '{frame_id}' (no TF lookup: send it in '{frame_id}')")


def yaw_of(q: Quaternion) -> float:
    """Rotation about z of a quaternion, radians (roll and pitch ignored)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_xy(pose_stamped: PoseStamped, frame_id: str, what: str) -> np.ndarray:
    """Check frame and finiteness of a pose; return its (x, y), shape (2,) float64."""
    check_frame(pose_stamped.header, frame_id, what)
    return pose_to_xy(pose_stamped.pose, what)


def pose_to_xy(pose: Pose, what: str) -> np.ndarray:
    """(x, y) of a Pose, shape (2,); InputError naming the value if anything is NaN/inf."""
    p, q = pose.position, pose.orientation
    values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{what} has a non-finite value: position ({p.x}, {p.y}, {p.z}), "
                         f"orientation ({q.x}, {q.y}, {q.z}, {q.w})")
    return np.array([p.x, p.y])


@dataclass(frozen=True)
class GridData:
    """An OccupancyGrid as arrays.

    Attributes:
        data: (H, W) int8, row 0 = the map's bottom row; -1 unknown, 0..100 occupancy percent.
        resolution: cell edge, metres.
        origin: (x0, y0) of cell (0, 0)'s outer corner, metres.
        yaw: rotation of the grid about ``origin``, radians (almost always 0).
    """

    data: np.ndarray
    resolution: float
    origin: tuple[float, float]
    yaw: float = 0.0


def grid_from_msg(msg: OccupancyGrid, frame_id: str) -> GridData:
    """Validate an OccupancyGrid and view its data as (H, W) int8 (no copy of the cells).

    Raises InputError for a wrong frame, a non-positive or non-finite resolution, an empty
    grid, a non-finite origin, ``len(data) != width * height``, or a cell value outside
    -1..100 (the message names the first one and its cell).
    """
    check_frame(msg.header, frame_id, "map")
    info = msg.info
    if not (math.isfinite(info.resolution) and info.resolution > 0):
        raise InputError(f"map resolution must be a finite number > 0, got {info.resolution}")
    if info.width == 0 or info.height == 0:
        raise InputError(f"map is empty ({info.width} x {info.height} cells)")
    origin = pose_to_xy(info.origin, "map origin")
    # rclpy stores int8[] as array('b'); frombuffer keeps -1 = unknown (a uint8 view would
    # turn it into 255).
    data = np.frombuffer(msg.data, dtype=np.int8) if len(msg.data) else np.zeros(0, np.int8)
    if data.size != info.width * info.height:
        raise InputError(f"map data has {data.size} cells, expected width x height = "
                         f"{info.width} x {info.height} = {info.width * info.height}")
    if data.min() < -1 or data.max() > 100:   # two reductions; the mask only for a bad grid
        bad = (data < -1) | (data > 100)
        k = int(np.argmax(bad))
        row, column = divmod(k, info.width)
        raise InputError(f"map value {int(data[k])} at row {row}, column {column} (data[{k}]) "
                         f"is outside -1..100 (-1 unknown, 0..100 occupancy percent; "
                         f"{int(bad.sum())} such cells)")
    return GridData(data.reshape(info.height, info.width), float(info.resolution),
                    (float(origin[0]), float(origin[1])), yaw_of(info.origin.orientation))


def _marker_points(marker: Marker) -> np.ndarray:
    """``marker.points`` transformed by ``marker.pose`` into the header frame, (N, 2)."""
    if not marker.points:
        return np.zeros((0, 2))
    local = np.array([(p.x, p.y) for p in marker.points], dtype=float)
    return _transform(local, marker.pose)


def _transform(local: np.ndarray, pose: Pose) -> np.ndarray:
    """Planar rigid transform of (N, 2) points by a Pose (yaw only)."""
    yaw = yaw_of(pose.orientation)
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.array([pose.position.x, pose.position.y])


def marker_polygons(marker: Marker) -> list[Polygon]:
    """The obstacle polygons of one ADD marker, in the marker's header frame.

    * LINE_STRIP: its points are the outline of one polygon (closed implicitly).
    * LINE_LIST: point pairs are edges; every closed loop of edges bounds a polygon.
    * TRIANGLE_LIST: every three points are a triangle.
    * CUBE: the scale.x x scale.y rectangle centred on the pose, rotated by its yaw.
    * CYLINDER: the ellipse of diameters scale.x, scale.y centred on the pose (a polygon with
      ``CYLINDER_VERTICES`` vertices).

    Raises InputError naming the marker if the type is unsupported, a value is not finite,
    or the marker encloses no area.
    """
    name = f"marker ns='{marker.ns}' id={marker.id}"
    kind = OBSTACLE_MARKER_TYPES.get(marker.type)
    if kind is None:
        raise InputError(f"{name} has type {marker.type}, which is not an obstacle shape "
                         f"(supported: {', '.join(OBSTACLE_MARKER_TYPES.values())})")
    pose_to_xy(marker.pose, name + " pose")
    points = _marker_points(marker)
    if not np.isfinite(points).all():
        raise InputError(f"{name} ({kind}) has a non-finite point")
    if kind == "LINE_STRIP":
        polys = [Polygon(points)] if len(points) >= 3 else []
    elif kind == "LINE_LIST":
        edges = shapely.linestrings(points[: len(points) // 2 * 2].reshape(-1, 2, 2))
        noded = shapely.get_parts(shapely.union_all(edges)) if len(edges) else []
        polys = list(shapely.get_parts(shapely.polygonize(noded)))
    elif kind == "TRIANGLE_LIST":
        polys = [Polygon(t) for t in points[: len(points) // 3 * 3].reshape(-1, 3, 2)]
    else:
        sx, sy = marker.scale.x, marker.scale.y
        if not (math.isfinite(sx) and math.isfinite(sy)):
            raise InputError(f"{name} ({kind}) has a non-finite scale ({sx}, {sy})")
        if kind == "CUBE":
            local = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]) / 2.0
        else:
            t = np.linspace(0.0, 2.0 * math.pi, CYLINDER_VERTICES, endpoint=False)
            local = np.column_stack([sx / 2.0 * np.cos(t), sy / 2.0 * np.sin(t)])
        polys = [Polygon(_transform(local, marker.pose))]
    polys = [p if p.is_valid else shapely.make_valid(p) for p in polys]
    parts = [g for p in polys for g in shapely.get_parts(p)
             if isinstance(g, Polygon) and g.area > 0]
    if not parts:
        raise InputError(f"{name} ({kind}) encloses no area (check its points / scale)")
    return parts


class MarkerObstacles:
    """Obstacle polygons kept per (ns, id), updated by MarkerArray messages.

    Not thread-safe by itself; the node calls it from one callback group.
    """

    def __init__(self) -> None:
        self._polygons: dict[tuple[str, int], list[Polygon]] = {}

    def apply(self, msg: MarkerArray, frame_id: str) -> list[str]:
        """Apply ADD/MODIFY, DELETE and DELETEALL (all, or one namespace if ``ns`` is set) in
        order. Returns one problem text per marker that was rejected (the others still apply).
        """
        problems = []
        for marker in msg.markers:
            key = (marker.ns, marker.id)
            if marker.action == Marker.DELETEALL:
                self._polygons = ({} if not marker.ns else
                                  {k: v for k, v in self._polygons.items() if k[0] != marker.ns})
            elif marker.action == Marker.DELETE:
                self._polygons.pop(key, None)
            elif marker.action == Marker.ADD:
                try:
                    check_frame(marker.header, frame_id, f"marker ns='{marker.ns}' id={marker.id}")
                    self._polygons[key] = marker_polygons(marker)
                except InputError as exc:
                    problems.append(str(exc))
            else:
                problems.append(f"marker ns='{marker.ns}' id={marker.id} has unknown action "
                                f"{marker.action}")
        return problems

    def polygons(self) -> tuple[Polygon, ...]:
        """All current obstacle polygons, frame = the node's frame_id."""
        return tuple(p for key in sorted(self._polygons) for p in self._polygons[key])


# --------------------------------------------------------------------------- outputs
def to_duration(seconds: float) -> Duration:
    """A builtin_interfaces Duration from seconds >= 0."""
    nanoseconds = int(round(max(seconds, 0.0) * 1e9))
    return Duration(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def path_msg(points: np.ndarray, header: Header, goal_yaw: float | None = None) -> Path:
    """A nav_msgs/Path through points (N, 2): each pose faces the next point; the last one
    has ``goal_yaw`` (radians) if given, else the heading of the last segment. Every pose
    shares ``header``.

    Built with the generated classes' public setters; their cost per pose adds up on a set
    of ~10^4 poses, which benchmarks/bench_node.py measures against the plan.
    """
    points = np.asarray(points, dtype=float)
    steps = np.diff(points, axis=0)
    yaws = np.arctan2(steps[:, 1], steps[:, 0]) if len(steps) else np.zeros(0)
    last = goal_yaw if goal_yaw is not None else (float(yaws[-1]) if len(yaws) else 0.0)
    yaws = np.append(yaws, last)
    msg = Path()
    msg.header = header
    msg.poses = [_pose_stamped(header, x, y, qz, qw) for x, y, qz, qw in
                 zip(points[:, 0].tolist(), points[:, 1].tolist(),
                     np.sin(yaws / 2.0).tolist(), np.cos(yaws / 2.0).tolist())]
    return msg


def _pose_stamped(header: Header, x: float, y: float, qz: float, qw: float) -> PoseStamped:
    """A PoseStamped at (x, y, 0) with orientation (0, 0, qz, qw)."""
    stamped = PoseStamped()
    stamped.header = header
    pose = stamped.pose
    pose.position.x, pose.position.y = x, y
    pose.orientation.z, pose.orientation.w = qz, qw
    return stamped


def preference_text(preference: Preference) -> str:
    """How a preference is shown in ParetoSet.preference and the logs ("knee" for "")."""
    return preference.text.strip() or preference.kind


def objectives_of(pareto_set: ParetoSet) -> np.ndarray:
    """(M, 3) float64 rows (length m, safety m, smoothness rad) of a ParetoSet's paths, in
    message order: what :func:`reselect` and :func:`limit_paths` select from, as a client
    would (a preference picks the same row in radians as in degrees: every rule compares
    objectives normalised over the set, or length and safety)."""
    return np.array([(p.length, p.safety, p.smoothness) for p in pareto_set.paths],
                    dtype=float).reshape(-1, 3)


def pareto_set_msg(result: PlanResult, header: Header, *, goal_yaw: float | None = None,
                   preference: Preference | None = None, alternatives: int = 3) -> ParetoSet:
    """A ParetoSet message of the whole ``result``, paths sorted by (length, safety,
    smoothness); smoothness in radians (the core's is in degrees). Each path carries its
    route; ``best_index`` is the result's best compromise, ``selected_index`` the path
    ``preference`` picks (None: knee) and ``alternatives`` ``result.alternatives(alternatives)``,
    all as indices of the sorted paths."""
    order = np.lexsort(np.asarray(result.objectives).T[::-1]).tolist()
    position = {k: i for i, k in enumerate(order)}
    if result.best_index not in position:
        raise ValueError(f"the result's best_index {result.best_index} is not one of its "
                         f"{len(order)} paths")
    routes = result.routes
    msg = ParetoSet(header=header, best_index=position[result.best_index],
                    generations=int(result.generations),
                    planning_time=to_duration(result.elapsed_s))
    for k in order:
        item = ParetoPath()
        item.path = path_msg(result.paths[k], header, goal_yaw)
        length, safety, smoothness = (float(v) for v in result.objectives[k])
        item.length, item.safety, item.smoothness = length, safety, math.radians(smoothness)
        item.route = int(routes[k])
        msg.paths.append(item)
    msg.alternatives = [position[k] for k in result.alternatives(alternatives)]
    return reselect(msg, preference or KNEE, copy=False)


def reselect(pareto_set: ParetoSet, preference: Preference, copy: bool = True) -> ParetoSet:
    """``pareto_set`` with ``selected_index`` = the path ``preference`` picks from its
    objectives (:func:`objectives_of`) and ``preference`` its text. ``copy``: a new message
    sharing the path messages (the original is left as it is); else set in place. ValueError
    for an empty set."""
    index = preference.select(objectives_of(pareto_set))
    if copy:
        pareto_set = ParetoSet(header=pareto_set.header, paths=pareto_set.paths,
                               best_index=pareto_set.best_index,
                               alternatives=pareto_set.alternatives,
                               generations=pareto_set.generations,
                               planning_time=pareto_set.planning_time)
    pareto_set.selected_index = index
    pareto_set.preference = preference_text(preference)
    return pareto_set


def keep_paths(pareto_set: ParetoSet, max_paths: int,
               objectives: np.ndarray | None = None) -> list[int]:
    """Which paths of ``pareto_set`` a client asking for at most ``max_paths`` gets (0 = all;
    ascending indices): the core's representative subset
    (:func:`~moea_planner.core.selection.keep_representative`: the selected path, each
    objective's extreme, each route's best compromise, then the paths adding most
    hypervolume). ``objectives``: :func:`objectives_of` the set, if already computed."""
    if objectives is None:
        objectives = objectives_of(pareto_set)
    routes = np.array([p.route for p in pareto_set.paths], dtype=np.int64)
    return keep_representative(objectives, routes, max_paths, pareto_set.selected_index)


def feedback_msg(progress: Progress, elapsed_s: float) -> ComputeParetoSet.Feedback:
    """The action's feedback after a generation: ``elapsed_s`` since the goal arrived;
    best objective values in SI units (smoothness in radians)."""
    length, safety, smoothness = (float(v) for v in progress.best)
    return ComputeParetoSet.Feedback(
        generation=int(progress.generation), elapsed=to_duration(elapsed_s),
        set_size=int(progress.repository_size), best_length=length, best_safety=safety,
        best_smoothness=math.radians(smoothness))


def limit_paths(pareto_set: ParetoSet, max_paths: int) -> ParetoSet:
    """A ParetoSet with at most ``max_paths`` of the paths (0 = all; see :func:`keep_paths`),
    sharing the path messages of ``pareto_set``; ``selected_index``, ``best_index`` and
    ``alternatives`` index the paths kept. The selected path is always kept; the best
    compromise is unless ``max_paths`` < 5 leaves no room for it beside the selected path
    and the extremes: then ``best_index`` is the kept path nearest the ideal point over the
    whole set (the best compromise's own measure). Alternatives left out are not listed."""
    n = len(pareto_set.paths)
    if max_paths == 0 or max_paths >= n:
        return pareto_set
    objectives = objectives_of(pareto_set)
    keep = keep_paths(pareto_set, max_paths, objectives)
    position = {k: i for i, k in enumerate(keep)}
    best = pareto_set.best_index
    if best not in position:
        distance = np.linalg.norm(normalised(objectives), axis=1)
        best = min(keep, key=lambda k: (distance[k], k))
    return ParetoSet(header=pareto_set.header, paths=[pareto_set.paths[k] for k in keep],
                     best_index=position[best],
                     selected_index=position[pareto_set.selected_index],
                     preference=pareto_set.preference,
                     alternatives=[position[k] for k in pareto_set.alternatives if k in position],
                     generations=pareto_set.generations, planning_time=pareto_set.planning_time)


def _colour(t: float) -> ColorRGBA:
    """Green (t = 0, the best value of the objective) through yellow to red (t = 1)."""
    t = min(max(t, 0.0), 1.0)
    return ColorRGBA(r=float(min(1.0, 2.0 * t)), g=float(min(1.0, 2.0 * (1.0 - t))), b=0.0, a=1.0)


def markers_msg(pareto_set: ParetoSet, colour_by: str, line_width: float,
                ns: str = "pareto_paths") -> MarkerArray:
    """RViz markers for a ParetoSet: DELETEALL first, then one LINE_STRIP per path (id = its
    index) coloured by objective ``colour_by`` (one of OBJECTIVE_NAMES; green = best value in
    the set, red = worst); the selected path is three times as wide, the other route
    alternatives twice."""
    if colour_by not in OBJECTIVE_NAMES:
        raise ValueError(f"colour_by must be one of {OBJECTIVE_NAMES}, got {colour_by!r}")
    header = pareto_set.header
    out = MarkerArray()
    out.markers.append(Marker(header=header, ns=ns, id=0, action=Marker.DELETEALL))
    values = np.array([getattr(p, colour_by) for p in pareto_set.paths], dtype=float)
    span = float(values.max() - values.min()) if len(values) else 0.0
    alternatives = set(pareto_set.alternatives)
    for k, item in enumerate(pareto_set.paths):
        width = 3.0 if k == pareto_set.selected_index else 2.0 if k in alternatives else 1.0
        marker = Marker(header=header, ns=ns, id=k, type=Marker.LINE_STRIP, action=Marker.ADD)
        marker.pose.orientation.w = 1.0
        marker.scale.x = float(line_width * width)
        marker.color = _colour((values[k] - values.min()) / span if span > 0 else 0.0)
        marker.points = [p.pose.position for p in item.path.poses]   # shared, not copied
        out.markers.append(marker)
    return out
