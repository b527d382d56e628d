"""Helpers of the test_ros_* modules (imported only when ROS is available).

``Spinner`` spins a MultiThreadedExecutor in a thread the reliable way measured in
../shared/ros-wheels.md (spin_once with a stop flag; join; then shutdown). ``Probe`` is the
test's own node: publishers for every planner input, subscribers recording every output
(and the planner's log lines on /rosout), service clients, the action client and the
lifecycle clients. ``HeldPlanner`` stands in for the core's Planner when a test decides when
plans finish, ``HeldPreparation`` for prepare_world. Nothing here sleeps: waits are
``threading.Event``/``Condition`` waits with a deadline.
"""
from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

import numpy as np
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from moea_planner_interfaces.action import ComputeParetoSet
from moea_planner_interfaces.msg import ParetoSet
from moea_planner_interfaces.srv import PlanParetoSet, SelectPath
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import Log
from rclpy.action import ActionClient
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import MarkerArray

from moea_planner.core import Planner, prepare_world
from moea_planner.ros.node import PlannerNode, quiesce_executor

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Generous deadline of any single wait (a failure, not a speed check).
TIMEOUT = 30.0
#: Small, fast MOEA settings for tests.
FAST = {"population_size": 10, "generations": 4, "repository_size": 20, "safety_grid": 40,
        "seed": 7}


def overrides(**values) -> list[Parameter]:
    """parameter_overrides for PlannerNode: FAST settings updated by ``values``
    (``operators__safety`` stands for ``operators.safety``)."""
    merged = {**FAST, **{k.replace("__", "."): v for k, v in values.items()}}
    return [Parameter(name, value=value) for name, value in merged.items()]


def wait_until(predicate: Callable[[], bool], timeout: float = TIMEOUT) -> bool:
    """Poll ``predicate`` every 10 ms until true or ``timeout`` seconds pass."""
    tick = threading.Event()
    deadline = threading.Event()
    timer = threading.Timer(timeout, deadline.set)
    timer.start()
    try:
        while not predicate():
            if deadline.is_set():
                return False
            tick.wait(0.01)
        return True
    finally:
        timer.cancel()


