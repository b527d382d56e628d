"""Speed and scaling studies, run sequentially in one process (no competing load).

* :func:`equal_evaluations`: wall time of moea_planner and of NSGA-II given exactly the same
  number of evaluations (and of the MOPSO with its own budget), per scenario;
* :func:`obstacle_scaling`: time of one full moea_planner run (and of NSGA-II at equal
  evaluations) against the number of random convex obstacles in a fixed square;
* :func:`budget_scaling`: time of one moea_planner run against population × generations.

Every function returns plain lists of dicts (JSON-ready), times in seconds; each row also
records the 1-minute load average after the measurement, so that competing load from other
processes on the machine would show.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence

import numpy as np

from moea_planner.core import PlannerConfig, plan

from .baselines.mopso import MopsoConfig, mopso
from .baselines.nsga2 import nsga2
from .runner import RunSettings, get_scenario, planner_config
from .scenarios import random_obstacle_world, scaling_generators

Log = Callable[[str], None]


def _quiet(_: str) -> None:
    pass


def equal_evaluations(settings: RunSettings, scenarios: Sequence[str], repeats: int,
                      log: Log = _quiet) -> list[dict]:
    """Time moea_planner, NSGA-II (same evaluations) and MOPSO; ``repeats`` seeds per scenario."""
    rows = []
    for name in scenarios:
        sc = get_scenario(name, settings.maps_dir)
        for rep in range(repeats):
            ss = np.random.SeedSequence([settings.seed, 7_000 + rep])
            g_moea, g_nsga, g_pso = (np.random.default_rng(c) for c in ss.spawn(3))
            t = time.perf_counter()
            res = plan(sc.world, sc.start, sc.goal, planner_config(settings), rng=g_moea)
            t_moea = time.perf_counter() - t
            t = time.perf_counter()
            r_n = nsga2(sc.world, sc.start, sc.goal, evaluations=max(res.evaluations, settings.population),
                        rng=g_nsga, population_size=settings.population,
                        n_waypoints=settings.n_waypoints)
            t_nsga = time.perf_counter() - t
            t = time.perf_counter()
            r_p = mopso(sc.world, sc.start, sc.goal,
                        MopsoConfig(swarm_size=settings.population,
                                    iterations=settings.generations,
                                    n_waypoints=settings.n_waypoints), rng=g_pso)
            t_pso = time.perf_counter() - t
            rows.append({"scenario": name, "repeat": rep,
                         "moea_planner_s": t_moea, "moea_planner_evaluations": res.evaluations,
                         "moea_planner_seed_s": res.seed_time_s,
                         "nsga2_s": t_nsga, "nsga2_evaluations": r_n.evaluations,
                         "mopso_s": t_pso, "mopso_evaluations": r_p.evaluations,
                         "ratio_moea_nsga2": t_moea / t_nsga,
                         "load_average_1min": os.getloadavg()[0]})
            log(f"timing {name} #{rep}: moea {t_moea:.2f}s ({res.evaluations} ev), "
                f"nsga2 {t_nsga:.2f}s ({r_n.evaluations} ev), mopso {t_pso:.2f}s")
    return rows


def obstacle_scaling(settings: RunSettings, counts: Sequence[int], *, with_nsga2: bool = True,
                     log: Log = _quiet) -> list[dict]:
    """One moea_planner run per obstacle count on a seeded random world (and NSGA-II alike)."""
    rows = []
    for n in counts:
        g_world, g_moea, g_nsga = scaling_generators(settings.seed, n)
        world, start, goal = random_obstacle_world(int(n), g_world)
        t = time.perf_counter()
        res = plan(world, start, goal, planner_config(settings), rng=g_moea)
        t_moea = time.perf_counter() - t
        row = {"obstacles": int(n), "free_fraction": float(world.free.area / np.prod(world.extent)),
               "moea_planner_s": t_moea, "moea_planner_seed_s": res.seed_time_s,
               "moea_planner_evaluations": res.evaluations, "pareto_size": len(res.paths),
               "load_average_1min": os.getloadavg()[0]}
        if with_nsga2:
            t = time.perf_counter()
            r = nsga2(world, start, goal, evaluations=max(res.evaluations, settings.population),
                      rng=g_nsga, population_size=settings.population,
                      n_waypoints=settings.n_waypoints)
            row["nsga2_s"] = time.perf_counter() - t
            row["nsga2_feasible"] = len(r)
        rows.append(row)
        log(f"obstacles {n}: moea {t_moea:.2f}s (seeding {res.seed_time_s:.2f}s)"
            + (f", nsga2 {row['nsga2_s']:.2f}s" if with_nsga2 else ""))
    return rows


def budget_scaling(settings: RunSettings, scenario: str, populations: Sequence[int],
                   generations: Sequence[int], log: Log = _quiet) -> list[dict]:
    """One moea_planner run per (population, generations) pair on ``scenario``."""
    sc = get_scenario(scenario, settings.maps_dir)
    rows = []
    for pop in populations:
        for gen in generations:
            rng = np.random.default_rng(np.random.SeedSequence([settings.seed, 11_000, pop, gen]))
            cfg = PlannerConfig().replace(population_size=int(pop), generations=int(gen))
            t = time.perf_counter()
            res = plan(sc.world, sc.start, sc.goal, cfg, rng=rng)
            elapsed = time.perf_counter() - t
            rows.append({"scenario": scenario, "population": int(pop), "generations": int(gen),
                         "moea_planner_s": elapsed, "moea_planner_seed_s": res.seed_time_s,
                         "evaluations": res.evaluations, "pareto_size": len(res.paths),
                         "load_average_1min": os.getloadavg()[0]})
            log(f"budget {pop}x{gen}: {elapsed:.2f}s, {res.evaluations} evaluations")
    return rows
