"""What a planning run returns and reports while it runs."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .selection import parse_preference, route_alternatives

#: Objective names, in the column order of every objectives array: length (map units),
#: safety (negated clearance, map units, more negative is safer), smoothness (mean turning
#: angle, degrees).
OBJECTIVE_NAMES = ("length", "safety", "smoothness")

#: Stop reasons of :class:`PlanResult`.
STOP_GENERATIONS = "generations"
STOP_TIME_BUDGET = "time_budget"
STOP_CANCELLED = "cancelled"
STOP_TRIVIAL = "trivial"  # start == goal: the one-point path, no optimisation needed


@dataclass(frozen=True)
class Progress:
    """Handed to the progress callback after every generation.

    Attributes:
        generation: generations completed so far (1-based).
        repository_size: paths in the repository REP.
        best: (3,) float64, the best value of each objective in REP (length, safety, smoothness).
        elapsed_s: wall time since the run started, seconds.
    """

    generation: int
    repository_size: int
    best: np.ndarray
    elapsed_s: float


@dataclass(frozen=True)
class PlanResult:
    """The Pareto set found by one run.

    Attributes:
        paths: list of (N_k, 2) float64 arrays, start and goal included, map units.
        objectives: (M, 3) float64, row k = (length, safety, smoothness) of paths[k].
        best_index: index of the best compromise (paper §5: smallest Euclidean distance to the
            ideal point after normalising each objective to [0, 1] over the set).
        generations: generations completed.
        elapsed_s: wall time of the whole run (seeding included), seconds.
        stop_reason: one of "generations", "time_budget", "cancelled", "trivial".
        seed_time_s: wall time of the initialisation (§4.8), seconds.
        evaluations: number of candidate paths evaluated.
        start, goal: (2,) the endpoints.
        routes: (M,) int, the route (homotopy class, :mod:`.routes`) of each path, numbered
            in path order: route 0 is the shortest path's. Left out (a result built by
            hand), every path is route 0.
    """

    paths: list
    objectives: np.ndarray
    best_index: int
    generations: int
    elapsed_s: float
    stop_reason: str
    seed_time_s: float = 0.0
    evaluations: int = 0
    start: np.ndarray = field(default_factory=lambda: np.zeros(2))
    goal: np.ndarray = field(default_factory=lambda: np.zeros(2))
    routes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    def __post_init__(self):
        routes = np.asarray(self.routes, np.int64)
        object.__setattr__(self, "routes", routes if len(routes) == len(self.paths)
                           else np.zeros(len(self.paths), np.int64))

    @property
    def best_path(self) -> np.ndarray:
        """The best-compromise path, (N, 2) float64."""
        return self.paths[self.best_index]

    def select(self, preference: str = "knee") -> int:
        """Index of the path a preference picks (:mod:`.selection`; ValueError if empty)."""
        return parse_preference(preference).select(self.objectives)

    def alternatives(self, limit: int) -> list[int]:
        """The best compromise of each route, best first, at most ``limit`` indices."""
        return route_alternatives(self.objectives, self.routes, limit)

    def __len__(self) -> int:
        return len(self.paths)
