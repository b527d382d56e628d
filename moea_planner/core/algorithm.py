"""The MOEA of paper §4.1: population POP, repository REP, six refiner operators per generation.

Within a generation every individual is independent of the others (REP only changes at the
generation's end), so each operator runs over the whole population at once: for operator k,
a probability mask picks the individuals it refines, their children are evaluated in one
vectorised pass, feasible children join NEWPOP, and each individual whose child is infeasible
is replaced by a repository member REP[h] before operator k + 1 sees it. The position-update
child replaces its parent when feasible. Then REP = non-dominated(REP ∪ POP ∪ NEWPOP),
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

from . import operators
from .batch import PathBatch, evaluate, settle_safety
from .config import OPERATOR_NAMES, PlannerConfig
from .objectives import evaluate_path
from .pareto import best_compromise
from .repository import Repository
from .result import (STOP_CANCELLED, STOP_GENERATIONS, STOP_TIME_BUDGET, STOP_TRIVIAL, PlanResult,
                     Progress)
from .seeding import random_paths, safest_path, shortest_path, widest_path
from .world import World

ProgressCallback = Callable[[Progress], None]
CancelCheck = Callable[[], bool]


def plan(world: World, start, goal, config: PlannerConfig | None = None, *,
         rng: np.random.Generator | int | None = None,
         progress: ProgressCallback | None = None,
         should_cancel: CancelCheck | None = None) -> PlanResult:
    """Find the Pareto set of collision-free paths from ``start`` to ``goal``.

    Args:
        world: the workspace.
        start, goal: (2,) points, map units.
        config: MOEA settings (validated here); default: the paper's.
        rng: a Generator, or a seed for ``numpy.random.default_rng`` (None: fresh entropy).
            The same seed gives an identical result.
        progress: called after every generation with a :class:`Progress`.
        should_cancel: polled before every generation and every operator stage; returning True
            stops the run, which then returns the current repository.

    Returns:
        PlanResult; ``stop_reason`` says whether all generations ran, the time budget
        (``config.max_planning_time``) ran out, or the run was cancelled.

    Raises:
        ConfigError, EndpointInvalidError, StartOutsideError, GoalOutsideError,
        StartOccupiedError, GoalOccupiedError, NoValidPathError (found by the seeding step,
        before any generation runs).
    """
    t0 = time.perf_counter()
    config = (config or PlannerConfig()).validate()
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    start, goal = world.check_endpoints(start, goal)
    if np.array_equal(start, goal):
        path = np.vstack([start, goal])
        return PlanResult([path], evaluate_path(world, path)[None], 0, 0,
                          time.perf_counter() - t0, STOP_TRIVIAL, 0.0, 1, start, goal)
    deadline = t0 + config.max_planning_time if config.max_planning_time > 0 else np.inf
    cancelled = should_cancel or (lambda: False)

    # §4.8 initialisation. The exact shortest path also proves a path exists.
    seeds = [shortest_path(world, start, goal)]
    if config.seed_safest_path:
        safe = (widest_path(world, start, goal) if config.safest_seed == "widest"
                else safest_path(world, start, goal))
        if safe is not None:
            seeds.append(safe)
    if not config.seed_shortest_path:
        seeds = seeds[1:]
    n_random = max(config.population_size - len(seeds), 0)
    lo, hi = config.random_rotation_points
    paths = seeds[:config.population_size] + random_paths(world, start, goal, rng, n_random, lo, hi)
    pop = PathBatch.from_paths(paths)
    feasible = evaluate(world, pop)
    evaluations = len(pop)
    rep = Repository(config.repository_size, config.grid_divisions)
    if not feasible.any():
        # Only possible when both seeds are disabled: fall back on the exact shortest path.
        fallback = PathBatch.from_paths([shortest_path(world, start, goal)])
        evaluate(world, fallback)
        rep.update(fallback, rng)
    else:
        rep.update(pop.take(np.nonzero(feasible)[0]), rng)
    seed_time = time.perf_counter() - t0

    probabilities = config.operator_probabilities()
    # Cell-centre clearances never change for a map: later plans on it reuse them.
    grid = world.cached(("safety_grid", config.safety_grid),
                        lambda: operators.SafetyGrid(world, config.safety_grid))
    stop_reason = STOP_GENERATIONS
    generation = 0
    while generation < config.generations:
        if cancelled():
            stop_reason = STOP_CANCELLED
            break
        if time.perf_counter() >= deadline:
            stop_reason = STOP_TIME_BUDGET
            break
        newpop = []
        for name, probability in zip(OPERATOR_NAMES, probabilities):
            if cancelled():   # abandon the unfinished generation; REP stays as it was
                stop_reason = STOP_CANCELLED
                break
            chosen = (rng.random(len(pop)) < probability) & operators.applicable(name, pop)
            rows = np.nonzero(chosen)[0]
            if len(rows) == 0:
                continue
            parents = pop.take(rows)    # as wide as its longest path, not POP's
            children = _apply(name, world, parents, rng, config, grid)
            if name == "safety":  # keep the critical points and clearances it computed
                pop.segments[rows, :parents.width - 1] = parents.segments
            ok = evaluate(world, children, exact_safety=False)   # settled below
            evaluations += len(rows)
            good = None if ok.all() else np.nonzero(ok)[0]   # feasible children (None: all)
            if name == "position_update":
                pop.put(rows if good is None else rows[good], children, good)
            else:
                newpop.append((children, good))      # copied once, into the candidates
            bad = rows[~ok]
            if len(bad):
                rep.copy_members(pop, bad, rep.select(rng, len(bad)))
        if stop_reason == STOP_CANCELLED:
            break
        # Exact safety for every candidate that could enter REP; the others are dominated by
        # a member of REP whatever their clearance and drop out of the update anyway.
        pop_ok = np.nonzero(~np.isnan(pop.objectives).any(axis=1))[0]
        candidates = PathBatch.stack([(pop, pop_ok)] + newpop)
        settle_safety(world, candidates, rep.objectives)
        # POP's rows stay in POP: keep what settling learnt about them.
        settled = min(candidates.width, pop.width) - 1      # beyond: padding in these rows
        pop.segments[pop_ok, :settled] = candidates.segments[:len(pop_ok), :settled]
        pop.objectives[pop_ok] = candidates.objectives[:len(pop_ok)]
        rep.update(candidates, rng)
        pop = pop.trimmed()
        generation += 1
        if progress is not None:
            progress(Progress(generation, len(rep), rep.objectives.min(axis=0),
                              time.perf_counter() - t0))

    members = rep.members
    order = np.lexsort(members.objectives.T[::-1])        # by length, then safety, smoothness
    paths = [members.path(int(r)) for r in order]
    objectives = members.objectives[order].copy()
    return PlanResult(paths, objectives, best_compromise(objectives), generation,
                      time.perf_counter() - t0, stop_reason, seed_time, evaluations, start, goal)


def _apply(name: str, world: World, parents: PathBatch, rng: np.random.Generator,
           config: PlannerConfig, grid: operators.SafetyGrid) -> PathBatch:
    if name == "safety":
        return operators.safety(world, parents, rng, grid, config.safety_bottleneck_only)
    if name == "position_update":
        return operators.position_update(world, parents, rng, config.velocity_fraction,
                                         config.max_shrink_steps)
    return getattr(operators, name)(world, parents, rng)
