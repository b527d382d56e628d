"""Fuzzing, long mode: many random hostile worlds through ``plan``, each call judged by the
oracle of ``test/fuzz_cases.py`` (the generator and oracle that ``test/test_fuzz.py`` runs
under hypothesis; here without shrinking).

Case i draws its knobs and everything else from ``numpy.random.default_rng([seed, i])``, so
``--only i`` replays one case and prints it as a few lines of Python. Cases run one at a time
in a worker process; one that does not answer within ``--timeout`` seconds is counted as a
hang, the worker is killed and a fresh one takes the next case.

    python benchmarks/fuzz.py [--cases 10000] [--seed 0] [--markdown] [--timeout 60]
    python benchmarks/fuzz.py --seed 0 --only 1234      # replay case 1234

Prints a tally: cases, results, each typed error kind, the cases with an oracle failure and
which reproduced bug each has the signature of (``fuzz_cases.known_bug``; "unexplained" when
none), the failed rules (with the first few reproductions on stderr), tolerated notes, the
slowest case, the longest gap between two cancel polls, total time. Exit status 1 when a
failure is unexplained.
"""
from __future__ import annotations

import argparse
import collections
import multiprocessing as mp
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "test"))

import numpy as np  # noqa: E402

from fuzz_cases import (Outcome, core_fingerprint, draw_knobs, known_bug,  # noqa: E402
                        make_case, reproduction, run_case)


def case_at(seed: int, index: int):
    """Case ``index`` of the run with ``seed``."""
    rng = np.random.default_rng([seed, index])
    return make_case(draw_knobs(rng), rng)


def _worker(conn, seed: int) -> None:
    while True:
        index = conn.recv()
        if index is None:
            return
        try:
            case = case_at(seed, index)
            outcome = run_case(case, timeout=None)
            outcome.bug = known_bug(case, outcome) if outcome.failures else None
        except Exception as exc:           # the generator or oracle itself broke: report it
            outcome = Outcome(f"harness:{type(exc).__name__}", [f"harness: {exc!r}"])
        conn.send(outcome)


class Runner:
    """One worker process at a time; a case that does not answer in time kills it."""

    def __init__(self, seed: int, timeout: float):
        self.seed, self.timeout = seed, timeout
        self.ctx = mp.get_context("fork")
        self.proc = None

    def _spawn(self) -> None:
        self.conn, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_worker, args=(child, self.seed), daemon=True)
        self.proc.start()

    def run(self, index: int) -> Outcome:
        if self.proc is None or not self.proc.is_alive():
            self._spawn()
        t0 = time.perf_counter()
        self.conn.send(index)
        if self.conn.poll(self.timeout):
            try:
                return self.conn.recv()
            except EOFError:            # the worker died (a segfault in GEOS, say)
                self.proc.join()
                code, self.proc = self.proc.exitcode, None
                return Outcome("crash", [f"crash: the worker died (exit code {code})"],
                               seconds=time.perf_counter() - t0)
        self.proc.kill()
        self.proc.join()
        self.proc = None
        return Outcome("timeout", [f"timeout: no answer after {self.timeout:g} s"],
                       seconds=time.perf_counter() - t0)

    def close(self) -> None:
        if self.proc is not None and self.proc.is_alive():
            self.conn.send(None)
            self.proc.join(5)


