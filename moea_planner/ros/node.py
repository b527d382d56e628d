"""``planner_node``: the ROS 2 face of the planner, a managed (lifecycle) node.

Inputs (relative names, remappable), all in the ``frame_id`` parameter's frame:
``map`` (nav_msgs/OccupancyGrid, transient_local), ``obstacles`` (visualization_msgs/
MarkerArray), ``initialpose`` (PoseWithCovarianceStamped) and ``start`` (PoseStamped) set the
start, ``goal_pose`` (PoseStamped) sets the goal and, with ``plan_on_goal``, starts a plan
that preempts any earlier topic-started plan. With ``replan_on_change``, a change of map or
obstacles replans the last ``goal_pose`` goal, warm-started from its previous set.

Outputs after every successful plan: ``~/pareto_set`` (ParetoSet, transient_local),
``~/pareto_paths`` (each path as nav_msgs/Path, in order, one shared stamp), ``plan`` (the
selected path: the request's preference, else the ``selection`` parameter; transient_local)
and ``~/markers`` (MarkerArray, DELETEALL first), all lifecycle publishers (silent unless
active).

Requests: the action ``~/compute_pareto_set`` (moea_planner_interfaces/ComputeParetoSet:
feedback after generations, cancel, a new goal preempts the running one, as Nav2's planner
server) and the services ``~/plan`` (PlanParetoSet), ``~/get_plan`` (nav_msgs/GetPlan) and
``~/select`` (SelectPath: select another path of the last published set by a preference,
without replanning; republishes ``~/pareto_set``, ``plan`` and ``~/markers``).

Lifecycle (rclpy.lifecycle, ros2/demos lifecycle_py): ``configure`` declares and validates
the parameters, starts the worker and creates every topic, service and the action;
``activate`` starts serving; ``deactivate`` ends the running and queued plans and answers
every request with INACTIVE; ``cleanup`` drops the map and everything ``configure`` made.
With ``autostart`` (default) the constructor configures and activates the node.

Threads (STYLE.md §6). The :class:`~moea_planner.ros.worker.PlannerWorker` thread runs the
map preparation and the MOEA, one job at a time, and never touches rclpy. Topic goals,
services and action goals all become :class:`~moea_planner.ros.worker.PlanJob` objects on
its one queue. What it reports (progress, finished jobs, maps ready) comes back on one queue
and one guard condition, whose callback (default callback group) logs each outcome, sends
the action feedback and publishes the results through :meth:`PlannerNode._publish`, the one
place that publishes; ``~/select`` (default group too, so never at the same time) republishes
through it. A service or action callback (their own reentrant group, so a bad request is
answered at once even while others wait) blocks on its job until the worker finishes it, or
until the job's budget or a cancel request has passed (then it ends the job itself), so no
request can outlast its budget by more than a few milliseconds. ``~/select`` never waits, so
it is answered while a plan runs. Exceptions inside any callback are logged with their
traceback and never reach the executor; a request they interrupt is still answered
(UNKNOWN, or an empty path for ``~/get_plan``).
"""
from __future__ import annotations

import math
import queue
import signal
import sys
import threading
import time
import traceback
from dataclasses import dataclass

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from moea_planner_interfaces.action import ComputeParetoSet
from moea_planner_interfaces.msg import ParetoSet
from moea_planner_interfaces.srv import PlanParetoSet, SelectPath
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
import numpy as np
import rclpy
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.logging import LoggingSeverity
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from ..core import ConfigError, OBJECTIVE_NAMES, PlanResult, Planner, prepare_world
from .conversions import (ERROR_NAMES, InputError, MarkerObstacles, NodeInactive, PlanCancelled,
                          PlanTimeout, check_budget, check_preference, error_code, feedback_msg,
                          grid_from_msg, limit_paths, markers_msg, pareto_set_msg, pose_xy,
                          reselect, yaw_of)
from .params import SPECS, ParameterGate, declare
from .worker import (JobFinished, JobProgress, MapFailed, MapInputs, MapReady, PlanJob,
                     PlannerWorker, clock)

#: QoS of map_server's map and of this node's latched outputs.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: ~/pareto_paths publishes a whole set in a burst: keep all of it for reliable delivery.
PATHS_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
#: Service queue: requests wait here for an executor thread (none may be dropped).
SERVICE_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
#: Seconds that shutdown() waits for the worker and the request callbacks.
SHUTDOWN_TIMEOUT = 1.0
#: After a cancel request, seconds a request callback waits for the worker to stop the run
#: before it ends the job itself (the worker normally stops within one operator stage).
CANCEL_GRACE = 0.1
#: Executor threads of main(): every waiting request holds one (the default group's
#: subscriptions, parameter and lifecycle services need one more).
EXECUTOR_THREADS = 8
#: Seconds the action server keeps a finished goal's result for late result requests
#: (rclpy's default is 900: with sets of up to ~1 MB and frequent goals, too much memory).
RESULT_TIMEOUT = 30