class Spinner:
    """Spin nodes on a MultiThreadedExecutor in a background thread until close()."""

    def __init__(self, context, *nodes: Node, num_threads: int = 8):
        self.executor = MultiThreadedExecutor(num_threads=num_threads, context=context)
        self._nodes, self._threads = nodes, num_threads
        for node in nodes:
            self.executor.add_node(node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        """Wait for every callback to return (still spinning), stop, shut the executor down."""
        quiesce_executor(self.executor, self._nodes, self._threads)
        self._stop.set()
        self._thread.join()
        self.executor.shutdown()


class Recorder:
    """Messages received on one topic, with a condition to wait on."""

    def __init__(self) -> None:
        self.messages: list = []
        self._cv = threading.Condition()

    def __call__(self, msg) -> None:
        with self._cv:
            self.messages.append(msg)
            self._cv.notify_all()

    def wait_for(self, count: int = 1, timeout: float = TIMEOUT) -> bool:
        """Wait until at least ``count`` messages have arrived."""
        with self._cv:
            return self._cv.wait_for(lambda: len(self.messages) >= count, timeout)


class Probe(Node):
    """The test's node: talks to a planner node named ``planner`` in the root namespace."""

    def __init__(self, context, planner: str = "planner"):
        super().__init__("probe", context=context)
        self.planner_name = planner
        self.created = self.get_clock().now().nanoseconds
        self.pub_map = self.create_publisher(OccupancyGrid, "map", LATCHED)
        self.pub_obstacles = self.create_publisher(MarkerArray, "obstacles", 10)
        self.pub_start = self.create_publisher(PoseStamped, "start", 10)
        self.pub_initialpose = self.create_publisher(PoseWithCovarianceStamped, "initialpose", 10)
        self.pub_goal = self.create_publisher(PoseStamped, "goal_pose", 10)
        self.pareto_sets, self.paths, self.plans, self.markers = (Recorder() for _ in range(4))
        self.create_subscription(ParetoSet, f"{planner}/pareto_set", self.pareto_sets, LATCHED)
        self.create_subscription(Path, f"{planner}/pareto_paths", self.paths,
                                 QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        self.create_subscription(Path, "plan", self.plans, LATCHED)
        self.create_subscription(MarkerArray, f"{planner}/markers", self.markers, LATCHED)
        self.logs = Recorder()   # every node's /rosout lines, the planner's earlier ones too
        self.rosout = self.create_subscription(Log, "/rosout", self.logs,
                                 QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                                            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.plan_client = self.create_client(PlanParetoSet, f"{planner}/plan")
        self.get_plan_client = self.create_client(GetPlan, f"{planner}/get_plan")
        self.select_client = self.create_client(SelectPath, f"{planner}/select")
        self.action_client = ActionClient(self, ComputeParetoSet, f"{planner}/compute_pareto_set")
        self.change_state_client = self.create_client(ChangeState, f"{planner}/change_state")
        self.get_state_client = self.create_client(GetState, f"{planner}/get_state")

    def wait_connected(self) -> None:
        """Block until the planner's subscriptions, services and action are matched."""
        pubs = (self.pub_map, self.pub_obstacles, self.pub_start, self.pub_initialpose,
                self.pub_goal)
        assert wait_until(lambda: all(p.get_subscription_count() > 0 for p in pubs)), \
            "planner subscriptions not discovered"
        # The planner's /rosout publisher besides this node's own.
        assert wait_until(lambda: self.rosout.get_publisher_count() >= 2), \
            "the planner's /rosout not discovered"
        assert self.plan_client.wait_for_service(timeout_sec=TIMEOUT)
        assert self.get_plan_client.wait_for_service(timeout_sec=TIMEOUT)
        assert self.select_client.wait_for_service(timeout_sec=TIMEOUT)
        assert self.action_client.wait_for_server(timeout_sec=TIMEOUT)

    def transition(self, transition_id: int) -> bool:
        """Ask the planner for a lifecycle transition (Transition.TRANSITION_*)."""
        assert self.change_state_client.wait_for_service(timeout_sec=TIMEOUT)
        response = self.call(self.change_state_client,
                             ChangeState.Request(transition=Transition(id=transition_id)))
        assert response is not None, "no answer to change_state"
        return response.success

    def state(self) -> str:
        """The planner's lifecycle state label."""
        assert self.get_state_client.wait_for_service(timeout_sec=TIMEOUT)
        return self.call(self.get_state_client, GetState.Request()).current_state.label

    def send_goal(self, goal, start=None, *, frame: str = "map", max_paths: int = 0,
                  max_planning_time: float = 0.0, preference: str = "") -> "GoalRun":
        """Send an action goal; the returned GoalRun records its feedback and result."""
        return GoalRun(self.action_client, goal_request(
            goal, start, frame=frame, max_paths=max_paths,
            max_planning_time=max_planning_time, preference=preference))

    def log_lines(self, text: str) -> list[Log]:
        """The planner's log lines received on /rosout so far that contain ``text``, logged
        since this probe was made (an earlier test's planner had the same name)."""
        since = self.created
        return [m for m in list(self.logs.messages)
                if m.name == self.planner_name and text in m.msg
                and m.stamp.sec * 1_000_000_000 + m.stamp.nanosec >= since]

    def wait_for_log(self, text: str, count: int = 1, timeout: float = TIMEOUT) -> list[Log]:
        """:meth:`log_lines` once ``count`` of them have arrived (fewer on timeout)."""
        wait_until(lambda: len(self.log_lines(text)) >= count, timeout)
        return self.log_lines(text)

    def call(self, client, request, timeout: float = TIMEOUT):
        """Call a service and wait for its response (None on timeout)."""
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        if not done.wait(timeout):
            return None
        return future.result()

    def call_async(self, client, request) -> tuple[threading.Event, object]:
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        return done, future

    def plan(self, goal, start=None, *, frame: str = "map", max_paths: int = 0,
             max_planning_time: float = 0.0, preference: str = "", timeout: float = TIMEOUT):
        return self.call(self.plan_client,
                         plan_request(goal, start, frame=frame, max_paths=max_paths,
                                      max_planning_time=max_planning_time,
                                      preference=preference), timeout)

    def select(self, preference: str, timeout: float = TIMEOUT) -> SelectPath.Response:
        """Call ~/select and return its response (None on timeout)."""
        return self.call(self.select_client, SelectPath.Request(preference=preference), timeout)


def pose(x: float, y: float, frame: str = "map", yaw: float = 0.0) -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return msg


class GoalRun:
    """One ComputeParetoSet goal: ``accepted`` / ``finished`` events, ``feedback`` (a
    Recorder), ``result`` (the Result) and ``status`` once finished, ``handle``."""

    def __init__(self, client: ActionClient, goal: ComputeParetoSet.Goal):
        self.feedback = Recorder()
        self.accepted, self.finished = threading.Event(), threading.Event()
        self.handle = self.result = self.status = None
        self.finished_at = None
        future = client.send_goal_async(goal, feedback_callback=lambda m: self.feedback(m.feedback))
        future.add_done_callback(self._on_goal_response)

    def _on_goal_response(self, future) -> None:
        self.handle = future.result()
        self.accepted.set()
        if self.handle.accepted:
            self.handle.get_result_async().add_done_callback(self._on_result)

    def _on_result(self, future) -> None:
        response = future.result()
        self.result, self.status = response.result, response.status
        self.finished_at = time.monotonic()
        self.finished.set()

    def wait(self, timeout: float = TIMEOUT) -> "GoalRun":
        assert self.finished.wait(timeout), "the goal never finished"
        return self

    def cancel(self) -> float:
        """Request cancellation; returns the time of the request (time.monotonic())."""
        assert self.accepted.wait(TIMEOUT) and self.handle.accepted
        t = time.monotonic()
        self.handle.cancel_goal_async()
        return t


def _request(kind, goal, start, frame: str, **fields):
    request = kind(use_start=start is not None, **fields)
    request.goal = pose(*goal, frame=frame)
    if start is not None:
        request.start = pose(*start, frame=frame)
    return request


def goal_request(goal, start=None, *, frame: str = "map", max_paths: int = 0,
                 max_planning_time: float = 0.0, preference: str = "") -> ComputeParetoSet.Goal:
    return _request(ComputeParetoSet.Goal, goal, start, frame, max_paths=max_paths,
                    max_planning_time=max_planning_time, preference=preference)


def plan_request(goal, start=None, *, frame: str = "map", max_paths: int = 0,
                 max_planning_time: float = 0.0, preference: str = "") -> PlanParetoSet.Request:
    return _request(PlanParetoSet.Request, goal, start, frame, max_paths=max_paths,
                    max_planning_time=max_planning_time, preference=preference)


# ----------------------------------------------------------------------- grid fixtures
RESOLUTION = 0.25
ORIGIN = (-1.0, -2.0)


def wall_grid(gap: bool = True) -> np.ndarray:
    """40 x 40 cells (10 m x 10 m from ORIGIN): a wall at x in [3.5, 4.5] m with a gap at
    y in [5.5, 6.5] m (if ``gap``), and an unknown (-1) block at x in [6.5, 9] m,
    y in [-2, -0.75] m. Row 0 = bottom."""
    grid = np.zeros((40, 40), dtype=np.int8)
    grid[:, 18:22] = 100
    if gap:
        grid[30:34, 18:22] = 0
    grid[0:5, 30:40] = -1
    return grid


def grid_msg(grid: np.ndarray, frame: str = "map") -> OccupancyGrid:
    msg = OccupancyGrid()
    msg.header.frame_id = frame
    msg.info.resolution = RESOLUTION
    msg.info.height, msg.info.width = grid.shape
    msg.info.origin.position.x, msg.info.origin.position.y = ORIGIN
    msg.info.origin.orientation.w = 1.0
    msg.data = grid.astype(np.int8).ravel().tolist()
    return msg


def poses_xy(path: Path) -> np.ndarray:
    return np.array([(p.pose.position.x, p.pose.position.y) for p in path.poses])


def objectives(pareto: ParetoSet) -> np.ndarray:
    """(M, 3) rows (length m, safety m, smoothness rad) of a ParetoSet, in message order:
    what a client selects from (written out here, independently of the node's code)."""
    return np.array([[p.length, p.safety, p.smoothness] for p in pareto.paths]).reshape(-1, 3)


def blocked_samples(points: np.ndarray, grid: np.ndarray, *, eps: float = 1e-6,
                    step: float = RESOLUTION / 8) -> np.ndarray:
    """Independent collision check against the raw grid: sample every segment each ``step``
    metres; return the samples lying inside an obstacle or unknown cell (more than ``eps``
    from its edges) or outside the grid."""
    bad = []
    for a, b in zip(points[:-1], points[1:]):
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
        for t in np.linspace(0.0, 1.0, n):
            p = a + t * (b - a)
            u = (p - np.asarray(ORIGIN)) / RESOLUTION        # (column, row) in cells
            if (u < -eps).any() or u[0] > grid.shape[1] + eps or u[1] > grid.shape[0] + eps:
                bad.append(p)
                continue
            c, r = np.floor(u).astype(int)
            frac = u - np.floor(u)
            inside = (frac > eps).all() and (frac < 1 - eps).all()
            if inside and 0 <= r < grid.shape[0] and 0 <= c < grid.shape[1] \
                    and (grid[r, c] >= 65 or grid[r, c] < 0):
                bad.append(p)
    return np.array(bad)


def recording_planner(seen: list) -> Callable:
    """A planner factory for PlannerNode that appends each plan's PlannerConfig to ``seen``
    and then plans for real."""
    def factory(world, start, goal, config, **kwargs):
        seen.append(config)
        return Planner(world, start, goal, config, **kwargs)
    return factory


def remote_parameter_setter(probe: Node, node_name: str = "planner") -> Callable:
    """``set_remote(name, value)``: sets one parameter of ``node_name`` through its parameter
    service (as ``ros2 param set`` does) and returns its SetParametersResult."""
    client = AsyncParameterClient(probe, node_name)
    assert client.wait_for_services(timeout_sec=TIMEOUT)

    def set_remote(name, value):
        done = threading.Event()
        future = client.set_parameters([Parameter(name, value=value)])
        future.add_done_callback(lambda _: done.set())
        assert done.wait(TIMEOUT)
        return future.result().results[0]
    return set_remote


class HeldPlanner:
    """A ``planner=`` stand-in whose runs wait until the test says so.

    Each run records its goal in ``goals`` (a Recorder of (x, y) tuples) and its warm-start
    paths in ``initial``; its first step waits until the run's termination fires (cancel,
    deadline: preempted, or the node shuts down) or ``release`` is set, then the real
    Planner goes on (stopping at once if it was cancelled). Once ``release`` is set, runs go
    straight through.
    """

    def __init__(self) -> None:
        self.goals = Recorder()
        self.initial: list = []
        self.release = threading.Event()

    def __call__(self, world, start, goal, config, **kwargs):
        self.goals(tuple(float(v) for v in goal))
        self.initial.append(kwargs.get("initial_paths"))
        return _Held(Planner(world, start, goal, config, **kwargs), self.release)


class _Held:
    def __init__(self, planner: Planner, release: threading.Event):
        self._planner, self._release = planner, release

    def step(self) -> None:
        while not self._release.wait(0.005) and self._planner.has_next():
            pass
        self._planner.step()

    def __getattr__(self, name):
        return getattr(self._planner, name)


class HeldPreparation:
    """A ``prepare=`` stand-in: holds the map preparation, polling its checkpoint, until
    ``release`` is set; then runs the real prepare_world. ``started`` is set once holding."""

    def __init__(self) -> None:
        self.started = threading.Event()
        self.release = threading.Event()

    def __call__(self, world, config, *, checkpoint):
        self.started.set()
        while not self.release.wait(0.002):
            checkpoint()
        return prepare_world(world, config, checkpoint=checkpoint)


def make_planner(context, planner=None, prepare=None, **params) -> PlannerNode:
    """A PlannerNode with FAST settings updated by ``params``; ``planner`` replaces the core's
    Planner, ``prepare`` its prepare_world (None: the core's own)."""
    return PlannerNode(context=context, parameter_overrides=overrides(**params),
                       planner=planner or Planner, prepare=prepare or prepare_world)
