"""The planner's worker thread: one job queue, the map preparation and the MOEA; no rclpy.

One daemon thread does all the planning work, in this order of priority:

1. **A new map** (:meth:`PlannerWorker.set_map`: the latest grid/marker snapshot and the
   settings it is read with; a newer one replaces one not yet applied; after applying one,
   a waiting job goes before the next map, so a stream of changes cannot starve the queue). The worker builds the
   :class:`~moea_planner.core.World` and prepares it (``prepare_world``: the seeding's
   visibility graph, the boundary tiles, the safety grid), so the first plan on a map is as
   fast as the later ones (issue 18). A newer map interrupts a preparation under way.
2. **Plan jobs** (:meth:`PlannerWorker.submit`), first come first served, each run as a
   :class:`~moea_planner.core.Planner` stepped one generation at a time. A job that arrives
   while a map is being prepared waits for it, unless it has a time budget: then the
   preparation yields to it at its next checkpoint (the job's own seeding computes what it
   needs, within its budget) and resumes when the queue is empty. A budget counts from the
   job's arrival (``PlanJob.received``), so time spent waiting is part of it.
3. Otherwise, finishing an interrupted preparation.

Stopping: a job's termination is its generations, its deadline (arrival + budget) and its
cancel flag, checked between generations, between operator stages and inside the seeding
(the core's Planner). A job queued in a preemption ``lane`` ("topic", "action") cancels the
running and the waiting jobs of its lane; service jobs (lane None) are never preempted.
:meth:`cancel_all` (the node's deactivation) and :meth:`stop` (shutdown) end every job.

Everything the worker reports goes on one queue, :attr:`PlannerWorker.events`
(:class:`JobProgress`, :class:`JobFinished`, :class:`MapReady`, :class:`MapFailed`), and
``notify()`` is called after each put: the node passes a guard condition's ``trigger`` (rcl
allows triggering from any thread; STYLE.md §6) and handles the events on its executor. A
job's waiter (a service or action callback) blocks on :meth:`PlanJob.wait`, which the worker
ends by :meth:`PlanJob.finish`, never through the executor, so a waiting callback cannot
deadlock on a busy executor.
"""
from __future__ import annotations

import itertools
import math
import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import box

from ..core import Planner, PlanResult, Progress, World, prepare_world
from ..core.occupancy import grid_world
from ..core.result import STOP_CANCELLED
from ..core.selection import Preference
from ..core.termination import Checkpoint, Interrupted, Termination, default_termination
from .conversions import GridData, NoMapError, PlanCancelled, PlanTimeout
from .params import NodeSettings

#: The clock of arrivals and deadlines (seconds).
clock = time.monotonic

_job_ids = itertools.count(1)


@dataclass(frozen=True)
class MapInputs:
    """What the World is built from.

    Attributes:
        grid: the latest OccupancyGrid, or None. grid_version: bumps on every new grid.
        polygons: obstacle polygons from the obstacles topic. markers_version: bumps on change.
    """

    grid: GridData | None = None
    grid_version: int = 0
    polygons: tuple = ()
    markers_version: int = 0

    @property
    def version(self) -> tuple[int, int]:
        return self.grid_version, self.markers_version