Result = ComputeParetoSet.Result
#: The cancel reason of an action goal's cancel request.
CLIENT_CANCEL = "cancelled by its client"


def budget_grace(budget: float) -> float:
    """How long past its deadline a request callback waits for the worker's answer before
    it answers TIMEOUT itself: the overshoot a plan is allowed, max(20 ms, 10 %)."""
    return max(0.02, 0.1 * budget)


@dataclass
class StandingGoal:
    """The last goal_pose goal: replanned when the map changes (``replan_on_change``).

    Attributes:
        goal: (2,) metres. yaw: radians. previous: the last result found for it (the warm
        start: its paths and, from its objectives, their clearances), None before the first.
    """

    goal: np.ndarray
    yaw: float
    previous: PlanResult | None = None


class PlannerNode(LifecycleNode):
    """The planner node. See the module docstring for its interface.

    Args:
        node_name: default ``planner``.
        context, parameter_overrides, cli_args, namespace: as for ``rclpy.node.Node``.
        planner: builds a planning run (default: the core's ``Planner``; see
            :class:`~moea_planner.ros.worker.PlannerWorker`).
        prepare: prepares a map's World (default: the core's ``prepare_world``).

    Raises:
        ConfigError: with ``autostart``, a start-up parameter value is invalid (the message
            names it).
    """

    def __init__(self, node_name: str = "planner", *, planner=Planner, prepare=prepare_world,
                 **kwargs):
        super().__init__(node_name, **kwargs)
        self._planner, self._prepare = planner, prepare
        self.gate: ParameterGate | None = None
        self.worker: PlannerWorker | None = None
        self._active = False
        self._closing = False
        self._configure_error: Exception | None = None
        self._lock = threading.Lock()   # inputs, map key, start, standing goal, action goals
        self._inputs = MapInputs()
        self._map_key: tuple | None = None    # settings.map_key of the last set_map
        self._obstacles = MarkerObstacles()
        self._start: np.ndarray | None = None
        self._standing: StandingGoal | None = None
        self._goal_jobs: dict[bytes, PlanJob] = {}
        self._requests = _InFlight()
        # The last published ParetoSet (whole, as on ~/pareto_set): what ~/select selects
        # from. Read and written only in the default callback group.
        self._last_set: ParetoSet | None = None
        # What configure creates and cleanup destroys.
        self._events_guard = None
        self._outputs: tuple = ()
        self._inputs_subscriptions: tuple = ()
        self._request_services: tuple = ()
        self._action_server: ActionServer | None = None
        try:
            autostart = declare(self, SPECS["autostart"])
            if autostart:
                if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                    raise self._configure_error or RuntimeError("configure failed")
                self.trigger_activate()
        except Exception:
            self._teardown()
            super().destroy_node()
            raise

    # ------------------------------------------------------------------ lifecycle
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Declare and validate the parameters, start the worker, create the interfaces."""
        try:
            if self.gate is None:
                self.gate = ParameterGate(self, on_apply=self._on_parameters)
        except ConfigError as exc:
            self._configure_error = exc
            self.get_logger().error(f"configure failed: {exc}")
            return TransitionCallbackReturn.FAILURE
        try:
            self._configure()
        except Exception:
            self._log_exception("configure")
            self._teardown()
            return TransitionCallbackReturn.ERROR
        settings = self.gate.settings
        self.get_logger().info(f"configured: frame '{settings.frame_id}', waiting for 'map' or "
                               "'obstacles', a start and a goal")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = True
        self.get_logger().info("active: serving ~/compute_pareto_set, ~/plan, ~/get_plan, "
                               "~/select and goal_pose")
        return super().on_activate(state)      # enables the lifecycle publishers

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = False
        with self._lock:
            self._standing = None
        self.worker.cancel_all("stopped: the planner was deactivated", NodeInactive)
        self.get_logger().info("inactive: requests are answered INACTIVE")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self._teardown()
        except Exception:
            self._log_exception("cleanup")
            return TransitionCallbackReturn.ERROR
        self.get_logger().info("cleaned up: map dropped")
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.shutdown()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().error(f"a lifecycle transition failed (from '{state.label}'); "
                                "back to unconfigured")
        self._active = False
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def _configure(self) -> None:
        self._closing = False
        self.worker = PlannerWorker(self._wake, self._planner, self._prepare)
        guarded = self._guarded
        self._events_guard = self.create_guard_condition(guarded(self._on_worker_events))
        self._pub_set = self.create_lifecycle_publisher(ParetoSet, "~/pareto_set", LATCHED)
        self._pub_paths = self.create_lifecycle_publisher(Path, "~/pareto_paths", PATHS_QOS)
        self._pub_plan = self.create_lifecycle_publisher(Path, "plan", LATCHED)
        self._pub_markers = self.create_lifecycle_publisher(MarkerArray, "~/markers", LATCHED)
        self._outputs = (self._pub_set, self._pub_paths, self._pub_plan, self._pub_markers)
        self._inputs_subscriptions = (
            self.create_subscription(OccupancyGrid, "map", guarded(self._on_map), LATCHED),
            self.create_subscription(MarkerArray, "obstacles", guarded(self._on_obstacles), 10),
            self.create_subscription(PoseWithCovarianceStamped, "initialpose",
                                     guarded(self._on_initialpose), 10),
            self.create_subscription(PoseStamped, "start", guarded(self._on_start), 10),
            self.create_subscription(PoseStamped, "goal_pose", guarded(self._on_goal), 10),
        )
        # Requests block their executor thread until answered: a reentrant group of their
        # own keeps them from holding each other (or the default group) up.
        requests = ReentrantCallbackGroup()
        self._request_services = (
            self.create_service(PlanParetoSet, "~/plan",
                                self._request(self._on_plan, self._plan_failed),
                                qos_profile=SERVICE_QOS, callback_group=requests),
            self.create_service(GetPlan, "~/get_plan",
                                self._request(self._on_get_plan, self._get_plan_failed),
                                qos_profile=SERVICE_QOS, callback_group=requests),
            # ~/select never blocks and publishes: the default group, with the worker
            # events' callback (so the two never publish at the same time).
            self.create_service(SelectPath, "~/select",
                                self._request(self._on_select, self._select_failed),
                                qos_profile=SERVICE_QOS),
        )
        # Goal and cancel requests in arrival order (a mutually exclusive group; their
        # callbacks never block): the newer goal is the one that preempts. The execute
        # callbacks run as executor tasks outside any group.
        self._action_server = ActionServer(
            self, ComputeParetoSet, "~/compute_pareto_set",
            execute_callback=self._request(self._execute_goal, self._goal_failed),
            handle_accepted_callback=guarded(self._accept_goal, self._accept_failed),
            cancel_callback=guarded(self._on_cancel, lambda exc, *_: CancelResponse.REJECT),
            callback_group=MutuallyExclusiveCallbackGroup(),
            result_timeout=RESULT_TIMEOUT)
        self._set_map(self._inputs, self.gate.settings)

    def _teardown(self, timeout: float = SHUTDOWN_TIMEOUT) -> bool:
        """Stop the worker (every job ends CANCELLED), wait for the request callbacks, then
        destroy what configure made and drop the map. Returns True if all ended in time."""
        ended = self._stop_work(timeout)
        if self._action_server is not None:
            self._action_server.destroy()
            self._action_server = None
        for service in self._request_services:
            self.destroy_service(service)
        for subscription in self._inputs_subscriptions:
            self.destroy_subscription(subscription)
        for publisher in self._outputs:
            self.destroy_lifecycle_publisher(publisher)
        if self._events_guard is not None:
            self.destroy_guard_condition(self._events_guard)
        self._request_services = self._inputs_subscriptions = self._outputs = ()
        self._last_set = None
        self._events_guard = None
        with self._lock:
            self._inputs, self._obstacles = MapInputs(), MarkerObstacles()
            self._start, self._standing = None, None
        return ended

    def _stop_work(self, timeout: float) -> bool:
        """Stop the worker (every job ends CANCELLED), wait for the request callbacks and log
        the cancelled plans' outcomes; True if both ended within ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        stopped = self.worker.stop(timeout * 0.7) if self.worker is not None else True
        idle = self._requests.wait_idle(max(deadline - time.monotonic(), 0.0))
        self._drain_events(publish=False)
        return stopped and idle

    # ------------------------------------------------------------------ callbacks
    def _guarded(self, callback, failed=None):
        """``callback`` as the executor should run it: an exception is logged, never raised.

        An exception escaping a callback is re-raised by a later ``spin_once``, which ends
        main()'s spin loop: the node exits and waiting requests are never answered. A request
        callback passes ``failed(exc)``, which returns the answer to send instead.
        """
        def run(*args):
            try:
                return callback(*args)
            except Exception as exc:
                self._log_exception(f"callback {callback.__name__}")
                return None if failed is None else failed(exc, *args)
        return run

    def _request(self, callback, failed):
        """A request callback: guarded, and counted while it runs (shutdown waits for it)."""
        guarded = self._guarded(callback, failed)

        def run(*args):
            with self._requests:
                return guarded(*args)
        return run

    def _log_exception(self, what: str) -> None:
        """Log the exception being handled, with its traceback."""
        self.get_logger().error(f"{what} failed: {traceback.format_exc().rstrip()}")

    def _frame(self) -> str:
        return self.gate.settings.frame_id

    def _on_parameters(self, settings) -> None:
        """Accepted parameter changes: the World is rebuilt if they change its map settings
        (any other change would only interrupt a map preparation under way)."""
        if self.worker is None:
            return
        with self._lock:
            if settings.map_key == self._map_key:
                return
            inputs = self._inputs
        self._set_map(inputs, settings)

    def _set_map(self, inputs: MapInputs, settings) -> None:
        """Have the worker build and prepare the World of ``inputs`` with ``settings``."""
        with self._lock:
            self._map_key = settings.map_key
        self.worker.set_map(inputs, settings)

    # ------------------------------------------------------------------ inputs
    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            grid = grid_from_msg(msg, self._frame())
        except InputError as exc:
            self.get_logger().error(f"map rejected: {exc}")
            return
        self.get_logger().info(f"map: {grid.data.shape[1]} x {grid.data.shape[0]} cells of "
                               f"{grid.resolution:g} m at ({grid.origin[0]:g}, {grid.origin[1]:g})")
        with self._lock:
            if _same_grid(self._inputs.grid, grid):
                return            # re-sent unchanged (e.g. a reconnecting map_server)
            self._inputs = MapInputs(grid, self._inputs.grid_version + 1,
                                     self._inputs.polygons, self._inputs.markers_version)
        self._map_changed()

    def _on_obstacles(self, msg: MarkerArray) -> None:
        with self._lock:
            before = self._inputs.polygons
            problems = self._obstacles.apply(msg, self._frame())
            polygons = self._obstacles.polygons()
            changed = polygons != before     # shapely 2: == is exact coordinate equality
            if changed:
                self._inputs = MapInputs(self._inputs.grid, self._inputs.grid_version,
                                         polygons, self._inputs.markers_version + 1)
        for problem in problems:
            self.get_logger().warning(f"obstacle marker ignored: {problem}")
        self.get_logger().debug(f"obstacles: {len(polygons)} polygons from markers")
        if changed:
            self._map_changed()

    def _map_changed(self) -> None:
        """Prepare the new map in the worker; replan the standing goal on it."""
        settings = self.gate.settings
        with self._lock:
            inputs, standing, start = self._inputs, self._standing, self._start
        self._set_map(inputs, settings)
        if not (settings.replan_on_change and settings.plan_on_goal and self._active
                and standing is not None and start is not None):
            return
        job = PlanJob(start=start, goal=standing.goal, goal_yaw=standing.yaw, settings=settings,
                      origin="replan", lane="topic", initial_paths=standing.previous,
                      report_progress=self._debug())
        warm = (f"warm-started from {len(standing.previous.paths)} paths"
                if standing.previous is not None else "cold (no earlier set)")
        self.get_logger().info(f"plan {job.job_id} (replan): the map changed; replanning goal "
                               f"({standing.goal[0]:g}, {standing.goal[1]:g}) {warm}")
        self.worker.submit(job)

    def _set_start(self, pose_stamped: PoseStamped, topic: str) -> None:
        try:
            start = pose_xy(pose_stamped, self._frame(), topic)
        except InputError as exc:
            self.get_logger().error(f"start rejected: {exc}")
            return
        with self._lock:
            self._start = start
        self.get_logger().debug(f"start ({start[0]:g}, {start[1]:g}) from '{topic}'")

    def _on_initialpose(self, msg: PoseWithCovarianceStamped) -> None:
        self._set_start(PoseStamped(header=msg.header, pose=msg.pose.pose), "initialpose")

    def _on_start(self, msg: PoseStamped) -> None:
        self._set_start(msg, "start")

    def _on_goal(self, msg: PoseStamped) -> None:
        settings = self.gate.settings
        if not settings.plan_on_goal:
            return
        if not self._active:
            self.get_logger().warning("goal_pose ignored: the planner is not active")
            return
        job = self._request_job("topic", None, msg, lane="topic")
        if job.done.is_set():
            self.get_logger().error(f"goal not planned: {job.error}")
            return
        with self._lock:
            self._standing = StandingGoal(job.goal, job.goal_yaw)
        self.worker.submit(job)

    def _debug(self) -> bool:
        return self.get_logger().is_enabled_for(LoggingSeverity.DEBUG)

    # ------------------------------------------------------------------ requests
    def _request_job(self, origin: str, start: PoseStamped | None, goal: PoseStamped, *,
                     lane: str | None = None, max_paths: int = 0,
                     max_planning_time: float = 0.0, preference: str = "") -> PlanJob:
        """A job for a request; already finished with the error if it cannot be planned
        (shutting down, not active, wrong frame, non-finite value, bad budget or preference,
        no start known). ``start`` None: the latest start received; ``preference`` "": the
        ``selection`` parameter."""
        received = clock()
        settings = self.gate.settings
        try:
            if self._closing:
                raise PlanCancelled("the planner is shutting down")
            if not self._active:
                raise NodeInactive("the planner is not active (lifecycle state inactive or "
                                   "unconfigured): activate it to plan")
            frame = settings.frame_id
            goal_xy = pose_xy(goal, frame, "goal_pose" if origin == "topic" else "request goal")
            budget = check_budget(max_planning_time)
            chosen = check_preference(preference, settings.selection)
            with self._lock:
                latest = self._start
            if start is not None:
                start_xy = pose_xy(start, frame, "request start")
            elif latest is None:
                raise InputError("no start pose yet: publish one on 'start' or 'initialpose'"
                                 + ("" if origin == "topic" else " or set use_start"))
            else:
                start_xy = latest
        except (InputError, PlanCancelled, NodeInactive) as exc:
            job = PlanJob.rejected(origin, settings, exc)
            if origin != "topic":
                self._log_outcome(job)
            return job
        return PlanJob(start=start_xy, goal=goal_xy, goal_yaw=yaw_of(goal.pose.orientation),
                       settings=settings, origin=origin, lane=lane, max_planning_time=budget,
                       max_paths=max_paths, preference=chosen, received=received,
                       report_progress=self._debug(), feedback=origin == "action")

    def _run(self, job: PlanJob) -> PlanJob:
        """Queue a request's job and wait for its outcome (request callbacks only)."""
        if not job.done.is_set():
            self.worker.submit(job)
        return self._wait(job)

    def _wait(self, job: PlanJob) -> PlanJob:
        """Wait for a queued job's outcome (request callbacks only).

        Waits until the worker finishes it, or its deadline plus :func:`budget_grace` (then
        TIMEOUT), or :data:`CANCEL_GRACE` after a cancel request (then the cancel outcome).
        """
        late = job.deadline + budget_grace(job.budget)
        while not job.done.is_set():
            now = clock()
            limit = late
            if job.cancel_requested_at is not None:
                limit = min(limit, job.cancel_requested_at + CANCEL_GRACE)
            if now >= limit:
                error = (job.cancel_error(" (the run did not stop in time)")
                         if job.cancel_requested_at is not None and now < late else
                         PlanTimeout(f"the time budget of {job.budget:g} s ran out before the "
                                     f"planner could answer ({now - job.received:.3g} s after "
                                     "the request; the worker was busy with earlier work or "
                                     "a map)"))
                self.worker.finish(job, error=error)
                break
            job.wait(None if limit == math.inf else limit - now)
        return job

    def _answer(self, job: PlanJob) -> tuple[ParetoSet, int, str]:
        """(ParetoSet limited to max_paths, error code, message) of a finished job."""
        if job.error is not None:
            code, text = error_code(job.error)
            return ParetoSet(header=self._header()), code, text
        return limit_paths(self._message_of(job), job.max_paths), Result.NONE, ""

    def _message_of(self, job: PlanJob) -> ParetoSet:
        """The job's whole ParetoSet, its path selected by the job's preference, built once
        (for the answer and for the topics; never modified afterwards)."""
        return job.memo("pareto_set", lambda: pareto_set_msg(
            job.result, self._header(), goal_yaw=job.goal_yaw,
            preference=job.preference or job.settings.selection,
            alternatives=job.settings.alternatives))

    def _on_plan(self, request: PlanParetoSet.Request,
                 response: PlanParetoSet.Response) -> PlanParetoSet.Response:
        job = self._run(self._request_job(
            "service", request.start if request.use_start else None, request.goal,
            max_paths=request.max_paths, max_planning_time=request.max_planning_time,
            preference=request.preference))
        response.pareto_set, response.error_code, response.error_msg = self._answer(job)
        return response

    def _on_get_plan(self, request: GetPlan.Request, response: GetPlan.Response) -> GetPlan.Response:
        start = request.start if request.start.header.frame_id else None
        job = self._run(self._request_job("get_plan", start, request.goal))
        response.plan.header = self._header()
        if job.error is None:
            pareto = self._message_of(job)
            response.plan = pareto.paths[pareto.selected_index].path
        return response

    def _on_select(self, request: SelectPath.Request,
                   response: SelectPath.Response) -> SelectPath.Response:
        """Select a path of the last published set by a preference, without replanning;
        republish ~/pareto_set, plan and ~/markers with it (default group: never waits)."""
        Codes = SelectPath.Response
        last, problem = self._last_set, None
        if not self._active:
            problem = (Codes.INACTIVE, "inactive: the planner is not active (lifecycle state "
                                       "inactive or unconfigured): activate it to select")
        else:
            try:
                preference = check_preference(request.preference, self.gate.settings.selection)
            except InputError as exc:
                problem = (Codes.INVALID_REQUEST, f"invalid request: {exc}")
            else:
                if last is None:
                    problem = (Codes.NO_SET, "no set: no Pareto set has been published yet "
                                             "(since start-up or the last cleanup): plan first")
        if problem is not None:
            response.error_code, response.error_msg = problem
            self.get_logger().warning(f"select {request.preference!r} refused: {problem[1]}")
            return response
        pareto = reselect(last, preference)
        self._publish(pareto, self.gate.settings.marker_colour_by, paths=False)
        k = pareto.selected_index
        chosen = pareto.paths[k]
        response.index, response.path = k, chosen
        self.get_logger().info(
            f"select '{pareto.preference}': path {k} of {len(pareto.paths)} (length "
            f"{chosen.length:.4g} m, safety {chosen.safety:.4g} m, smoothness "
            f"{math.degrees(chosen.smoothness):.4g} deg, route {chosen.route}); republished "
            "~/pareto_set, plan and ~/markers")
        return response

    def _accept_goal(self, goal_handle) -> None:
        """An accepted goal, in arrival order: its job is queued here (preempting the older
        goal's), then the execute callback waits for it."""
        request = goal_handle.request
        try:
            job = self._request_job("action", request.start if request.use_start else None,
                                    request.goal, lane="action", max_paths=request.max_paths,
                                    max_planning_time=request.max_planning_time,
                                    preference=request.preference)
        except Exception as exc:      # still answered: UNKNOWN, with the exception's text
            self._log_exception("accepting a goal")
            job = PlanJob.rejected("action", self.gate.settings, exc)
        job.reply = goal_handle
        with self._lock:
            self._goal_jobs[bytes(goal_handle.goal_id.uuid)] = job
        if not job.done.is_set():
            self.worker.submit(job)
        goal_handle.execute()

    def _accept_failed(self, exc: Exception, goal_handle) -> None:
        """A goal whose acceptance failed still executes, to end with UNKNOWN."""
        with self._lock:
            known = bytes(goal_handle.goal_id.uuid) in self._goal_jobs
            if not known:
                self._goal_jobs[bytes(goal_handle.goal_id.uuid)] = PlanJob.rejected(
                    "action", self.gate.settings, exc)
        if goal_handle.status == GoalStatus.STATUS_ACCEPTED:
            goal_handle.execute()

    def _execute_goal(self, goal_handle) -> ComputeParetoSet.Result:
        """The action's execute callback: wait for the goal's job (feedback is sent from the
        worker's events), then the result: SUCCEEDED; CANCELED after a cancel request; else
        ABORTED with the error code."""
        key = bytes(goal_handle.goal_id.uuid)
        with self._lock:
            job = self._goal_jobs[key]
        try:
            self._wait(job)
        finally:
            with self._lock:
                self._goal_jobs.pop(key, None)
        result = Result()
        result.pareto_set, result.error_code, result.error_msg = self._answer(job)
        self._end_goal(goal_handle, result.error_code == Result.NONE,
                       cancelled=job.cancel_reason == CLIENT_CANCEL)
        return result

    def _end_goal(self, goal_handle, succeeded: bool, cancelled: bool = False) -> None:
        """SUCCEEDED; CANCELED after a client's cancel request; else ABORTED."""
        if succeeded:
            goal_handle.succeed()
            return
        if cancelled:
            # rclpy moves the goal to CANCELING right after the cancel callback returns; a
            # job cancelled there can end before that: wait for it (microseconds), bounded.
            pause = threading.Event()
            for _ in range(100):
                if goal_handle.is_cancel_requested:
                    break
                pause.wait(0.001)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            goal_handle.abort()

    def _on_cancel(self, goal_handle) -> CancelResponse:
        """Cancel requests are accepted; the goal's job stops (at once if still queued)."""
        with self._lock:
            job = self._goal_jobs.get(bytes(goal_handle.goal_id.uuid))
        if job is not None:
            self.worker.cancel(job, CLIENT_CANCEL)
        return CancelResponse.ACCEPT

    def _plan_failed(self, exc: Exception, *args) -> PlanParetoSet.Response:
        """The ~/plan response after an unexpected exception (UNKNOWN, with its text)."""
        response = PlanParetoSet.Response()
        response.pareto_set.header = self._header()
        response.error_code, response.error_msg = error_code(exc)
        return response

    def _select_failed(self, exc: Exception, *args) -> SelectPath.Response:
        """The ~/select response after an unexpected exception (UNKNOWN, with its text)."""
        response = SelectPath.Response()
        response.error_code = SelectPath.Response.UNKNOWN
        response.error_msg = error_code(exc)[1]
        return response

    def _get_plan_failed(self, exc: Exception, *args) -> GetPlan.Response:
        """The ~/get_plan response after an unexpected exception: an empty plan."""
        response = GetPlan.Response()
        response.plan.header = self._header()
        return response

    def _goal_failed(self, exc: Exception, goal_handle) -> ComputeParetoSet.Result:
        """The action result after an unexpected exception: ABORTED, UNKNOWN with its text."""
        result = Result()
        result.pareto_set.header = self._header()
        result.error_code, result.error_msg = error_code(exc)
        if goal_handle.is_active:
            self._end_goal(goal_handle, False)
        return result

    # ------------------------------------------------------------------ worker events
    def _wake(self) -> None:
        """Wake the executor to handle the worker's events (called from the worker)."""
        guard = self._events_guard
        if guard is None:
            return
        try:
            guard.trigger()
        except InvalidHandle:  # destroyed by cleanup while a plan was finishing
            pass

    def _header(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=self._frame())

    def _on_worker_events(self) -> None:
        """Guard-condition callback: everything the worker reported, in order."""
        self._drain_events(publish=True)

    def _drain_events(self, publish: bool) -> None:
        """Log, send feedback and publish for each event; one that fails (logged) holds up
        none of the rest. ``publish`` False: log only (shutdown)."""
        if self.worker is None:
            return
        for event in _drain(self.worker.events):
            try:
                if isinstance(event, JobProgress):
                    self._on_progress(event, publish)
                elif isinstance(event, JobFinished):
                    self._on_finished(event.job, publish)
                elif isinstance(event, MapReady):
                    self._log_map_ready(event)
                elif isinstance(event, MapFailed):
                    self.get_logger().error(f"map unusable, plans answer NO_MAP until the next "
                                            f"map: {event.error}")
            except Exception:
                self._log_exception(f"handling {type(event).__name__}")

    def _on_progress(self, event: JobProgress, publish: bool) -> None:
        """Debug-log a generation; send it as the action's feedback if the worker marked it
        due (the worker throttles feedback to ``feedback_period``)."""
        job, p = event.job, event.progress
        if self._debug():         # build the line only when it is logged
            self.get_logger().debug(
                f"plan {job.job_id}: generation {p.generation}, {p.repository_size} paths, "
                f"best length {p.best[0]:.4g}, safety {p.best[1]:.4g}, "
                f"smoothness {p.best[2]:.4g} deg, {p.elapsed_s:.3f} s")
        goal_handle = job.reply
        if (event.feedback and publish and goal_handle is not None and not job.done.is_set()
                and goal_handle.is_active):
            goal_handle.publish_feedback(feedback_msg(p, event.at - job.received))

    def _on_finished(self, job: PlanJob, publish: bool) -> None:
        self._log_outcome(job)
        if job.error is not None or not publish or self._closing:
            return
        if job.lane == "topic":
            with self._lock:
                standing = self._standing
                if standing is not None and np.array_equal(standing.goal, job.goal):
                    standing.previous = job.result
        self._publish(self._message_of(job), job.settings.marker_colour_by)

    def _log_map_ready(self, event: MapReady) -> None:
        parts = ", ".join(f"{name} {seconds:.3f} s" for name, seconds in event.seconds.items())
        waits = (f"; ready {event.total_s:.3f} s after it arrived, having yielded "
                 f"{event.interruptions} time(s) to requests with a budget"
                 if event.interruptions else "")
        self.get_logger().info(f"map ready: {len(event.world.obstacles)} obstacles, prepared in "
                               f"{sum(event.seconds.values()):.3f} s ({parts}){waits}")

    def _log_outcome(self, job: PlanJob) -> None:
        """The one log line of a plan."""
        log = self.get_logger()
        if job.error is not None:
            code, text = error_code(job.error)
            line = f"plan {job.job_id} ({job.origin}) {ERROR_NAMES[code]}: {text}"
            # One severity per call site: rclpy raises ValueError ("Logger severity cannot be
            # changed between calls") when a call site logs with another severity than before.
            if isinstance(job.error, (PlanCancelled, NodeInactive)):
                log.info(line)
            else:
                log.warning(line)
            return
        r = job.result
        best = {name: float(r.objectives[:, k].min()) for k, name in enumerate(OBJECTIVE_NAMES)}
        log.info(f"plan {job.job_id} ({job.origin}): {len(r)} paths in {r.elapsed_s:.3f} s, "
                 f"{r.generations} generations (stop: {r.stop_reason}); best length "
                 f"{best['length']:.4g} m, safety {best['safety']:.4g} m, smoothness "
                 f"{best['smoothness']:.4g} deg")

    def _publish(self, pareto: ParetoSet, colour_by: str, paths: bool = True) -> None:
        """Publish a whole set on the output topics and keep it for ~/select: the node's only
        publishing (default group). ``colour_by``: the markers' objective. ``paths`` False
        (a re-selection of the same paths): not on ~/pareto_paths again."""
        markers = markers_msg(pareto, colour_by, self._line_width())
        self._pub_set.publish(pareto)
        if paths:
            for item in pareto.paths:
                self._pub_paths.publish(item.path)
        self._pub_plan.publish(pareto.paths[pareto.selected_index].path)
        self._pub_markers.publish(markers)
        self._last_set = pareto

    def _line_width(self) -> float:
        """Marker line width: 0.4 % of the workspace diagonal, metres."""
        grid, workspace = self._inputs.grid, self.gate.settings.workspace
        if grid is not None:
            diagonal = grid.resolution * math.hypot(*grid.data.shape)
        elif workspace is not None:
            diagonal = math.hypot(workspace[2] - workspace[0], workspace[3] - workspace[1])
        else:
            diagonal = 10.0
        return 0.004 * diagonal

    # ------------------------------------------------------------------ shutdown
    def shutdown(self, timeout: float = SHUTDOWN_TIMEOUT) -> bool:
        """Cancel every plan, answer waiting requests (CANCELLED) and stop the worker.

        The request callbacks run on the executor's threads, which must stay alive (the
        executor need not spin). Returns True if the worker ended and every request callback
        returned within ``timeout`` seconds. Idempotent; :meth:`destroy_node` calls it.
        """
        if self._closing:
            return self.worker is None or not self.worker.is_alive()
        self._closing = True
        self._active = False
        return self._stop_work(timeout)

    def destroy_node(self) -> None:
        self.shutdown()
        self._teardown(timeout=0.0)
        super().destroy_node()


