"""Compare the planning core of two checkouts on the same scenarios, robustly on a noisy VM.

This project's machine changes speed by tens of percent from one minute to the next, so two
timings taken minutes apart say little about a code change. Two ways around it:

* ``wall`` (default): the two checkouts run alternately, each in a fresh process doing seeds
  1..S of every scenario, for R rounds; printed per scenario: the median wall time of each and
  the median of the per-round ratios (new / base), whose drift the alternation cancels.
* ``instructions``: CPU instructions that callgrind counts for generations 2..31 of one
  seeded run (the difference of a 31- and a 1-generation run, so imports and seeding cancel):
  deterministic, independent of the machine's load; needs Debian's ``valgrind``
  (~1.5 min per checkout and scenario). With ``--stage seeding``: the seeding and the first
  generation of a run on a freshly loaded map (a 1-generation run minus loading the map),
  i.e. what a first plan costs beyond the map's preparation by ``load_map``.

    .venv/bin/python benchmarks/compare_core.py BASE_DIR [NEW_DIR] [--mode wall|instructions]
        [--scenarios potholes-E,potholes-B,potholes-C] [--rounds 3] [--seeds 3]
        [--stage generations|seeding] [--safety path|corridor] [--base-python PY]

Scenarios: those of ``benchmarks/scenarios.py``, the real-map cases of ``bench_realmaps.py``
included (``depot-3``: its case 3 on nav2's depot, robot radius 0.2 m), and ``random-N``,
paper_eval's scaling world with N random obstacles.

BASE_DIR and NEW_DIR are checkouts of this repository (``git worktree add /tmp/base REV``);
NEW_DIR defaults to this one. Both run with this environment's Python and packages, unless
``--base-python`` names another interpreter (with the core's dependencies installed) for the
base: ``compare_core.py . --base-python OTHER_VENV/bin/python`` compares two interpreters on
the same code.
"""
from __future__ import annotations

import argparse
import json
import re
import shutil
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MAPS = REPO.parent / "shared" / "maps"

_TIMED = r'''
import json, sys, time
sys.path.insert(0, {root!r})
from benchmarks.scenarios import load_scenario
from moea_planner.core import PlannerConfig, plan
config = PlannerConfig(safety={safety!r})
out = {{}}
for name in {names!r}:
    sc = load_scenario(name, {maps!r})
    plan(sc.world, sc.start, sc.goal, config, rng=0)   # warm: caches on the World
    out[name] = []
    for seed in range(1, {seeds} + 1):
        t0 = time.perf_counter()
        plan(sc.world, sc.start, sc.goal, config, rng=seed)
        out[name].append(time.perf_counter() - t0)
print(json.dumps(out))
'''

_COUNTED = r'''
import sys
sys.path.insert(0, {root!r})
from benchmarks.scenarios import load_scenario
from moea_planner.core import PlannerConfig, plan
sc = load_scenario({name!r}, {maps!r})
if {generations}:
    plan(sc.world, sc.start, sc.goal, PlannerConfig(generations={generations}, safety={safety!r}),
         rng=1)
'''


def wall(base: Path, new: Path, names: list[str], rounds: int, seeds: int, maps: str,
         base_python: str, safety: str = "path") -> None:
    times = {label: {n: [] for n in names} for label in ("base", "new")}
    for _ in range(rounds):
        for label, root, python in (("base", base, base_python), ("new", new, sys.executable)):
            code = _TIMED.format(root=str(root), names=names, maps=maps, seeds=seeds,
                                 safety=safety)
            out = subprocess.run([python, "-c", code], capture_output=True, text=True,
                                 cwd=root, check=True)
            for name, ts in json.loads(out.stdout.splitlines()[-1]).items():
                times[label][name] += ts
    print(f"{'scenario':<16}{'base s':>9}{'new s':>9}{'ratio':>8}  (median of paired ratios; min-max)")
    for n in names:
        b, w = times["base"][n], times["new"][n]
        pairs = [x / y for x, y in zip(w, b)]
        print(f"{n:<16}{statistics.median(b):>9.3f}{statistics.median(w):>9.3f}"
              f"{statistics.median(pairs):>8.3f}  ({min(pairs):.3f}-{max(pairs):.3f})")


class RunFailed(RuntimeError):
    """A counted run exited with an error (its last message line says why)."""


#: Generations of the two counted runs whose difference each ``--stage`` reports (0: the
#: map is loaded, nothing planned).
STAGES = {"generations": (31, 1), "seeding": (1, 0)}
STAGE_LABELS = {"generations": "generations 2-31", "seeding": "seeding + generation 1"}


def instructions(root: Path, name: str, maps: str, python: str, stage: str = "generations",
                 safety: str = "path") -> float:
    """Millions of instructions of ``stage`` (:data:`STAGES`) for seed 1 on scenario ``name``
    with the ``safety`` measure."""
    counts = []
    for generations in STAGES[stage]:
        code = _COUNTED.format(root=str(root), name=name, maps=maps, generations=generations,
                               safety=safety)
        out = subprocess.run(["valgrind", "--tool=callgrind", "--trace-children=yes",
                              "--callgrind-out-file=/dev/null", python, "-c", code],
                             capture_output=True, text=True, cwd=root)
        if out.returncode != 0:
            lines = [line for line in out.stderr.splitlines() if line and not line.startswith("==")]
            raise RunFailed(f"{name} in {root} failed: {lines[-1] if lines else 'no message'}")
        counts.append(int(re.findall(r"Collected : (\d+)", out.stderr)[-1]))
    return (counts[0] - counts[1]) / 1e6


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("base", type=Path)
    p.add_argument("new", type=Path, nargs="?", default=REPO)
    p.add_argument("--mode", choices=("wall", "instructions"), default="wall")
    p.add_argument("--scenarios", default="potholes-E,potholes-B,potholes-C")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--stage", choices=tuple(STAGES), default="generations",
                   help="what --mode instructions counts (default: generations 2-31)")
    p.add_argument("--safety", choices=("path", "corridor"), default="path",
                   help="the safety measure of every run (default: path, the paper's; the "
                        "node's and CLI's default is corridor)")
    p.add_argument("--maps-dir", default=str(MAPS))
    p.add_argument("--base-python", default=sys.executable,
                   help="interpreter for the base runs (default: this one)")
    args = p.parse_args(argv)
    names = args.scenarios.split(",")
    for root in (args.base, args.new):
        if not (root / "moea_planner" / "core").is_dir():
            p.error(f"{root} is not a checkout of this repository (no moea_planner/core)")
    if args.mode == "wall":
        wall(args.base.resolve(), args.new.resolve(), names, args.rounds, args.seeds, args.maps_dir,
             args.base_python, args.safety)
        return 0
    if shutil.which("valgrind") is None:
        p.error("--mode instructions needs valgrind (Debian package 'valgrind')")
    print(f"{'scenario':<16}{'base M':>9}{'new M':>9}{'ratio':>8}  "
          f"(instructions, {STAGE_LABELS[args.stage]}, seed 1, {args.safety} safety)")
    with ThreadPoolExecutor(2) as pool:       # counts do not depend on the load: run both at once
        for n in names:
            try:
                b, w = pool.map(lambda job: instructions(job[0].resolve(), n, args.maps_dir, job[1],
                                                         args.stage, args.safety),
                                ((args.base, args.base_python), (args.new, sys.executable)))
            except RunFailed as exc:
                print(f"compare_core: {exc}", file=sys.stderr)
                return 1
            print(f"{n:<16}{b:>9.0f}{w:>9.0f}{w / b:>8.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
