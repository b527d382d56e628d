"""``planner_node``: the ROS 2 face of the planner (topics, services, parameters).

Inputs (relative names, remappable), all in the ``frame_id`` parameter's frame:
``map`` (nav_msgs/OccupancyGrid, transient_local), ``obstacles`` (visualization_msgs/
MarkerArray), ``initialpose`` (PoseWithCovarianceStamped) and ``start`` (PoseStamped) set the
start, ``goal_pose`` (PoseStamped) sets the goal and, with ``plan_on_goal``, starts a plan
that preempts any earlier topic-started plan.

Outputs after every successful plan: ``~/pareto_set`` (ParetoSet, transient_local),
``~/pareto_paths`` (each path as nav_msgs/Path, in order, one shared stamp), ``plan`` (best
compromise, transient_local) and ``~/markers`` (MarkerArray, DELETEALL first).

Services: ``~/plan`` (moea_planner_interfaces/PlanParetoSet) and ``~/get_plan``
(nav_msgs/GetPlan, best-compromise path only). Both live in their own mutually exclusive
callback group, so one request at a time blocks one executor thread while the default group
(subscriptions, parameter services, the result guard condition) stays free; further
requests wait in the service queue and each gets a response, CANCELLED at shutdown. An
exception inside any callback is logged with its traceback and never reaches the executor
(where it would end the spin loop); a request it interrupts is answered UNKNOWN (``~/plan``)
or with an empty path (``~/get_plan``).

The MOEA runs in :class:`~moea_planner.ros.worker.PlannerWorker`; results come back through
its queue and a guard condition (STYLE.md §6).
"""
from __future__ import annotations

import math
import queue
import signal
import sys
import threading
import time
import traceback

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from moea_planner_interfaces.msg import ParetoSet
from moea_planner_interfaces.srv import PlanParetoSet
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
import numpy as np
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.logging import LoggingSeverity
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from ..core import ConfigError, OBJECTIVE_NAMES, plan
from .conversions import (ERROR_NAMES, InputError, MarkerObstacles, PlanCancelled, error_code,
                          grid_from_msg, limit_paths, markers_msg, pareto_set_msg, pose_xy,
                          yaw_of)
from .params import ParameterGate
from .worker import MapInputs, PlanJob, PlannerWorker

#: QoS of map_server's map and of this node's latched outputs.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: ~/pareto_paths publishes a whole set in a burst: keep all of it for reliable delivery.
PATHS_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
#: Service queue: requests wait here while one is planned (none may be dropped).
SERVICE_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
#: Seconds that destroy_node() waits for the worker and in-flight service callbacks.
SHUTDOWN_TIMEOUT = 1.0