@dataclass(eq=False)
class PlanJob:
    """One planning request and, once :attr:`done`, its outcome.

    Attributes:
        start, goal: (2,) float64, metres. goal_yaw: radians, for the last pose of each path.
        settings: parameter snapshot (applies to this plan only).
        origin: "topic", "replan", "service", "get_plan" or "action" (for logs).
        lane: preemption lane ("topic", "action") or None (never preempted).
        max_planning_time: seconds, overrides the parameter if > 0.
        max_paths: paths to return to the client (0 = all); the worker ignores it.
        preference: the parsed preference that selects the published path (None = the
            settings' ``selection``); the worker ignores it.
        initial_paths: warm start, an earlier plan's result (its paths and their
            clearances), or None.
        report_progress: post a JobProgress after every generation (the node's debug log).
        feedback: an action goal's job: post a JobProgress with ``feedback`` set after a
            generation once ``settings.feedback_period`` seconds have passed since the last.
        feedback_sent: :data:`clock` time of the last such JobProgress (worker thread only).
        received: arrival time (:data:`clock`); the budget counts from here.
        result / error: exactly one is set once ``done`` is set.
        reply: the node's handle of the requester (an action goal handle); never used here.
    """

    start: np.ndarray
    goal: np.ndarray
    goal_yaw: float
    settings: NodeSettings
    origin: str
    lane: str | None = None
    max_planning_time: float = 0.0
    max_paths: int = 0
    preference: Preference | None = None
    initial_paths: PlanResult | None = None
    report_progress: bool = False
    feedback: bool = False
    feedback_sent: float = -math.inf
    received: float = field(default_factory=clock)
    job_id: int = field(default_factory=lambda: next(_job_ids))
    result: PlanResult | None = None
    error: BaseException | None = None
    reply: object = None
    cancel: threading.Event = field(default_factory=threading.Event)
    done: threading.Event = field(default_factory=threading.Event)
    cancel_requested_at: float | None = None
    map_seq: int = 0
    _cancel_reason: tuple = (PlanCancelled, "cancelled")
    _cv: threading.Condition = field(default_factory=threading.Condition)
    _memo: dict = field(default_factory=dict)

    @classmethod
    def rejected(cls, origin: str, settings: NodeSettings, error: BaseException) -> "PlanJob":
        """A request that cannot be planned (bad input, inactive node); already done."""
        job = cls(np.zeros(2), np.zeros(2), 0.0, settings, origin)
        job.finish(error=error)
        return job

    @property
    def budget(self) -> float:
        """Seconds from arrival to the deadline; 0 = none (generations only)."""
        return self.max_planning_time or self.settings.config.max_planning_time

    @property
    def deadline(self) -> float:
        """:data:`clock` time at which the budget ends (inf without a budget)."""
        return self.received + self.budget if self.budget > 0 else math.inf

    def finish(self, result: PlanResult | None = None,
               error: BaseException | None = None) -> bool:
        """Record the outcome and set ``done``; False (and no change) if already done."""
        with self._cv:
            if self.done.is_set():
                return False
            self.result, self.error = result, error
            self.done.set()
            self._cv.notify_all()
            return True

    def request_cancel(self, reason: str, kind: type = PlanCancelled) -> None:
        """Ask the run to stop; its outcome will be ``kind("plan N was <reason> ...")``."""
        with self._cv:
            if self.cancel.is_set() or self.done.is_set():
                return
            self._cancel_reason = (kind, reason)
            self.cancel_requested_at = clock()
            self.cancel.set()
            self._cv.notify_all()

    @property
    def cancel_reason(self) -> str | None:
        """The reason given to :meth:`request_cancel`, None if not cancelled."""
        return self._cancel_reason[1] if self.cancel.is_set() else None

    def cancel_error(self, detail: str = "") -> BaseException:
        """The outcome of a cancelled run (see :meth:`request_cancel`)."""
        kind, reason = self._cancel_reason
        return kind(f"plan {self.job_id} was {reason}{detail}")

    def wait(self, timeout: float | None) -> bool:
        """Block until done, a cancel request or ``timeout`` seconds; True if done."""
        with self._cv:
            if not self.done.is_set():
                self._cv.wait(timeout)
            return self.done.is_set()

    def memo(self, key: str, build: Callable[[], object]) -> object:
        """``build()`` once per job and key, under the job's lock (for the node's messages,
        shared by the requester's answer and the published topics)."""
        with self._cv:
            if key not in self._memo:
                self._memo[key] = build()
            return self._memo[key]


@dataclass(frozen=True)
class JobProgress:
    """A generation of ``job`` completed, at :data:`clock` time ``at`` (seconds);
    ``feedback``: due as the action's feedback (see :attr:`PlanJob.feedback`)."""

    job: PlanJob
    progress: Progress
    at: float
    feedback: bool = False


