"""One seeded run of every algorithm on one scenario (the unit of work of ``paper_eval``).

A run ``r`` of scenario ``s`` derives three independent generators from
``numpy.random.SeedSequence([seed, index of s, r])`` (spawned children, one per algorithm), so
a run's result does not depend on which worker process executes it or in which order.
NSGA-II gets exactly the number of evaluations the moea_planner run of the same (s, r) used.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from moea_planner.core import PlannerConfig, plan

from .baselines.mopso import MopsoConfig, mopso
from .baselines.nsga2 import nsga2
from .scenarios import PAPER_EVAL_SEED, SCENARIO_NAMES, Scenario, load_scenario

#: Algorithm keys, in report order, and their display names.
ALGORITHMS = ("moea_planner", "mopso", "nsga2")
DISPLAY = {"moea_planner": "moea_planner", "mopso": "MOPSO", "nsga2": "NSGA-II"}


@dataclass(frozen=True)
class RunSettings:
    """What every run of one evaluation uses.

    Attributes:
        seed: base seed of the whole evaluation.
        generations: moea_planner generations (paper: 100) — also the MOPSO iterations.
        population: moea_planner population, MOPSO swarm and NSGA-II population (paper: 80).
        n_waypoints: k of the baselines' fixed-length encoding.
        maps_dir: folder holding potholes.txt (None: the default lookup).
    """

    seed: int = PAPER_EVAL_SEED
    generations: int = 100
    population: int = 80
    n_waypoints: int = 5
    maps_dir: str | None = None


_SCENARIOS: dict[tuple[str, str | None], Scenario] = {}


def get_scenario(name: str, maps_dir: str | None) -> Scenario:
    """Load a scenario once per process."""
    key = (name, maps_dir)
    if key not in _SCENARIOS:
        _SCENARIOS[key] = load_scenario(name, maps_dir)
    return _SCENARIOS[key]


def run_generators(settings: RunSettings, scenario: str, run: int) -> dict[str, np.random.Generator]:
    """The three generators of run ``run`` of ``scenario``, keyed by algorithm."""
    ss = np.random.SeedSequence([settings.seed, SCENARIO_NAMES.index(scenario), run])
    return {alg: np.random.default_rng(child) for alg, child in zip(ALGORITHMS, ss.spawn(3))}


def planner_config(settings: RunSettings) -> PlannerConfig:
    """moea_planner's configuration: the paper's, with population/generations from settings."""
    return PlannerConfig().replace(population_size=settings.population,
                                   generations=settings.generations)


def run_one(settings: RunSettings, scenario: str, run: int) -> dict:
    """Run moea_planner, NSGA-II (equal evaluations) and MOPSO once on ``scenario``.

    Returns a dict ``{"scenario", "run", "algorithms": {alg: {"objectives": (M, 3) array,
    "paths": list of (N, 2) arrays, "evaluations": int, "elapsed_s": float}}}``.
    """
    sc = get_scenario(scenario, settings.maps_dir)
    gens = run_generators(settings, scenario, run)
    out = {}
    res = plan(sc.world, sc.start, sc.goal, planner_config(settings), rng=gens["moea_planner"])
    out["moea_planner"] = _pack(res.objectives, res.paths, res.evaluations, res.elapsed_s)
    budget = max(int(res.evaluations), settings.population)
    r = nsga2(sc.world, sc.start, sc.goal, evaluations=budget, rng=gens["nsga2"],
              population_size=settings.population, n_waypoints=settings.n_waypoints)
    out["nsga2"] = _pack(r.objectives, r.paths, r.evaluations, r.elapsed_s)
    cfg = MopsoConfig(swarm_size=settings.population, iterations=settings.generations,
                      n_waypoints=settings.n_waypoints)
    r = mopso(sc.world, sc.start, sc.goal, cfg, rng=gens["mopso"])
    out["mopso"] = _pack(r.objectives, r.paths, r.evaluations, r.elapsed_s)
    return {"scenario": scenario, "run": run, "algorithms": out}


def _pack(objectives, paths, evaluations, elapsed_s) -> dict:
    return {"objectives": np.asarray(objectives, dtype=float).reshape(-1, 3),
            "paths": [np.asarray(p, dtype=float) for p in paths],
            "evaluations": int(evaluations), "elapsed_s": float(elapsed_s)}