class PlannerNode(Node):
    """The planner node. See the module docstring for its interface.

    Args:
        node_name: default ``planner``.
        context, parameter_overrides, cli_args, namespace: as for ``rclpy.node.Node``.
        planner: the planning function (default ``moea_planner.core.plan``).

    Raises:
        ConfigError: a start-up parameter value is invalid (the message names it).
    """

    def __init__(self, node_name: str = "planner", *, planner=plan, **kwargs):
        super().__init__(node_name, **kwargs)
        try:
            self.gate = ParameterGate(self)
        except ConfigError:
            super().destroy_node()
            raise
        self._lock = threading.Lock()
        self._inputs = MapInputs()
        self._obstacles = MarkerObstacles()
        self._start: np.ndarray | None = None
        self._closing = False
        self._services_idle = threading.Event()

        self._to_publish: queue.SimpleQueue = queue.SimpleQueue()     # response not sent yet
        self._ready_to_publish: queue.SimpleQueue = queue.SimpleQueue()
        self._publish_lock = threading.Lock()
        self._results_guard = self.create_guard_condition(self._guarded(self._on_results))
        self.worker = PlannerWorker(self._wake, planner)

        self._pub_set = self.create_publisher(ParetoSet, "~/pareto_set", LATCHED)
        self._pub_paths = self.create_publisher(Path, "~/pareto_paths", PATHS_QOS)
        self._pub_plan = self.create_publisher(Path, "plan", LATCHED)
        self._pub_markers = self.create_publisher(MarkerArray, "~/markers", LATCHED)

        guarded = self._guarded
        self.create_subscription(OccupancyGrid, "map", guarded(self._on_map), LATCHED)
        self.create_subscription(MarkerArray, "obstacles", guarded(self._on_obstacles), 10)
        self.create_subscription(PoseWithCovarianceStamped, "initialpose",
                                 guarded(self._on_initialpose), 10)
        self.create_subscription(PoseStamped, "start", guarded(self._on_start), 10)
        self.create_subscription(PoseStamped, "goal_pose", guarded(self._on_goal), 10)

        services = MutuallyExclusiveCallbackGroup()
        # In the services' group, this guard runs only after the service callback that
        # triggered it has returned *and its response has been sent*; it hands the result to
        # the default group for publishing, so the topics of a service plan neither hold up
        # its response nor the next request.
        self._publish_guard = self.create_guard_condition(guarded(self._on_publish),
                                                          callback_group=services)
        # Likewise, shutdown() knows every answered request has been sent once this has run.
        self._services_barrier = self.create_guard_condition(self._services_idle.set,
                                                             callback_group=services)
        self.create_service(PlanParetoSet, "~/plan", guarded(self._on_plan, self._plan_failed),
                            qos_profile=SERVICE_QOS, callback_group=services)
        self.create_service(GetPlan, "~/get_plan",
                            guarded(self._on_get_plan, self._get_plan_failed),
                            qos_profile=SERVICE_QOS, callback_group=services)
        self.get_logger().info(f"ready: frame '{self.gate.settings.frame_id}', waiting for "
                               "'map' or 'obstacles', a start and a goal")

    def _guarded(self, callback, failed=None):
        """``callback`` as the executor should run it: an exception is logged, never raised.

        An exception escaping a callback is re-raised by a later ``spin_once``, which ends
        main()'s spin loop: the node exits and the requests waiting in the service queue are
        never answered. A service callback passes ``failed(exc)``, which returns the response
        to send instead.
        """
        def run(*args):
            try:
                return callback(*args)
            except Exception as exc:
                self._log_exception(f"callback {callback.__name__}")
                return None if failed is None else failed(exc)
        return run

    def _log_exception(self, what: str) -> None:
        """Log the exception being handled, with its traceback."""
        self.get_logger().error(f"{what} failed: {traceback.format_exc().rstrip()}")

    # ------------------------------------------------------------------ inputs
    def _frame(self) -> str:
        return self.gate.settings.frame_id

    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            grid = grid_from_msg(msg, self._frame())
        except InputError as exc:
            self.get_logger().error(f"map rejected: {exc}")
            return
        with self._lock:
            self._inputs = MapInputs(grid, self._inputs.grid_version + 1,
                                     self._inputs.polygons, self._inputs.markers_version)
        self.get_logger().info(f"map: {grid.data.shape[1]} x {grid.data.shape[0]} cells of "
                               f"{grid.resolution:g} m at ({grid.origin[0]:g}, {grid.origin[1]:g})")

    def _on_obstacles(self, msg: MarkerArray) -> None:
        with self._lock:
            problems = self._obstacles.apply(msg, self._frame())
            polygons = self._obstacles.polygons()
            self._inputs = MapInputs(self._inputs.grid, self._inputs.grid_version,
                                     polygons, self._obstacles.version)
        for problem in problems:
            self.get_logger().warning(f"obstacle marker ignored: {problem}")
        self.get_logger().debug(f"obstacles: {len(polygons)} polygons from markers")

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
        try:
            job = self._make_job(None, msg, "topic", preemptible=True)
        except InputError as exc:
            self.get_logger().error(f"goal not planned: {exc}")
            return
        if job is not None:
            self.worker.submit(job)

    def _make_job(self, start: PoseStamped | None, goal: PoseStamped, origin: str, *,
                  preemptible: bool = False, max_paths: int = 0,
                  max_planning_time: float = 0.0) -> PlanJob | None:
        """A job from a goal and an optional start (None: the latest start received).

        Returns None for a goal topic with ``plan_on_goal`` off. Raises InputError for a
        wrong frame, a non-finite value or a missing start.
        """
        settings = self.gate.settings
        frame = settings.frame_id
        what = "goal_pose" if origin == "topic" else "request goal"
        goal_xy = pose_xy(goal, frame, what)
        if origin == "topic" and not settings.plan_on_goal:
            return None
        if not (math.isfinite(max_planning_time) and max_planning_time >= 0):
            raise InputError(f"max_planning_time must be a finite number of seconds >= 0, "
                             f"got {max_planning_time}")
        with self._lock:
            latest, inputs = self._start, self._inputs
        if start is not None:
            start_xy = pose_xy(start, frame, "request start")
        elif latest is None:
            raise InputError("no start pose yet: publish one on 'start' or 'initialpose'"
                             + (" or set use_start" if origin == "service" else ""))
        else:
            start_xy = latest
        return PlanJob(start=start_xy, goal=goal_xy, goal_yaw=yaw_of(goal.pose.orientation),
                       inputs=inputs, settings=settings, origin=origin,
                       max_planning_time=max_planning_time, max_paths=max_paths,
                       preemptible=preemptible,
                       report_progress=self.get_logger().is_enabled_for(LoggingSeverity.DEBUG))

    # ------------------------------------------------------------------ services
    def _run_job(self, start, goal, origin, **kwargs) -> PlanJob:
        """Queue a job for a service request and wait for it (errors become job.error)."""
        try:
            job = self._make_job(start, goal, origin, **kwargs)
        except InputError as exc:
            job = PlanJob.rejected(origin, self.gate.settings, exc)
        else:
            if self._closing:
                job.finish(error=PlanCancelled("the planner is shutting down"))
        if job.done.is_set():
            self._log_outcome(job)
            return job
        self.worker.submit(job)
        job.done.wait()
        return job

    def _on_plan(self, request: PlanParetoSet.Request,
                 response: PlanParetoSet.Response) -> PlanParetoSet.Response:
        job = self._run_job(request.start if request.use_start else None, request.goal,
                            "service", max_paths=request.max_paths,
                            max_planning_time=request.max_planning_time)
        response.pareto_set.header = self._header()
        if job.error is not None:
            response.error_code, response.error_msg = error_code(job.error)
        else:
            pareto = self._publish_later(job)
            response.pareto_set = limit_paths(pareto, job.max_paths)
            response.error_code = PlanParetoSet.Response.NONE
        return response

    def _on_get_plan(self, request: GetPlan.Request, response: GetPlan.Response) -> GetPlan.Response:
        start = request.start if request.start.header.frame_id else None
        job = self._run_job(start, request.goal, "get_plan")
        response.plan.header = self._header()
        if job.error is None:
            pareto = self._publish_later(job)
            response.plan = pareto.paths[pareto.best_index].path
        return response

    def _plan_failed(self, exc: Exception) -> PlanParetoSet.Response:
        """The ~/plan response after an unexpected exception (UNKNOWN, with its text)."""
        response = PlanParetoSet.Response()
        response.pareto_set.header = self._header()
        response.error_code, response.error_msg = error_code(exc)
        return response

    def _get_plan_failed(self, exc: Exception) -> GetPlan.Response:
        """The ~/get_plan response after an unexpected exception: an empty plan."""
        response = GetPlan.Response()
        response.plan.header = self._header()
        return response

    def _publish_later(self, job: PlanJob) -> ParetoSet:
        """Build the ParetoSet of a finished service job once, for the response and for the
        topics, which ``_on_publish`` sends after the response."""
        pareto = pareto_set_msg(job.result, self._header(), goal_yaw=job.goal_yaw)
        self._to_publish.put((job, pareto))
        try:
            self._publish_guard.trigger()
        except InvalidHandle:
            pass
        return pareto

    def _on_publish(self) -> None:
        for item in _drain(self._to_publish):
            self._ready_to_publish.put(item)
        self._wake()

    # ------------------------------------------------------------------ results (executor)
    def _wake(self) -> None:
        """Wake the executor to drain the result queues (called from any thread)."""
        if self._closing:
            return
        try:
            self._results_guard.trigger()
        except InvalidHandle:  # the node was destroyed while a plan was finishing
            pass

    def _header(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=self._frame())

    def _on_results(self) -> None:
        """Guard-condition callback: log progress and outcomes, publish results.

        Each item is handled on its own, so one that fails (logged) holds up none of the rest.
        """
        for item in _drain(self.worker.finished):
            try:
                self._on_finished(item)
            except Exception:
                job = item[0] if isinstance(item, tuple) else item
                self._log_exception(f"handling the outcome of plan {job.job_id}")
        for job, pareto in _drain(self._ready_to_publish):
            try:
                if not self._closing:
                    self._publish(job, pareto)
            except Exception:
                self._log_exception(f"publishing plan {job.job_id}")

    def _on_finished(self, item) -> None:
        """Log a progress report or a finished job; publish a topic job's result."""
        if isinstance(item, tuple):
            job, p = item
            self.get_logger().debug(
                f"plan {job.job_id}: generation {p.generation}, {p.repository_size} paths, "
                f"best length {p.best[0]:.4g}, safety {p.best[1]:.4g}, "
                f"smoothness {p.best[2]:.4g} deg, {p.elapsed_s:.3f} s")
            return
        self._log_outcome(item)
        if item.error is None and item.origin == "topic" and not self._closing:
            self._publish(item, pareto_set_msg(item.result, self._header(),
                                               goal_yaw=item.goal_yaw))

    def _log_outcome(self, job: PlanJob) -> None:
        """The one log line of a plan."""
        log = self.get_logger()
        if job.error is not None:
            code, text = error_code(job.error)
            line = f"plan {job.job_id} ({job.origin}) {ERROR_NAMES[code]}: {text}"
            # One severity per call site: rclpy raises ValueError ("Logger severity cannot be
            # changed between calls") when a call site logs with another severity than before.
            if isinstance(job.error, PlanCancelled):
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

    def _publish(self, job: PlanJob, pareto: ParetoSet) -> None:
        """Publish one result on every output topic (one set at a time, never interleaved)."""
        markers = markers_msg(pareto, job.settings.marker_colour_by, _line_width(job))
        with self._publish_lock:
            self._pub_set.publish(pareto)
            for item in pareto.paths:
                self._pub_paths.publish(item.path)
            self._pub_plan.publish(pareto.paths[pareto.best_index].path)
            self._pub_markers.publish(markers)

    # ------------------------------------------------------------------ shutdown
    def shutdown(self, timeout: float = SHUTDOWN_TIMEOUT) -> bool:
        """Cancel every plan, answer waiting requests (CANCELLED) and stop the worker.

        The executor must keep spinning meanwhile: the last step waits until the services'
        callback group has run a barrier callback, i.e. the responses have been sent.
        Returns True if the worker ended and the services went idle within ``timeout``
        seconds. Idempotent; :meth:`destroy_node` calls it.
        """
        if self._closing:
            return not self.worker.is_alive()
        deadline = time.monotonic() + timeout
        self._closing = True
        stopped = self.worker.stop(timeout * 0.7)
        self._services_idle.clear()
        try:
            self._services_barrier.trigger()
        except InvalidHandle:
            pass
        idle = self._services_idle.wait(max(deadline - time.monotonic(), 0.0))
        for job in _drain(self.worker.finished):   # log the cancelled plans' outcomes
            if not isinstance(job, tuple):
                self._log_outcome(job)
        return stopped and idle

    def destroy_node(self) -> None:
        self.shutdown()
        super().destroy_node()


