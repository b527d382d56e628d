"""The MOEA of paper §4.1 as a :class:`Planner` object (pymoo's ask-the-algorithm shape):
population POP, repository REP, six refiner operators per generation, composable termination.

``Planner(world, start, goal, config, rng=...)`` checks the request; each :meth:`~Planner.step`
runs one generation (the first one seeds the population first, §4.8); :meth:`~Planner.result`
returns the current repository as a :class:`~.result.PlanResult` at any time.
:func:`plan` is the one-call wrapper. A :class:`~.termination.Termination` (generations,
time budget, cancel request) is checked between generations and, through a checkpoint,
between the operator stages of a generation and inside the seeding's long loops: a run stops
within one stage and returns what it has (the seeds count). Under a time budget a generation
is not started when the time left is less than it is expected to take (the last
generation's time, with :data:`GENERATION_MARGIN`), since an unfinished generation is
abandoned.

Within a generation every individual is independent of the others (REP only changes at the
generation's end), so each operator runs over the whole population at once: for operator k,
a probability mask picks the individuals it refines, their children are evaluated in one
vectorised pass, feasible children join NEWPOP (or, for the position update, replace their
parent), and each individual whose child is infeasible is replaced by a repository member
REP[h] before operator k + 1 sees it. Then REP = non-dominated(REP ∪ POP ∪ NEWPOP),
truncated to capacity. The result is the same as the paper's individual-by-individual loop;
only the order of the random draws differs.

Feasibility is exact at every stage; a child's exact minimum clearance is settled once, at the
generation's end, and only if it could be non-dominated (:func:`~.batch.settle_safety`), so REP
comes out as if every clearance had been computed exactly (docs/algorithm.md).
"""
from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .batch import PathBatch, evaluate, settle_safety
from .config import PlannerConfig
from .corridor import CorridorMeasure
from .objectives import evaluate_path
from .operators import Operator, SafetyGrid, paper_operators
from .pareto import TIE_TOLERANCE, best_compromise
from .repository import Repository
from .routes import RouteSignature, route_ids
from .result import STOP_TRIVIAL, PlanResult, Progress
from .seeding import random_paths, route_seeds, safest_path, shortest_path, widest_path
from .termination import (Checkpoint, Clock, Interrupted, Termination, WouldOverrun,
                          default_termination)
from .warmstart import repair_paths
from .world import World

#: Headroom on a generation's expected time before starting it under a time budget: the
#: next generation's time varies with its paths and with the machine's load.
GENERATION_MARGIN = 1.5

ProgressCallback = Callable[[Progress], None]
CancelCheck = Callable[[], bool]