class _InFlight:
    """Counts the request callbacks running; ``with`` it around one."""

    def __init__(self) -> None:
        self._count = 0
        self._cv = threading.Condition()

    def __enter__(self):
        with self._cv:
            self._count += 1

    def __exit__(self, *exc):
        with self._cv:
            self._count -= 1
            self._cv.notify_all()

    def wait_idle(self, timeout: float) -> bool:
        with self._cv:
            return self._cv.wait_for(lambda: self._count == 0, timeout)


def quiesce_executor(executor: MultiThreadedExecutor, nodes, num_threads: int,
                     timeout: float = SHUTDOWN_TIMEOUT) -> bool:
    """Take ``nodes`` off a MultiThreadedExecutor that another thread keeps spinning, and
    return once every callback dispatched before has returned; then stop spinning, call
    ``executor.shutdown()`` and destroy the nodes.

    rclpy 7.1.6's ``MultiThreadedExecutor.shutdown()`` neither waits for the callbacks still
    running or queued in its thread pool (rclpy#893, fixed by rclpy#1670 in later Jazzy
    releases) nor may it be called before they are done: a callback starting afterwards
    raises InvalidHandle on the executor's destroyed guard condition. Public API only: once
    the nodes are removed nothing new of theirs is dispatched, and ``num_threads`` tasks
    that wait for each other can only all run when no earlier callback occupies a thread.
    Returns False if that did not happen within ``timeout`` seconds.
    """
    for node in nodes:
        executor.remove_node(node)
    barrier = threading.Barrier(num_threads + 1, timeout=timeout)

    def meet() -> None:
        try:
            barrier.wait()
        except threading.BrokenBarrierError:
            pass

    for _ in range(num_threads):
        executor.create_task(meet)
    try:
        barrier.wait()
    except threading.BrokenBarrierError:
        return False
    return True


