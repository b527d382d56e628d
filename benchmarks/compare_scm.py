"""Set coverage of two checkouts' planners against the *same* NSGA-II fronts.

``paper_eval`` stops NSGA-II at the evaluation count of the moea_planner run with the same
seed, so when the planner changes, NSGA-II's fronts change too (a few evaluations more or
less end it a generation earlier or later), and scm(moea_planner, NSGA-II) moves with both.
This script holds NSGA-II fixed: every run r of every paper scenario runs NSGA-II once, with
``--evaluations`` evaluations and paper_eval's generator for (scenario, r), and the planner of
each checkout with its paper_eval generator; printed per scenario: the mean scm(planner,
NSGA-II) and scm(NSGA-II, planner) of each checkout over the runs, and on how many runs the
new checkout covers more of NSGA-II's front than the base, or less.

    .venv/bin/python benchmarks/compare_scm.py BASE_DIR [NEW_DIR] [--runs 30]
        [--evaluations 20880] [--maps-dir DIR]

BASE_DIR and NEW_DIR are checkouts of this repository (``git worktree add /tmp/base REV``);
NEW_DIR defaults to this one; both run with this environment's Python, the two planners in
parallel (one process each), then NSGA-II from NEW_DIR. 30 runs take ~20 min on the
project's 2-core machine.
"""
from __future__ import annotations

import argparse
import pickle
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

#: Run in a checkout's own process (so that its planner is imported): the final objectives of
#: every (scenario, run), pickled to OUT.
_RUNS = r'''
import pickle, sys
sys.path.insert(0, {root!r})
import numpy as np
from benchmarks.runner import RunSettings, get_scenario, planner_config, run_generators
from benchmarks.scenarios import SCENARIO_NAMES
from moea_planner.core import plan
settings = RunSettings(maps_dir={maps!r})
fronts = {{}}
for name in SCENARIO_NAMES:
    sc = get_scenario(name, settings.maps_dir)
    for r in range({runs}):
        g = run_generators(settings, name, r)
        if {nsga2!r}:
            from benchmarks.baselines.nsga2 import nsga2
            res = nsga2(sc.world, sc.start, sc.goal, evaluations={evaluations}, rng=g["nsga2"],
                        population_size=settings.population, n_waypoints=settings.n_waypoints)
        else:
            res = plan(sc.world, sc.start, sc.goal, planner_config(settings),
                       rng=g["moea_planner"])
        fronts[name, r] = np.asarray(res.objectives, dtype=float).reshape(-1, 3)
pickle.dump(fronts, open({out!r}, "wb"))
'''


def _fronts(root: Path, out: Path, runs: int, maps: str | None, nsga2: bool,
            evaluations: int) -> dict:
    code = _RUNS.format(root=str(root), maps=maps, runs=runs, nsga2=nsga2,
                        evaluations=evaluations, out=str(out))
    done = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True)
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        raise SystemExit(f"runs in {root} failed: {lines[-1] if lines else 'no message'}")
    with open(out, "rb") as f:
        return pickle.load(f)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("base", type=Path)
    p.add_argument("new", type=Path, nargs="?", default=REPO)
    p.add_argument("--runs", type=int, default=30)
    p.add_argument("--evaluations", type=int, default=20880,
                   help="NSGA-II's evaluations per run (paper_eval's runs use about 20 880)")
    p.add_argument("--maps-dir", default=None, help="folder holding potholes.txt")
    args = p.parse_args(argv)
    for root in (args.base, args.new):
        if not (root / "benchmarks" / "runner.py").is_file():
            p.error(f"{root} is not a checkout of this repository (no benchmarks/runner.py)")
    if args.runs < 1 or args.evaluations < 80:
        p.error("--runs must be >= 1 and --evaluations >= 80 (one NSGA-II population)")
    sys.path.insert(0, str(REPO))
    from benchmarks.metrics import set_coverage
    from benchmarks.scenarios import SCENARIO_NAMES

    with tempfile.TemporaryDirectory() as tmp:
        jobs = [(args.base.resolve(), Path(tmp) / "base.pkl"), (args.new.resolve(), Path(tmp) / "new.pkl")]
        with ThreadPoolExecutor(2) as pool:
            base, new = pool.map(lambda job: _fronts(job[0], job[1], args.runs, args.maps_dir,
                                                     False, args.evaluations), jobs)
        nsga = _fronts(args.new.resolve(), Path(tmp) / "nsga2.pkl", args.runs, args.maps_dir,
                       True, args.evaluations)
    print(f"NSGA-II: {args.evaluations} evaluations per run, the same fronts for both; "
          f"{args.runs} runs per scenario")
    print(f"{'scenario':<16}{'scm(base,N)':>12}{'scm(new,N)':>11}{'new>base':>9}{'new<base':>9}"
          f"{'scm(N,base)':>12}{'scm(N,new)':>11}")
    means = []
    for name in SCENARIO_NAMES:
        runs = [r for r in range(args.runs) if len(nsga[name, r])]
        cover = np.array([[set_coverage(f[name, r], nsga[name, r]) for r in runs] for f in (base, new)])
        covered = np.array([[set_coverage(nsga[name, r], f[name, r]) for r in runs] for f in (base, new)])
        means.append([*cover.mean(axis=1), *covered.mean(axis=1)])
        print(f"{name:<16}{cover[0].mean():>12.4f}{cover[1].mean():>11.4f}"
              f"{int(np.sum(cover[1] > cover[0])):>9}{int(np.sum(cover[1] < cover[0])):>9}"
              f"{covered[0].mean():>12.4f}{covered[1].mean():>11.4f}")
    m = np.mean(means, axis=0)
    print(f"{'average':<16}{m[0]:>12.4f}{m[1]:>11.4f}{'':>18}{m[2]:>12.4f}{m[3]:>11.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