@dataclass(frozen=True)
class JobFinished:
    """``job`` is done (``job.result`` or ``job.error``)."""

    job: PlanJob


@dataclass(frozen=True)
class MapReady:
    """A map's World is built and prepared.

    Attributes:
        world: the World.
        seconds: {part: seconds}: "world" (building it) and prepare_world's parts.
        total_s: wall time from the map's arrival at the worker to ready, interruptions
            by budgeted jobs included. interruptions: how often it yielded to such a job.
    """

    world: World
    seconds: dict
    total_s: float
    interruptions: int = 0


@dataclass(frozen=True)
class MapFailed:
    """The map could not be turned into a World (plans get ``error`` until the next map)."""

    error: BaseException


class _YieldToWork(Termination):
    """Interrupts a map preparation for a newer map, a job with a time budget, or shutdown."""

    def __init__(self, worker: PlannerWorker):
        self.worker = worker

    def reason(self, generation: int) -> str | None:
        return self.worker._preparation_yields_to()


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


@dataclass
class _Preparation:
    """The preparation of the current World, possibly interrupted and resumed."""

    settings: NodeSettings
    arrived: float
    seconds: dict
    interruptions: int = 0
    reported: bool = False    # MapReady posted (or nothing to report: an inline rebuild)


class PlannerWorker:
    """One thread running map preparations and PlanJobs (see the module docstring).

    Args:
        notify: called (from the worker thread) after each item put on :attr:`events`.
        planner: builds a run: ``planner(world, start, goal, config, rng=..., termination=...,
            initial_paths=...)`` returning an object with ``has_next()``, ``step()``,
            ``generation``, ``progress()`` and ``result()`` (default: the core's Planner).
        prepare: ``prepare(world, config, checkpoint=...)`` (default: ``prepare_world``).
    """

    def __init__(self, notify: Callable[[], None], planner: Callable[..., Planner] = Planner,
                 prepare: Callable = prepare_world):
        self.events: queue.SimpleQueue = queue.SimpleQueue()
        self._notify = notify
        self._planner = planner
        self._prepare_world = prepare
        self._cv = threading.Condition()
        self._pending: deque[PlanJob] = deque()
        self._current: PlanJob | None = None
        self._new_map: tuple[MapInputs, NodeSettings, float, int] | None = None
        self._stopping = False
        self._after_map = False
        self._map_seq = 0           # maps set so far; a job records the count at its submission
        # Worker-thread state: the latest applied inputs, the World built from them.
        self._inputs = MapInputs()
        self._world_key = None
        self._world: World | None = None
        self._world_error: BaseException | None = None
        self._preparation: _Preparation | None = None   # not None: not fully prepared
        self._preparation_checkpoint = Checkpoint(_YieldToWork(self))
        self._thread = threading.Thread(target=self._run, name="moea_planner_worker", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ node side
    def set_map(self, inputs: MapInputs, settings: NodeSettings) -> None:
        """Build and prepare the World of ``inputs`` before the next job (replacing a map
        not applied yet; interrupting the preparation of an older one)."""
        with self._cv:
            self._map_seq += 1
            self._new_map = (inputs, settings, clock(), self._map_seq)
            self._cv.notify_all()

    def submit(self, job: PlanJob) -> None:
        """Queue a job; a job with a lane cancels the running and waiting ones of its lane.

        After :meth:`stop`, the job finishes at once as cancelled.
        """
        preempted = []
        with self._cv:
            if self._stopping:
                preempted.append(job)
            else:
                if job.lane is not None:
                    preempted = [j for j in self._pending if j.lane == job.lane]
                    for j in preempted:
                        self._pending.remove(j)
                    current = self._current
                    if current is not None and current.lane == job.lane:
                        current.request_cancel(f"preempted by plan {job.job_id}")
                job.map_seq = self._map_seq
                self._pending.append(job)
                self._cv.notify_all()
        for j in preempted:
            self.finish(j, error=PlanCancelled(
                f"plan {j.job_id} was preempted by plan {job.job_id} before it started"
                if j is not job else "the planner is shutting down"))

    def finish(self, job: PlanJob, result: PlanResult | None = None,
               error: BaseException | None = None) -> bool:
        """End ``job`` with an outcome and report it (any thread; no-op if already done).

        The node uses it when a waiter's deadline passes before the worker has answered; the
        worker then drops the job (or stops running it).
        """
        if not job.finish(result, error):
            return False
        job.cancel.set()
        self.events.put(JobFinished(job))
        self._notify()
        return True

    def cancel(self, job: PlanJob, reason: str, kind: type = PlanCancelled) -> None:
        """Cancel one job: a waiting one ends at once, the running one at its next check."""
        with self._cv:
            waiting = job in self._pending
            if waiting:
                self._pending.remove(job)
        job.request_cancel(reason, kind)
        if waiting:
            self.finish(job, error=job.cancel_error(" before it started"))

    def cancel_all(self, reason: str, kind: type = PlanCancelled) -> None:
        """End the running job and every waiting one with ``kind`` (e.g. deactivation)."""
        with self._cv:
            waiting = list(self._pending)
            self._pending.clear()
            current = self._current
        if current is not None:
            current.request_cancel(reason, kind)
        for job in waiting:
            job.request_cancel(reason, kind)
            self.finish(job, error=job.cancel_error(" before it started"))

    def wait_busy(self, timeout: float) -> bool:
        """Block until a job is running (or ``timeout`` seconds pass); True if one is."""
        with self._cv:
            return self._cv.wait_for(lambda: self._current is not None, timeout)

    def stop(self, timeout: float = 1.0) -> bool:
        """Cancel the running job and every waiting one, then join the thread.

        Every job finishes with PlanCancelled, the running one too if the thread is still
        inside a step that polls no cancel flag (e.g. a huge map conversion) when ``timeout``
        seconds have passed; such a thread, which never touches rclpy, is left to exit on its
        own. Returns True if the thread ended in time.
        """
        with self._cv:
            self._stopping = True
            self._cv.notify_all()
        self.cancel_all("cancelled: the planner is shutting down")
        self._thread.join(timeout)
        with self._cv:
            stuck = self._current
        if stuck is not None:  # inside a step that polls no cancel flag: answer it anyway
            self.finish(stuck, error=stuck.cancel_error())
        return not self._thread.is_alive()

    def is_alive(self) -> bool:
        """Whether the worker thread is still running."""
        return self._thread.is_alive()

    # ------------------------------------------------------------------ worker thread
    def _post(self, event) -> None:
        self.events.put(event)
        self._notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._stopping or self._new_map is not None
                                  or self._pending or self._preparation is not None)
                if self._stopping:
                    return
                new_map, job = self._new_map, None
                # A stream of map changes must not starve the queue: after a map, a job that
                # was queued before the next map (a job always sees the maps sent before it).
                if new_map is not None and not (self._after_map and self._pending
                                                and self._pending[0].map_seq < new_map[3]):
                    self._new_map = None
                else:
                    new_map = None
                    if self._pending:
                        job = self._current = self._pending.popleft()
                        self._cv.notify_all()
                self._after_map = new_map is not None
            if new_map is not None:
                self._apply_map(*new_map[:3])
            elif job is not None:
                self._run_job(job)
                with self._cv:
                    self._current = None
            else:
                self._prepare()

    def _apply_map(self, inputs: MapInputs, settings: NodeSettings, arrived: float) -> None:
        if (inputs.version, settings.map_key) == self._world_key:
            return                  # e.g. a parameter change that leaves the World as it is
        self._inputs = inputs
        seconds = {}
        if self._build(inputs, settings, seconds):
            self._preparation = _Preparation(settings, arrived, seconds)
            self._prepare()

    def _build(self, inputs: MapInputs, settings: NodeSettings, seconds: dict) -> bool:
        """Build the World of ``inputs``; False (and MapFailed posted) if it is unusable."""
        self._world_key = (inputs.version, settings.map_key)
        self._world, self._world_error, self._preparation = None, None, None
        t0 = time.perf_counter()
        try:
            self._world = build_world(inputs, settings)
        except Exception as exc:   # the map is unusable: every plan gets this error
            self._world_error = exc
            if not isinstance(exc, NoMapError):
                self._post(MapFailed(exc))
            return False
        seconds["world"] = time.perf_counter() - t0
        return True

    def _prepare(self) -> None:
        """Prepare the current World, yielding to a newer map or a job with a budget."""
        prep = self._preparation
        if prep is None or self._world is None:
            self._preparation = None
            return
        try:
            done = self._prepare_world(self._world, prep.settings.config,
                                       checkpoint=self._preparation_checkpoint)
        except Interrupted:
            prep.interruptions += 1
            return
        except Exception as exc:   # a bug in the preparation: plans compute what they need
            self._preparation = None
            self._post(MapFailed(exc))
            return
        self._preparation = None
        if not prep.reported:
            prep.seconds.update(done.seconds)
            self._post(MapReady(self._world, dict(prep.seconds), clock() - prep.arrived,
                                prep.interruptions))

    def _preparation_yields_to(self) -> str | None:
        """Why the map preparation should stop now, or None."""
        with self._cv:
            if self._stopping or self._new_map is not None:
                return "superseded"
            if any(job.budget > 0 for job in self._pending):
                return "a job with a time budget is waiting"
        return None

    def _world_for(self, settings: NodeSettings) -> World:
        """The World for a job's settings (built again, unprepared, if its map settings
        differ from those of the last map)."""
        if self._world_key != (self._inputs.version, settings.map_key):
            if self._build(self._inputs, settings, {}):
                # Prepared when the queue is empty; this plan computes what it needs itself.
                self._preparation = _Preparation(settings, clock(), {}, reported=True)
        if self._world_error is not None:
            raise self._world_error
        return self._world

    def _run_job(self, job: PlanJob) -> None:
        if job.done.is_set():          # finished by the node (its waiter's deadline) already
            return
        if job.cancel.is_set():
            self.finish(job, error=job.cancel_error(" before it started"))
            return
        try:
            result, error = self._execute(job), None
        except Exception as exc:  # every job gets an outcome; error_code() classifies it
            result, error = None, exc
        self.finish(job, result, error)

    def _execute(self, job: PlanJob) -> PlanResult:
        world = self._world_for(job.settings)
        config = job.settings.config
        termination = default_termination(config.generations, should_cancel=job.cancel.is_set,
                                          clock=clock, deadline=job.deadline)
        planner = self._planner(world, job.start, job.goal, config, rng=job.settings.rng_seed,
                                termination=termination, initial_paths=job.initial_paths)
        while planner.has_next():
            before = planner.generation
            planner.step()
            if planner.generation > before and (job.report_progress or job.feedback):
                now = clock()
                # Throttled here, not in the node: no event per generation for the feedback.
                feedback = job.feedback and now - job.feedback_sent >= job.settings.feedback_period
                if feedback:
                    job.feedback_sent = now
                if feedback or job.report_progress:
                    self._post(JobProgress(job, planner.progress(), now, feedback))
        result = planner.result()
        if result.stop_reason == STOP_CANCELLED:
            raise job.cancel_error(f" after {result.generations} generations")
        if len(result) == 0:      # the budget ran out before the seeding found a first path
            waited = result.elapsed_s
            raise PlanTimeout(
                f"the time budget of {job.budget:g} s (counted from the request's arrival) ran "
                f"out before the first path was found ({clock() - job.received:.3g} s after "
                f"arrival, {waited:.3g} s of them planning); raise max_planning_time")
        return result