def _git_state() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, text=True,
                              capture_output=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "moea_planner/core"], cwd=REPO,
                               text=True, capture_output=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + (" + uncommitted core changes" if dirty else "")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds before a case counts as a hang")
    ap.add_argument("--markdown", action="store_true", help="print the tally as Markdown tables")
    ap.add_argument("--only", type=int, help="replay this case index and print it")
    ap.add_argument("--show", type=int, default=3, help="reproductions to print per failure rule")
    ap.add_argument("--progress", type=int, default=500,
                    help="progress line on stderr every N cases (0: none)")
    args = ap.parse_args(argv)

    if args.only is not None:
        case = case_at(args.seed, args.only)
        print(reproduction(case))
        print(f"# knobs: {case.knobs}")
        outcome = run_case(case, timeout=args.timeout)
        print(f"# outcome: {outcome.kind} {outcome.message[:200]!r} in {outcome.seconds:.2f} s")
        for line in outcome.failures + outcome.notes:
            print(f"#   {line[:500]}")
        if outcome.failures:
            print(f"# put down to: {known_bug(case, outcome) or 'no reproduced bug (unexplained)'}")
        return 1 if outcome.failures else 0

    kinds = collections.Counter()
    rules = collections.Counter()
    notes = collections.Counter()
    stops = collections.Counter()
    examples: dict[str, list[int]] = collections.defaultdict(list)
    slowest = (0.0, -1)
    gap = (0.0, -1)
    rounding = (0.0, -1)        # deepest tolerated rounding-level violation, in units of tol
    failed_cases = 0
    bugs = collections.Counter()            # failing cases by reproduced bug (None: unexplained)
    runner = Runner(args.seed, args.timeout)
    load0 = os.getloadavg()[0]
    source0 = core_fingerprint()
    t0 = time.perf_counter()
    try:
        for i in range(args.cases):
            out = runner.run(i)
            kinds[out.kind] += 1
            if out.stop_reason:
                stops[out.stop_reason] += 1
            for rule in sorted({f.split(":")[0] for f in out.failures}):
                rules[rule] += 1
                examples[rule].append(i)
            failed_cases += bool(out.failures)
            if out.failures:
                bug = out.bug or "unexplained (no reproduced bug matches)"
                bugs[bug] += 1
                examples[bug].append(i)
            for note in sorted({n.split(":")[0] for n in out.notes}):
                notes[note] += 1
                examples[note].append(i)
            for n_ in out.notes:
                if n_.startswith("rounding"):
                    rounding = max(rounding, (float(n_.split()[1]), i))
            slowest = max(slowest, (out.seconds, i))
            gap = max(gap, (out.max_poll_gap, i))
            if args.progress and (i + 1) % args.progress == 0:
                print(f"[fuzz] {i + 1}/{args.cases} cases, {failed_cases} failing, "
                      f"{time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    finally:
        runner.close()
    total = time.perf_counter() - t0

    n = args.cases
    errors = {k: v for k, v in kinds.items() if k not in ("result", "trivial")}
    source = core_fingerprint()
    if source != source0:           # the workers kept the code they were forked with
        source = f"{source0}, CHANGED to {source} during the run"
    header = (f"seed {args.seed}, {n} cases, core {_git_state()} (source {source}), "
              f"Python {platform.python_version()}, {os.cpu_count()} CPUs, load average "
              f"{load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end")
    if args.markdown:
        print(f"{header}\n")
        print("| outcome | cases |\n|---|---|")
        print(f"| path set returned | {kinds['result']} |")
        print(f"| trivial (start == goal) | {kinds['trivial']} |")
        for k, v in sorted(errors.items(), key=lambda kv: -kv[1]):
            print(f"| `{k}` | {v} |")
        print(f"| **cases with an oracle failure** | **{failed_cases}** |\n")
        if bugs:
            print("| failing cases put down to | cases | first cases |\n|---|---|---|")
            for r, v in bugs.most_common():
                print(f"| {r} | {v} | {', '.join(map(str, examples[r][:5]))} |")
            print()
        if rules:
            print("| oracle rule failed | cases | first cases |\n|---|---|---|")
            for r, v in rules.most_common():
                print(f"| {r} | {v} | {', '.join(map(str, examples[r][:5]))} |")
            print()
        if notes:
            print("| tolerated note | cases | first cases |\n|---|---|---|")
            for r, v in notes.most_common():
                print(f"| {r} | {v} | {', '.join(map(str, examples[r][:5]))} |")
            print()
        print("| timing | value |\n|---|---|")
        print(f"| total | {total:.0f} s ({1000 * total / max(n, 1):.0f} ms per case) |")
        print(f"| slowest case | {slowest[0]:.2f} s (case {slowest[1]}) |")
        print(f"| longest gap between cancel polls | {gap[0]:.2f} s (case {gap[1]}) |")
        print("| deepest tolerated rounding | " + (f"{rounding[0]:.3g} tol (case {rounding[1]}) |"
                                                 if rounding[1] >= 0 else "none |"))
        reasons = ", ".join(f"{k} {v}" for k, v in stops.most_common())
        print(f"| stop reasons of the returned sets | {reasons} |")
    else:
        print(header)
        print(f"results {kinds['result']}, trivial {kinds['trivial']}")
        for k, v in sorted(errors.items(), key=lambda kv: -kv[1]):
            print(f"  {k}: {v}")
        print(f"cases with an oracle failure: {failed_cases}")
        for r, v in bugs.most_common():
            print(f"  put down to {r}: {v} (cases {examples[r][:10]})")
        print("failed rules:")
        for r, v in rules.most_common():
            print(f"  {r}: {v} (cases {examples[r][:10]})")
        print("tolerated notes: " + (", ".join(f"{k} {v} (cases {examples[k][:5]})"
                                               for k, v in notes.most_common()) or "none"))
        print(f"stop reasons: {dict(stops)}")
        print(f"slowest case {slowest[0]:.2f} s (case {slowest[1]}); longest cancel-poll gap "
              f"{gap[0]:.2f} s (case {gap[1]}); deepest tolerated rounding {rounding[0]:.3g} tol "
              f"(case {rounding[1]}); total {total:.0f} s")
    for r in rules:
        for i in examples[r][:args.show]:
            case = case_at(args.seed, i)
            print(f"\n# --- {r}: case {i} (replay: python benchmarks/fuzz.py --seed {args.seed} --only {i})",
                  file=sys.stderr)
            print(reproduction(case), file=sys.stderr)
    return 1 if bugs.get("unexplained (no reproduced bug matches)") else 0


if __name__ == "__main__":
    sys.exit(main())
