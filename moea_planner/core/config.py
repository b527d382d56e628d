"""Planner configuration: every parameter of the paper's MOEA (§4.8) in one frozen dataclass.

Defaults are the paper's values. Improvements beyond the paper are explicit options that are
off by default.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .errors import ConfigError

#: Names of the six refiner operators, in the order §4.1 applies them.
OPERATOR_NAMES = ("safety", "shortest", "mutation", "smoothness", "shortness", "position_update")

#: Ways to build the safest initial path (see ``PlannerConfig.safest_seed``).
SAFEST_SEEDS = ("grid", "widest")

#: Safety measures (see ``PlannerConfig.safety``).
SAFETY_MEASURES = ("path", "corridor")

#: The safety measure of the CLI and the node (the library keeps the paper's ``path``):
#: robots start and stop near walls, so the paper's measure ties at the endpoints' clearance
#: on real maps (README, "Safety").
TOOL_SAFETY = "corridor"


#: Upper limits of the size fields, far above any useful value; beyond them the arrays a run
#: allocates (padded path batches, the safety grid's (cells + 2)² cache of 32 bytes per cell)
#: would take gigabytes and fail deep inside NumPy instead of with a clear message.
SIZE_LIMITS = {"population_size": 100_000, "repository_size": 100_000, "grid_divisions": 10_000,
               "safety_grid": 4_000, "random_rotation_points": 1_000, "route_seeds": 20}


@dataclass(frozen=True)
class PlannerConfig:
    """All settings of one planning run (paper §4.8 defaults).

    Attributes:
        population_size: NP, individuals in POP (paper: 80).
        generations: maximum number of generations (paper: 100).
        repository_size: capacity of the non-dominated repository REP (paper: 300).
        grid_divisions: divisions per objective of REP's adaptive grid (paper: 12).
        p_safety, p_shortest, p_mutation, p_smoothness, p_shortness, p_position_update:
            probability that each refiner operator is applied to an individual
            (paper: 0.5, 0.1, 0.5, 0.5, 0.5, 0.5).
        velocity_fraction: position-update velocity bound, as a fraction of the workspace
            extent per axis (paper: 0.01, i.e. ±1 %).
        safety_grid: cells per axis of the safety operator's grid (paper: 400 → 400 × 400).
        random_rotation_points: (min, max) rotation points of a random initial path (paper: 1..3).
        max_planning_time: wall-time budget in seconds, 0 = unlimited.
        max_shrink_steps: eq. (8) shrink steps before position update keeps the old point
            (the paper loops "until feasible"; the bound makes the loop terminate).
        seed_safest_path: put the clearance-grid Dijkstra path into the initial population
            (paper §4.8: yes).
        seed_shortest_path: put the visibility-graph shortest path into the initial
            population (paper §4.8: yes).
        safest_seed: how the safest initial path is built: ``"grid"`` (paper §4.8: Dijkstra on a
            clearance grid of 20 × 20 cells, refined until feasible) or ``"widest"`` (beyond the
            paper: the shortest path inside the free space eroded by the largest clearance
            that still joins start and goal, within about 2.5 % of the best clearance possible).
            Default ``"widest"``: ``benchmarks/bench_core.py --safest-seed grid`` shows the
            grid seed losing clearance and hypervolume (docs/performance.md).
        safety_bottleneck_only: beyond the paper — the safety operator refines only the
            segments that set the path's clearance instead of every segment (paper: every
            segment, False). Faster but a slightly lower hypervolume (``bench_core.py
            --bottleneck-only``, docs/performance.md), so off.
        safety: how the safety objective measures clearance: ``"path"`` (paper eq. 3: the
            minimum over the whole path) or ``"corridor"`` (beyond the paper: the minimum
            over the path's points farther than ``endpoint_zone`` from both start and goal;
            :mod:`.corridor`). The operators and the safest seed optimise the measure chosen.
        endpoint_zone: radius of the zones around start and goal that the corridor measure
            leaves out, map units (metres for ROS maps); at most a quarter of the start–goal
            distance is used.
        route_seeds: beyond the paper: how many shortest paths of other routes (homotopy
            classes) join the initial population, found by blocking the corridors of those
            found before (:func:`~.seeding.route_seeds`); 0 = none.
    """

    population_size: int = 80
    generations: int = 100
    repository_size: int = 300
    grid_divisions: int = 12
    p_safety: float = 0.5
    p_shortest: float = 0.1
    p_mutation: float = 0.5
    p_smoothness: float = 0.5
    p_shortness: float = 0.5
    p_position_update: float = 0.5
    velocity_fraction: float = 0.01
    safety_grid: int = 400
    random_rotation_points: tuple[int, int] = (1, 3)
    max_planning_time: float = 0.0
    max_shrink_steps: int = 20
    seed_safest_path: bool = True
    seed_shortest_path: bool = True
    safest_seed: str = "widest"
    safety_bottleneck_only: bool = False
    safety: str = "path"
    endpoint_zone: float = 1.0
    route_seeds: int = 2

    def operator_probabilities(self) -> tuple[float, ...]:
        """Probabilities of the six operators in §4.1 order (see ``OPERATOR_NAMES``)."""
        return tuple(getattr(self, "p_" + name) for name in OPERATOR_NAMES)

    def replace(self, **changes) -> "PlannerConfig":
        """Return a validated copy with ``changes`` applied."""
        return dataclasses.replace(self, **changes).validate()

    def validate(self) -> "PlannerConfig":
        """Check every field (sizes also against :data:`SIZE_LIMITS`); raise ``ConfigError``
        naming the first bad field and value."""
        if isinstance(self.route_seeds, bool) or not isinstance(self.route_seeds, int) \
                or not 0 <= self.route_seeds <= SIZE_LIMITS["route_seeds"]:
            raise ConfigError("route_seeds", self.route_seeds,
                              f"must be an integer in 0..{SIZE_LIMITS['route_seeds']}")
        for name in ("population_size", "generations", "repository_size", "grid_divisions",
                     "safety_grid", "max_shrink_steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(name, value, "must be an integer >= 1")
            if value > SIZE_LIMITS.get(name, value):
                raise ConfigError(name, value, f"must be at most {SIZE_LIMITS[name]:,}")
        for name in OPERATOR_NAMES:
            field = "p_" + name
            value = getattr(self, field)
            if not _is_real(value) or not 0.0 <= value <= 1.0:
                raise ConfigError(field, value, "must be a probability in [0, 1]")
        if not _is_real(self.velocity_fraction) or not 0.0 < self.velocity_fraction <= 1.0:
            raise ConfigError("velocity_fraction", self.velocity_fraction, "must be in (0, 1]")
        if not _is_real(self.max_planning_time) or self.max_planning_time < 0.0:
            raise ConfigError("max_planning_time", self.max_planning_time,
                              "must be a finite number of seconds >= 0 (0 = unlimited)")
        rp = self.random_rotation_points
        if (not isinstance(rp, tuple) or len(rp) != 2
                or not all(isinstance(v, int) and not isinstance(v, bool) for v in rp)
                or rp[0] < 0 or rp[1] < rp[0]):
            raise ConfigError("random_rotation_points", rp, "must be a pair (min, max) with 0 <= min <= max")
        if rp[1] > SIZE_LIMITS["random_rotation_points"]:
            raise ConfigError("random_rotation_points", rp,
                              f"max must be at most {SIZE_LIMITS['random_rotation_points']:,}")
        for name in ("seed_safest_path", "seed_shortest_path", "safety_bottleneck_only"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(name, getattr(self, name), "must be a bool")
        if self.safest_seed not in SAFEST_SEEDS:
            raise ConfigError("safest_seed", self.safest_seed, f"must be one of {SAFEST_SEEDS}")
        if self.safety not in SAFETY_MEASURES:
            raise ConfigError("safety", self.safety, f"must be one of {SAFETY_MEASURES}")
        if not _is_real(self.endpoint_zone) or self.endpoint_zone < 0:
            raise ConfigError("endpoint_zone", self.endpoint_zone,
                              "must be a finite distance >= 0 (map units)")
        return self


def _is_real(value) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))
