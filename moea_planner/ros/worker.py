"""The MOEA worker thread: runs ``plan()`` off the executor and never touches rclpy.

The node queues :class:`PlanJob` objects (start, goal, a snapshot of the map inputs and of
the settings). One daemon thread runs them in order; ``plan()``'s ``should_cancel`` hook
polls the job's cancel flag before every generation and operator stage, so cancelling stops
a run within one operator stage. A job queued with ``preemptible=True`` (a plan started by a
goal topic) cancels the running and the waiting preemptible jobs; service jobs are never
preempted, only cancelled by :meth:`PlannerWorker.stop`.

Every finished job (result, error or cancellation) is put on ``finished`` and ``notify()`` is
called — the node passes a guard condition's ``trigger`` (rcl allows triggering from any
thread; STYLE.md §6), and its callback, on the executor, publishes and logs. A job's
``done`` event wakes a waiting service callback. Progress reports (if the job asks for them)
take the same way.

Worlds are cached per input snapshot (grid + marker versions and the map parameters), so
only the first plan after a map change pays for the OccupancyGrid -> polygons conversion.
"""
from __future__ import annotations

import itertools
import queue
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import box

from ..core import PlanResult, Progress, World, plan
from ..core.occupancy import grid_world
from ..core.result import STOP_CANCELLED
from .conversions import GridData, NoMapError, PlanCancelled, PlanTimeout
from .params import NodeSettings

_job_ids = itertools.count(1)
_finish_lock = threading.Lock()


@dataclass(frozen=True)
class MapInputs:
    """What the World is built from, frozen when a job is queued.

    Attributes:
        grid: the latest OccupancyGrid, or None. grid_version: bumps on every new grid.
        polygons: obstacle polygons from the obstacles topic. markers_version: bumps on change.
    """

    grid: GridData | None = None
    grid_version: int = 0
    polygons: tuple = ()
    markers_version: int = 0


@dataclass(eq=False)
class PlanJob:
    """One planning request and, once ``done`` is set, its outcome.

    Attributes:
        start, goal: (2,) float64, metres. goal_yaw: radians, for the last pose of each path.
        inputs: map snapshot. settings: parameter snapshot (applies to this plan only).
        max_planning_time: seconds, overrides the parameter if > 0.
        max_paths: paths to return to a ``~/plan`` client (0 = all); the worker ignores it.
        origin: "topic", "service" or "get_plan" (for logs). preemptible: topic-started.
        report_progress: post a Progress after every generation (debug logging).
        result / error: exactly one is set when ``done`` is set.
    """

    start: np.ndarray
    goal: np.ndarray
    goal_yaw: float
    inputs: MapInputs
    settings: NodeSettings
    origin: str
    max_planning_time: float = 0.0
    max_paths: int = 0
    preemptible: bool = False
    report_progress: bool = False
    job_id: int = field(default_factory=lambda: next(_job_ids))
    cancel: threading.Event = field(default_factory=threading.Event)
    done: threading.Event = field(default_factory=threading.Event)
    result: PlanResult | None = None
    error: BaseException | None = None
    cancel_reason: str = "cancelled (the planner is shutting down)"

    @classmethod
    def rejected(cls, origin: str, settings: NodeSettings, error: BaseException) -> "PlanJob":
        """A job that failed before it could be queued (bad request); already done."""
        job = cls(np.zeros(2), np.zeros(2), 0.0, MapInputs(), settings, origin)
        job.finish(error=error)
        return job

    def finish(self, result: PlanResult | None = None,
               error: BaseException | None = None) -> bool:
        """Record the outcome and set ``done``; False (and no change) if already done."""
        with _finish_lock:
            if self.done.is_set():
                return False
            self.result, self.error = result, error
            self.done.set()
            return True


def build_world(inputs: MapInputs, settings: NodeSettings) -> World:
    """The World for a map snapshot: grid obstacles and marker polygons combined.

    Bounds come from the grid's extent, or from the ``workspace`` parameter when no grid has
    arrived. Raises NoMapError if neither exists, InvalidMapError for an unusable map.
    """
    radius = settings.robot_radius
    if inputs.grid is not None:
        g = inputs.grid
        world = grid_world(g.data, g.resolution, g.origin, yaw=g.yaw,
                           occupied_threshold=settings.occupied_threshold,
                           unknown_is_obstacle=settings.unknown_is_obstacle,
                           robot_radius=0.0 if inputs.polygons else radius)
        if not inputs.polygons:
            return world
        return World(world.original_border, list(world.original_obstacles) + list(inputs.polygons),
                     robot_radius=radius)
    if settings.workspace is None:
        raise NoMapError("no OccupancyGrid received on 'map' yet and the 'workspace' parameter "
                         "is unset, so the workspace bounds are unknown")
    return World(box(*settings.workspace), inputs.polygons, robot_radius=radius)