def _same_grid(a, b) -> bool:
    return (a is not None and a.resolution == b.resolution and a.origin == b.origin
            and a.yaw == b.yaw and a.data.shape == b.data.shape
            and np.array_equal(a.data, b.data))


def _drain(q: queue.SimpleQueue):
    """Yield the items of a queue until it is empty (other threads may be filling it)."""
    while True:
        try:
            yield q.get_nowait()
        except queue.Empty:
            return


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run moea_planner planner_node``; returns the exit status.

    SIGINT/SIGTERM stop the spin loop (rclpy's own handlers are not installed, so the
    context stays valid until pending requests have been answered with CANCELLED).
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    node = None
    executor = MultiThreadedExecutor(num_threads=EXECUTOR_THREADS)
    try:
        try:
            node = PlannerNode()
        except ConfigError as exc:
            rclpy.logging.get_logger("planner").fatal(f"cannot start: {exc}")
            return 1
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        # Keep spinning while shutdown() answers the waiting requests (CANCELLED), so that
        # the executor sends those answers and takes new requests meanwhile, and until every
        # callback has returned.
        closer = threading.Thread(name="planner_shutdown", target=lambda: (
            node.shutdown(), quiesce_executor(executor, [node], EXECUTOR_THREADS)))
        closer.start()
        while closer.is_alive() and rclpy.ok():
            executor.spin_once(timeout_sec=0.02)
        closer.join()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