class Planner:
    """One planning run from ``start`` to ``goal``, advanced a generation at a time.

    Args:
        world: the workspace.
        start, goal: (2,) points, map units.
        config: MOEA settings (validated here); default: the paper's.
        rng: a Generator, or a seed for ``numpy.random.default_rng`` (None: fresh entropy).
            The same seed gives an identical run.
        should_cancel: polled with the termination; returning True stops the run.
        termination: replaces the default one, ``default_termination(config.generations,
            config.max_planning_time, should_cancel, clock)``.
        clock: seconds, for the time budget and the reported times (tests pass a fake one).
        initial_paths: warm start (beyond the paper): an earlier plan's result (or just its
            paths), e.g. the last Pareto set before the map changed. Each path is re-anchored
            to this start and goal and repaired where it now collides
            (:func:`~.warmstart.repair_paths`: segments sent round the obstacle they now
            cross, at the path's previous clearance where there is room); a path still
            colliding is dropped. The repaired paths join the initial repository, and an
            evenly spaced selection of them half of the initial population's room after the
            seeds (random paths keep the other half, for diversity).

    Raises (at construction): ConfigError, EndpointInvalidError, StartOutsideError,
    GoalOutsideError, StartOccupiedError, GoalOccupiedError, NoValidPathError (start and
    goal in different regions). :meth:`step` raises NoValidPathError if the seeding finds
    no path after all (a passage of zero width).

    Attributes:
        generation: generations completed.
        stop_reason: None while the run goes on, then one of the ``STOP_*`` reasons.
        evaluations: candidate paths evaluated so far.
        seed_time_s: seconds the initialisation (§4.8) took, once it has run.
    """

    def __init__(self, world: World, start, goal, config: PlannerConfig | None = None, *,
                 rng: np.random.Generator | int | None = None,
                 should_cancel: CancelCheck | None = None,
                 termination: Termination | None = None, clock: Clock = time.perf_counter,
                 initial_paths=None):
        self._clock = clock
        self._t0 = clock()
        self.config = (config or PlannerConfig()).validate()
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self.world = world
        self.start, self.goal = world.check_endpoints(start, goal)
        self.termination = termination if termination is not None else default_termination(
            self.config.generations, self.config.max_planning_time, should_cancel, clock)
        self.generation = 0
        self.evaluations = 0
        self.seed_time_s = 0.0
        self.stop_reason: str | None = None
        self._checkpoint = Checkpoint(self.termination, lambda: self.generation)
        self._seeds: list[np.ndarray] = []
        self._pop: PathBatch | None = None
        self._rep: Repository | None = None
        self._operators: tuple[Operator, ...] = ()
        self._last_generation_s: float | None = None
        previous = initial_paths.paths if isinstance(initial_paths, PlanResult) else initial_paths
        self._initial_paths = [np.asarray(p, dtype=float).reshape(-1, 2)
                               for p in (previous or ()) if len(p) >= 2]
        self._initial_clearances = (
            -np.asarray(initial_paths.objectives)[:, 1]
            if isinstance(initial_paths, PlanResult) and len(initial_paths.objectives) else None)
        self._trivial = bool(np.array_equal(self.start, self.goal))
        self._signature = None if self._trivial else RouteSignature(world, self.start, self.goal)
        #: The corridor safety measure, or None for the paper's (eq. 3).
        self.measure = (CorridorMeasure(self.start, self.goal, self.config.endpoint_zone)
                        if self.config.safety == "corridor" and not self._trivial else None)
        if self._trivial:
            self.stop_reason = STOP_TRIVIAL
        self.termination.start()

    # ------------------------------------------------------------------ driving the run
    def has_next(self) -> bool:
        """Whether the run goes on (asks the termination; once it fires, it stays stopped)."""
        if self.stop_reason is None:
            self.stop_reason = self.termination.reason(self.generation)
        return self.stop_reason is None

    def step(self) -> None:
        """Run one generation; the first call initialises the population first (§4.8). Does
        nothing once the run has stopped. A termination firing inside the work stops the run
        there: an unfinished generation is abandoned and REP stays as it was."""
        if not self.has_next():
            return
        try:
            if self._pop is None:
                self._initialize()
                if not self.has_next():
                    return
            # A generation the budget cannot hold would be abandoned: do not start it.
            self._checkpoint.reserve(GENERATION_MARGIN * self._generation_seconds())
            t0 = self._clock()
            self._generation()
            self._record_generation_seconds(self._clock() - t0)
        except Interrupted as exc:
            self.stop_reason = exc.reason

    def run(self, progress: ProgressCallback | None = None) -> PlanResult:
        """Step until the termination fires; ``progress`` is called after every generation."""
        while self.has_next():
            done = self.generation
            self.step()
            if progress is not None and self.generation > done:
                progress(self.progress())
        return self.result()

    def progress(self) -> Progress:
        """The state after the last completed generation."""
        rep = self._current_repository()
        best = rep.objectives.min(axis=0) if len(rep) else np.full(3, np.nan)
        return Progress(self.generation, len(rep), best, self._clock() - self._t0)

    def result(self) -> PlanResult:
        """The current set: REP's members sorted by length (ties: safety, smoothness), every
        one feasible with exact objectives; empty (``best_index`` −1) when the run stopped
        before any path was found."""
        elapsed = self._clock() - self._t0
        if self._trivial:
            path = np.vstack([self.start, self.goal])
            return PlanResult([path], evaluate_path(self.world, path)[None], 0, 0, elapsed,
                              STOP_TRIVIAL, 0.0, 1, self.start, self.goal, np.zeros(1, np.int64))
        rep = self._current_repository()
        members = rep.members
        order = np.lexsort(members.objectives.T[::-1])
        paths = [members.path(int(r)) for r in order]
        objectives = members.objectives[order].copy()
        best = best_compromise(objectives) if len(objectives) else -1
        return PlanResult(paths, objectives, best, self.generation, elapsed,
                          self.stop_reason or "", self.seed_time_s, self.evaluations,
                          self.start, self.goal, route_ids(rep.signatures[order]))

    def _generation_seconds(self) -> float:
        """How long the next generation is expected to take: the last one's time, or for the
        first, the first generation's of the last run on this world with this population size
        (0 when there was none: then only the checks between its stages hold the budget)."""
        if self._last_generation_s is not None:
            return self._last_generation_s
        return self._first_generation_record()[0]

    def _record_generation_seconds(self, seconds: float) -> None:
        if self._last_generation_s is None:
            self._first_generation_record()[0] = seconds
        self._last_generation_s = seconds

    def _first_generation_record(self) -> list[float]:
        return self.world.cached(("first_generation_s", self.config.population_size), lambda: [0.0])

    # ------------------------------------------------------------------ §4.8 initialisation
    def _initialize(self) -> None:
        config, world, rng = self.config, self.world, self.rng
        check = self._checkpoint
        # The exact shortest path also proves a path exists.
        self._seeds.append(shortest_path(world, self.start, self.goal, checkpoint=check))
        if config.seed_safest_path:
            try:
                safe = (widest_path(world, self.start, self.goal, checkpoint=check,
                                    measure=self.measure)
                        if config.safest_seed == "widest"
                        else safest_path(world, self.start, self.goal, checkpoint=check))
            except WouldOverrun:     # it would not fit in the time budget: plan without it
                safe = None
            if safe is not None:
                self._seeds.append(safe)
        self._seeds += route_seeds(world, self.start, self.goal, self._seeds[0],
                                   config.route_seeds, checkpoint=check,
                                   signature=self._signature)
        seeds = self._seeds if config.seed_shortest_path else self._seeds[1:]
        warm = repair_paths(world, self.start, self.goal, self._initial_paths,
                            self._initial_clearances, checkpoint=check)
        room = max(config.population_size - len(seeds), 0) // 2
        chosen = (warm if len(warm) <= room else
                  [warm[k] for k in np.linspace(0, len(warm) - 1, room).round().astype(int)])
        seeds = seeds + chosen
        n_random = max(config.population_size - len(seeds), 0)
        lo, hi = config.random_rotation_points
        paths = seeds[:config.population_size] + random_paths(
            world, self.start, self.goal, rng, n_random, lo, hi, checkpoint=check)
        pop = PathBatch.from_paths(paths)
        # Built before any nearest-point query of the run (so every query sees the same
        # boundary copies), if the budget can hold it.
        world.tiled_boundary(check)
        feasible = evaluate(world, pop, measure=self.measure)
        self.evaluations += len(pop)
        rep = self._new_repository()
        if warm:
            rep.update(self._evaluated(warm), rng)
            self.evaluations += len(warm)
        if not feasible.any():
            # Only possible when both seeds are disabled: fall back on the exact shortest path.
            rep.update(self._evaluated(self._seeds[:1]), rng)
        else:
            rep.update(pop.take(np.nonzero(feasible)[0]), rng)
        self._operators = paper_operators(config, SafetyGrid.of(world, config.safety_grid),
                                          self.measure)
        self._pop, self._rep = pop, rep
        self.seed_time_s = self._clock() - self._t0

    def _new_repository(self) -> Repository:
        return Repository(self.config.repository_size, self.config.grid_divisions,
                          rtol=TIE_TOLERANCE, signature=self._signature)

    def _evaluated(self, paths: list[np.ndarray]) -> PathBatch:
        """The feasible ones of ``paths``, evaluated with exact objectives."""
        batch = PathBatch.from_paths(paths)
        return batch.take(np.nonzero(evaluate(self.world, batch, measure=self.measure))[0])

    def _current_repository(self) -> Repository:
        """REP, or while the initialisation has not finished, one holding the seeds found."""
        if self._rep is not None:
            return self._rep
        rep = self._new_repository()
        if self._seeds:
            rep.update(self._evaluated(self._seeds), np.random.default_rng(0))
        return rep

    # ------------------------------------------------------------------ §4.1 step 5
    def _generation(self) -> None:
        world, rng, rep, pop = self.world, self.rng, self._rep, self._pop
        check = self._checkpoint
        newpop = []
        for operator in self._operators:
            check()          # an unfinished generation is abandoned; REP stays as it was
            chosen = (rng.random(len(pop)) < operator.probability) & operator.applicable(pop)
            rows = np.nonzero(chosen)[0]
            if len(rows) == 0:
                continue
            parents = pop.take(rows)    # as wide as its longest path, not POP's
            offspring = operator.refine(world, parents, rng)
            if offspring.parent_segments is not None:      # what it learnt about the parents
                pop.segments[rows, :parents.width - 1] = offspring.parent_segments
            children = offspring.children
            ok = evaluate(world, children, exact_safety=False, measure=self.measure)  # settled below
            self.evaluations += len(rows)
            good = None if ok.all() else np.nonzero(ok)[0]   # feasible children (None: all)
            if operator.replaces_parent:
                pop.put(rows if good is None else rows[good], children, good)
            else:
                newpop.append((children, good))      # copied once, into the candidates
            bad = rows[~ok]
            if len(bad):
                rep.copy_members(pop, bad, rep.select(rng, len(bad)))
        check()
        # Exact safety for every candidate that could enter REP; the others are dominated by
        # a member of REP whatever their clearance and drop out of the update anyway.
        pop_ok = np.nonzero(~np.isnan(pop.objectives).any(axis=1))[0]
        candidates = PathBatch.stack([(pop, pop_ok)] + newpop)
        settle_safety(world, candidates, rep.objectives, measure=self.measure)
        check()
        # POP's rows stay in POP: keep what settling learnt about them.
        settled = min(candidates.width, pop.width) - 1      # beyond: padding in these rows
        pop.segments[pop_ok, :settled] = candidates.segments[:len(pop_ok), :settled]
        pop.objectives[pop_ok] = candidates.objectives[:len(pop_ok)]
        rep.update(candidates, rng)
        self._pop = pop.trimmed()
        self.generation += 1


def plan(world: World, start, goal, config: PlannerConfig | None = None, *,
         rng: np.random.Generator | int | None = None,
         progress: ProgressCallback | None = None,
         should_cancel: CancelCheck | None = None) -> PlanResult:
    """Find the Pareto set of collision-free paths from ``start`` to ``goal``: a
    :class:`Planner` run to its end (see it for the arguments and errors); ``progress`` is
    called after every generation with a :class:`Progress`.

    Returns:
        PlanResult; ``stop_reason`` says whether all generations ran, the time budget
        (``config.max_planning_time``) ran out, or the run was cancelled
        (``should_cancel()`` returned true). A run stopped before the first path was found
        returns an empty set.
    """
    return Planner(world, start, goal, config, rng=rng, should_cancel=should_cancel).run(progress)