def stop_executor(executor: MultiThreadedExecutor) -> None:
    """Shut an executor down once nothing spins it any more (the spin loop has ended).

    rclpy 7.1.6's ``MultiThreadedExecutor.shutdown()`` neither waits for callbacks still
    running in its thread pool nor stops the pool (rclpy#893; fixed by rclpy#1670 in later
    Jazzy releases): a callback finishing after the executor's guard condition is destroyed
    raises InvalidHandle. Wait for the pool first, as the fix does.
    """
    pool = getattr(executor, "_executor", None)
    if pool is not None:
        pool.shutdown(wait=True)
    executor.shutdown()


def _drain(q: queue.SimpleQueue):
    """Yield the items of a queue until it is empty (other threads may be filling it)."""
    while True:
        try:
            yield q.get_nowait()
        except queue.Empty:
            return


def _line_width(job: PlanJob) -> float:
    """Marker line width: 0.4 % of the workspace diagonal, metres."""
    grid = job.inputs.grid
    if grid is not None:
        diagonal = grid.resolution * math.hypot(*grid.data.shape)
    elif job.settings.workspace is not None:
        xmin, ymin, xmax, ymax = job.settings.workspace
        diagonal = math.hypot(xmax - xmin, ymax - ymin)
    else:
        diagonal = 10.0
    return 0.004 * diagonal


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
    executor = MultiThreadedExecutor(num_threads=4)
    try:
        try:
            node = PlannerNode()
        except ConfigError as exc:
            rclpy.logging.get_logger("planner").fatal(f"cannot start: {exc}")
            return 1
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        # shutdown() needs the executor: it waits until the CANCELLED answers are sent.
        closer = threading.Thread(target=node.shutdown, name="planner_shutdown")
        closer.start()
        while closer.is_alive() and rclpy.ok():
            executor.spin_once(timeout_sec=0.02)
        closer.join()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        stop_executor(executor)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