class PlannerWorker:
    """One thread running queued PlanJobs in order (see the module docstring).

    Args:
        notify: called (from the worker thread) after each item put on ``finished``.
        planner: the planning function, ``moea_planner.core.plan`` by default.
    """

    def __init__(self, notify: Callable[[], None], planner: Callable[..., PlanResult] = plan):
        self.finished: queue.SimpleQueue = queue.SimpleQueue()
        self._notify = notify
        self._planner = planner
        self._cv = threading.Condition()
        self._pending: deque[PlanJob] = deque()
        self._current: PlanJob | None = None
        self._stopping = False
        self._world_key = None
        self._world: World | None = None
        self._thread = threading.Thread(target=self._run, name="moea_planner_worker", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ node side
    def submit(self, job: PlanJob) -> None:
        """Queue a job; a preemptible job cancels the running and waiting preemptible ones.

        After :meth:`stop`, the job finishes at once as cancelled.
        """
        preempted = []
        with self._cv:
            if self._stopping:
                preempted.append(job)
            else:
                if job.preemptible:
                    preempted = [j for j in self._pending if j.preemptible]
                    for j in preempted:
                        self._pending.remove(j)
                    if self._current is not None and self._current.preemptible:
                        self._current.cancel_reason = f"preempted by plan {job.job_id}"
                        self._current.cancel.set()
                self._pending.append(job)
                self._cv.notify_all()
        for j in preempted:
            self._report(j, error=PlanCancelled(f"plan {j.job_id} was preempted by plan "
                                                f"{job.job_id} before it started"
                                                if j is not job else "the planner is shutting down"))

    def wait_busy(self, timeout: float) -> bool:
        """Block until a job is running (or ``timeout`` seconds pass); True if one is."""
        with self._cv:
            return self._cv.wait_for(lambda: self._current is not None, timeout)

    def stop(self, timeout: float = 1.0) -> bool:
        """Cancel the running job and every waiting one, then join the thread.

        Every cancelled job finishes with PlanCancelled (its ``done`` set), the running one
        too if the thread is still inside a step that polls no cancel flag (e.g. a huge map
        conversion) when ``timeout`` seconds have passed; such a thread, which never touches
        rclpy, is left to exit on its own. Returns True if the thread ended in time.
        """
        with self._cv:
            self._stopping = True
            waiting = list(self._pending)
            self._pending.clear()
            if self._current is not None:
                self._current.cancel.set()
            self._cv.notify_all()
        for job in waiting:
            self._report(job, error=PlanCancelled("the planner is shutting down"))
        self._thread.join(timeout)
        with self._cv:
            stuck = self._current
        if stuck is not None:  # inside a step that polls no cancel flag: answer it anyway
            self._report(stuck, error=PlanCancelled("the planner is shutting down"))
        return not self._thread.is_alive()

    def is_alive(self) -> bool:
        """Whether the worker thread is still running."""
        return self._thread.is_alive()

    # ------------------------------------------------------------------ worker thread
    def _report(self, job: PlanJob, result: PlanResult | None = None,
                error: BaseException | None = None) -> None:
        if job.finish(result, error):
            self.finished.put(job)
            self._notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._pending or self._stopping)
                if self._stopping:
                    return
                job = self._current = self._pending.popleft()
                self._cv.notify_all()
            try:
                result, error = self._execute(job), None
            except Exception as exc:  # every job gets an outcome; error_code() classifies it
                result, error = None, exc
            with self._cv:
                self._current = None
            self._report(job, result, error)

    def _execute(self, job: PlanJob) -> PlanResult:
        settings = job.settings
        key = (job.inputs.grid_version, job.inputs.markers_version, settings.workspace,
               settings.robot_radius, settings.occupied_threshold, settings.unknown_is_obstacle)
        if key != self._world_key:
            self._world_key, self._world = None, None
            self._world = build_world(job.inputs, settings)
            self._world_key = key
        config = settings.config
        if job.max_planning_time > 0:
            config = config.replace(max_planning_time=job.max_planning_time)

        def progress(p: Progress) -> None:
            self.finished.put((job, p))
            self._notify()

        result = self._planner(self._world, job.start, job.goal, config, rng=settings.rng_seed,
                               progress=progress if job.report_progress else None,
                               should_cancel=job.cancel.is_set)
        if result.stop_reason == STOP_CANCELLED:
            raise PlanCancelled(f"plan {job.job_id} was {job.cancel_reason} after "
                                f"{result.generations} generations")
        if len(result) == 0:      # the budget ran out before the seeding found a first path
            raise PlanTimeout(f"the time budget of {config.max_planning_time:g} s ran out during "
                              f"the initialisation ({result.elapsed_s:.3g} s), before the first "
                              "path was found; raise max_planning_time")
        return result
