"""``moea_plan``: offline planning on a map file, printing the Pareto set, writing JSON / a figure.

The console script (and ``python -m moea_planner``) is CLI glue only: it turns flags into a
:class:`~moea_planner.core.PlannerConfig`, runs :func:`~moea_planner.core.plan` once and maps
the core's typed errors to exit codes in one place (:func:`main`), as STYLE.md §4 asks:

* 0 — planned (also when stopped by ``--max-time``);
* 2 — bad input: unreadable map, a bad flag value, start/goal outside or inside an obstacle,
  an output path that would overwrite the map;
* 3 — no collision-free path joins start and goal;
* 130 — interrupted with Ctrl-C (a first Ctrl-C during planning stops it after the current
  generation and still prints/writes the partial result).

Errors are one line ``moea_plan: error: ...`` on stderr, map warnings
``moea_plan: warning: ...``; stdout carries only the result.
"""
from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass
import json
import math
import os
import shutil
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TextIO

import numpy as np
import yaml

from .core import (
    OBJECTIVE_NAMES,
    ConfigError,
    EndpointError,
    MapWarning,
    NoValidPathError,
    PlannerConfig,
    PlannerError,
    PlanResult,
    Progress,
    plan,
)
from .core.config import SAFETY_MEASURES, TOOL_SAFETY
from .core.selection import extremes, parse_preference, representative
from .maps import load_map

PROG = "moea_plan"
EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_NO_PATH = 3
EXIT_INTERRUPTED = 130

#: PlannerConfig field -> the flag that sets it, so a ConfigError names what the user typed.
_FLAG_OF_FIELD = {
    "population_size": "--population",
    "generations": "--generations",
    "max_planning_time": "--max-time",
    "safety": "--safety",
    "endpoint_zone": "--endpoint-zone",
}

#: Paths the table shows besides the selected one and the alternatives (without --all).
TABLE_ROWS = 12

_EPILOG = """\
output:
  stdout gets the Pareto set as a table sorted by length (index, length, safety, smoothness,
  number of points, route; '*' marks the path --select picks, '+' each route's alternative)
  and then one summary line (set size, routes, the selected index, generations, stop reason,
  elapsed time, seed). Without --all the table shows the selected path, the alternatives and
  about a dozen representative paths (the extremes, then those adding most hypervolume);
  --all shows every path. With --quiet only the summary line is printed and no progress is
  shown; warnings and errors still go to stderr. The --json file lists every path in the
  same order, so its indices ("best", "selected", "alternatives") match the table.

preferences (--select):
  knee (the best compromise of paper section 5), shortest, safest, smoothest,
  weights:a,b,c (normalised weighted sum), min-clearance:X (the shortest path with clearance
  >= X; the safest if none), max-length:X (the safest path no longer than X; the shortest if
  none).

progress:
  a run that lasts more than about a second reports its progress on stderr (one updating line
  on a terminal, else a line per second); quick runs print nothing on stderr.

exit status:
  0 planned, 2 bad input (unreadable map, bad flag value, start/goal outside the map or in an
  obstacle), 3 no collision-free path exists, 130 interrupted (the first Ctrl-C stops the
  optimisation after the current generation and still reports the paths found so far).
"""


class CliError(Exception):
    """A problem with the user's input; ``main`` prints it as one line and exits with ``code``."""

    def __init__(self, message: str, code: int = EXIT_BAD_INPUT):
        super().__init__(message)
        self.code = code


class _ArgumentParser(argparse.ArgumentParser):
    """argparse that raises instead of printing usage and exiting, so errors stay one line."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise CliError(f"{message} (see {PROG} --help)")


# --------------------------------------------------------------------------- argument types
def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _non_negative_float(text: str) -> float:
    value = _finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def _seed(text: str) -> int:
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The ``moea_plan`` argument parser (its errors raise :class:`CliError`)."""
    defaults = PlannerConfig()
    p = _ArgumentParser(
        prog=PROG,
        description="Plan the Pareto set of collision-free paths (length, safety, smoothness)\n"
                    "on a map with the multi-objective evolutionary algorithm of Xue & Sun\n"
                    "(Appl. Sci. 2018).",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("map", metavar="MAP",
                   help="map file: polygon YAML/JSON, CTU IMR text map, or ROS map_server YAML")
    p.add_argument("--start", nargs=2, type=_finite_float, metavar=("X", "Y"),
                   help="start point, map units (default: the map's start)")
    p.add_argument("--goal", nargs=2, type=_finite_float, metavar=("X", "Y"),
                   help="goal point, map units (default: the map's goal)")
    p.add_argument("--seed", type=_seed, metavar="N",
                   help="random seed >= 0; without it a seed is drawn from the OS and reported, "
                        "so any run can be repeated")
    p.add_argument("--population", type=_integer, metavar="N",
                   help=f"population size (default {defaults.population_size})")
    p.add_argument("--generations", type=_integer, metavar="N",
                   help=f"maximum number of generations (default {defaults.generations})")
    p.add_argument("--robot-radius", type=_non_negative_float, metavar="R",
                   help="inflate obstacles by R map units (default: the map's, else 0)")
    p.add_argument("--max-time", type=_non_negative_float, metavar="S",
                   help="wall-time budget in seconds, 0 = unlimited (default 0), checked "
                        "between and inside generations and during the seeding; the paths "
                        "found so far are reported")
    p.add_argument("--safety", choices=SAFETY_MEASURES, default=TOOL_SAFETY,
                   help="how safety measures clearance: 'path' = the paper's minimum over the "
                        "whole path, 'corridor' = the minimum over the points farther than "
                        f"--endpoint-zone from start and goal (default {TOOL_SAFETY})")
    p.add_argument("--endpoint-zone", type=_non_negative_float, metavar="Z",
                   help=f"radius around start and goal that corridor safety leaves out, map "
                        f"units (default {defaults.endpoint_zone:g}; at most a quarter of the "
                        "start-goal distance is used)")
    p.add_argument("--select", default="knee", metavar="PREF",
                   help="which path to pick: knee (default), shortest, safest, smoothest, "
                        "weights:a,b,c, min-clearance:X, max-length:X (see below)")
    p.add_argument("--alternatives", type=_integer, default=3, metavar="K",
                   help="list up to K routes' best compromises as alternatives (default 3, "
                        "0 = none)")
    p.add_argument("--all", action="store_true",
                   help="print every path of the set, not only a representative dozen")
    p.add_argument("--json", type=Path, metavar="OUT.json",
                   help="write the result as JSON (parent directories are created)")
    p.add_argument("--plot", type=Path, metavar="OUT.png",
                   help="write a figure: the map with every Pareto path and the front in "
                        "objective space (format from the extension, PNG by default)")
    p.add_argument("--color-by", choices=OBJECTIVE_NAMES, default="length",
                   help="objective that colours the paths in --plot (default length)")
    p.add_argument("--front", choices=("3d", "2d"), default="3d",
                   help="--plot's front panel: 3-D (length, safety, smoothness) scatter, or "
                        "2-D length vs safety coloured by smoothness (default 3d)")
    p.add_argument("--quiet", "-q", action="store_true",
                   help="print only the summary line, no table and no progress")
    return p


# --------------------------------------------------------------------------- progress
class ProgressPrinter:
    """Progress callback for :func:`plan` that reports on a text stream once a run is slow.

    Nothing is written while ``Progress.elapsed_s < delay``, so quick runs stay silent. After
    that, on a terminal one line is rewritten in place (at most every 0.1 s); otherwise a new
    line is written on the first generation after each whole ``interval`` (at 1 s, 2 s, ...
    of the run's own elapsed time, so the output depends only on the Progress values).
    """

    def __init__(self, stream: TextIO, generations: int, *, delay: float = 1.0,
                 interval: float = 1.0, tty: bool | None = None):
        self.stream = stream
        self.generations = generations
        self.delay = delay
        self.tty = stream.isatty() if tty is None else tty
        self.interval = 0.1 if self.tty else interval
        self._due = delay  # elapsed time from which the next report is written
        self.lines = 0

    def __call__(self, progress: Progress) -> None:
        t = progress.elapsed_s
        if t < self._due:
            return
        # next report on the next multiple of interval after delay (1 s, 2 s, 3 s, ...)
        self._due = self.delay + (math.floor((t - self.delay) / self.interval) + 1) * self.interval
        length, safety, smoothness = (float(v) for v in progress.best)
        text = (f"{PROG}: generation {progress.generation}/{self.generations}, "
                f"{progress.repository_size} paths, best length {length:.6g} "
                f"safety {safety:.6g} smoothness {smoothness:.3g} deg, {t:.1f} s")
        if self.tty:  # cut to the terminal width: a wrapped line could not be rewritten
            width = shutil.get_terminal_size().columns - 1
            self.stream.write("\r\x1b[K" + text[:max(width, 20)])
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        self.lines += 1

    def finish(self) -> None:
        """End the in-place line on a terminal (call once the run is over)."""
        if self.tty and self.lines:
            self.stream.write("\n")
            self.stream.flush()


class _Interrupt:
    """First SIGINT asks the planner to stop after this generation; the second one aborts.

    Installed only in the main thread (signal handlers cannot be set elsewhere) and restored
    on exit, so in-process callers (tests) keep their own handler.
    """

    def __init__(self):
        self.requested = False
        self._previous = None

    def __enter__(self) -> "_Interrupt":
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __call__(self) -> bool:
        return self.requested


# --------------------------------------------------------------------------- output
def sorted_result(result: PlanResult) -> PlanResult:
    """The same result with its paths ordered by length (ties: safety, then smoothness)."""
    objectives = np.asarray(result.objectives, dtype=float).reshape(-1, 3)
    if len(objectives) == 0:
        return result
    order = np.lexsort((objectives[:, 2], objectives[:, 1], objectives[:, 0]))
    routes = result.routes[order]
    return dataclasses.replace(
        result,
        paths=[result.paths[k] for k in order],
        objectives=objectives[order],
        best_index=int(np.flatnonzero(order == result.best_index)[0]),
        routes=routes,
    )


@dataclass(frozen=True)
class Choice:
    """What was picked from a result: the selected path, the route alternatives and the rows
    the table shows (indices into the result's paths)."""

    preference: str
    selected: int
    alternatives: list[int]
    shown: list[int]


def choose(result: PlanResult, preference, alternatives: int, show_all: bool) -> Choice:
    """The selected path (``preference`` parsed), up to ``alternatives`` route alternatives,
    and the rows to show: all, or the selected one, the alternatives and a representative
    dozen (:func:`~moea_planner.core.selection.representative`)."""
    if len(result) == 0:
        return Choice(preference.text, -1, [], [])
    selected = preference.select(result.objectives)
    others = result.alternatives(alternatives)
    if show_all:
        shown = list(range(len(result)))
    else:
        first = [selected, *others, *extremes(result.objectives)]
        shown = representative(result.objectives, len(set(first)) + TABLE_ROWS, first)
    return Choice(preference.text, selected, others, shown)


def format_table(result: PlanResult, choice: Choice) -> str:
    """The shown rows of the Pareto set as a text table, in the result's order."""
    lines = [f"  {'#':>4} {'length':>14} {'safety':>14} {'smoothness':>11} {'points':>7} "
             f"{'route':>6}"]
    for k in choice.shown:
        path, obj = result.paths[k], result.objectives[k]
        obj = np.asarray(obj, dtype=float) + 0.0  # + 0.0 turns -0.0 (zero clearance) into 0.0
        mark = "*" if k == choice.selected else "+" if k in choice.alternatives else " "
        route = int(result.routes[k])
        lines.append(f"{mark} {k:>4} {obj[0]:>14.4f} {obj[1]:>14.4f} {obj[2]:>11.3f} "
                     f"{len(path):>7} {route:>6}")
    hidden = len(result) - len(choice.shown)
    lines.append("  (length and safety = -clearance in map units, smoothness = mean turn in "
                 f"degrees; * = selected ({choice.preference or 'knee'}), + = alternative route"
                 + (f"; {hidden} more paths: --all" if hidden else "") + ")")
    return "\n".join(lines)


def format_summary(result: PlanResult, seed: int, choice: Choice | None = None) -> str:
    """One line: set size, routes, the selected index, generations, stop reason, elapsed
    time, seed."""
    n = len(result.paths)
    routes = len(set(result.routes.tolist()))
    selected = result.best_index if choice is None else choice.selected
    picked = f"selected #{selected}" if n else "no path found yet"
    return (f"{n} Pareto path{'s' if n != 1 else ''}, {routes} route{'s' if routes != 1 else ''}, "
            f"{picked} | {result.generations} generations, stop: {result.stop_reason} | "
            f"{result.elapsed_s:.3f} s | seed {seed}")


def result_document(result: PlanResult, *, map_path: str, map_name: str, seed: int,
                    config: PlannerConfig, robot_radius: float,
                    choice: Choice | None = None) -> dict:
    """The JSON document of one run (plain Python types, finite floats only)."""
    return {
        "map": map_path,
        "map_name": map_name,
        "start": [float(v) for v in result.start],
        "goal": [float(v) for v in result.goal],
        "seed": int(seed),
        "elapsed_s": float(result.elapsed_s),
        "seed_time_s": float(result.seed_time_s),
        "generations": int(result.generations),
        "evaluations": int(result.evaluations),
        "stop_reason": result.stop_reason,
        "best": int(result.best_index),
        "preference": choice.preference if choice else "knee",
        "selected": int(choice.selected if choice else result.best_index),
        "alternatives": [int(k) for k in (choice.alternatives if choice else [])],
        "objective_names": list(OBJECTIVE_NAMES),
        "robot_radius": float(robot_radius),
        "config": dataclasses.asdict(config),
        "paths": [
            {"points": np.asarray(path, dtype=float).tolist(),
             "length": float(obj[0]), "safety": float(obj[1]), "smoothness": float(obj[2]),
             "route": int(route)}
            for path, obj, route in zip(result.paths, result.objectives, result.routes)
        ],
    }


def _write_atomic(path: Path, write: Callable[[Path], None]) -> None:
    """Write via a temporary file in the same directory, then rename over ``path``.

    A half-written file never replaces a good one. The writer creates the temporary file
    itself, so it gets the usual umask permissions (mkstemp would make it owner-only).
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _prepare_output(path: Path | None, flag: str, inputs: Sequence[Path]) -> None:
    """Refuse outputs that would overwrite an input or are directories; create parent dirs."""
    if path is None:
        return
    resolved = path.resolve()
    for source in inputs:
        if resolved == source.resolve() or (path.exists() and source.exists()
                                             and os.path.samefile(path, source)):
            raise CliError(f"{flag} {str(path)!r} would overwrite the input file {str(source)!r}")
    if path.is_dir():
        raise CliError(f"{flag} {str(path)!r} is a directory")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"{flag}: cannot create directory {str(path.parent)!r}: "
                       f"{exc.strerror or exc}") from None


def _check_plot_format(path: Path | None) -> None:
    if path is None or not path.suffix:
        return
    from matplotlib.backend_bases import FigureCanvasBase

    supported = FigureCanvasBase.get_supported_filetypes()
    if path.suffix[1:].lower() not in supported:
        raise CliError(f"--plot {str(path)!r}: unsupported image format {path.suffix!r} "
                       f"(use one of {', '.join('.' + k for k in sorted(supported))})")


# --------------------------------------------------------------------------- the run
def _load(map_arg: str, robot_radius: float | None, err: TextIO):
    """Load the map, printing MapWarnings as ``moea_plan: warning:`` lines."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MapWarning)
        try:
            spec = load_map(map_arg, robot_radius=robot_radius)
        except PlannerError as exc:  # InvalidMapError: its message names the file
            raise CliError(str(exc)) from None
        except OSError as exc:  # e.g. a directory on the way that cannot be searched
            raise CliError(f"cannot read map {map_arg!r}: {exc.strerror or exc}") from None
    for w in caught:
        if issubclass(w.category, MapWarning):
            print(f"{PROG}: warning: {w.message}", file=err)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return spec


def _map_server_image(spec) -> list[Path]:
    """The image a map_server YAML refers to: an input too, never to be overwritten."""
    if spec.format != "map_server":
        return []
    image = Path(yaml.safe_load(Path(spec.path).read_text(encoding="utf-8-sig"))["image"]).expanduser()
    return [image if image.is_absolute() else Path(spec.path).parent / image]


def _endpoint(given, from_map, which: str, map_arg: str) -> np.ndarray:
    if given is not None:
        return np.asarray(given, dtype=float)
    if from_map is None:
        raise CliError(f"the map {map_arg!r} defines no {which}; give --{which} X Y")
    return np.asarray(from_map, dtype=float)


def _config(args: argparse.Namespace) -> PlannerConfig:
    changes = {"safety": args.safety}
    if args.endpoint_zone is not None:
        changes["endpoint_zone"] = args.endpoint_zone
    if args.population is not None:
        changes["population_size"] = args.population
    if args.generations is not None:
        changes["generations"] = args.generations
    if args.max_time is not None:
        changes["max_planning_time"] = args.max_time
    try:
        return PlannerConfig().replace(**changes)
    except ConfigError as exc:
        flag = _FLAG_OF_FIELD.get(exc.field)
        raise CliError(f"argument {flag}: {exc}" if flag else str(exc)) from None


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Execute a parsed command line; raises CliError / the core's errors for bad input."""
    config = _config(args)
    try:
        preference = parse_preference(args.select, field="--select")
    except ConfigError as exc:
        raise CliError(f"argument --select: {exc.value!r}: {exc.reason}") from None
    if args.alternatives < 0:
        raise CliError(f"argument --alternatives: must be an integer >= 0, got {args.alternatives}")
    map_path = Path(args.map)
    _check_plot_format(args.plot)
    if args.json is not None and args.plot is not None and args.json.resolve() == args.plot.resolve():
        raise CliError(f"--json and --plot name the same file {str(args.json)!r}")
    _prepare_output(args.json, "--json", [map_path])
    _prepare_output(args.plot, "--plot", [map_path])

    spec = _load(args.map, args.robot_radius, err)
    inputs = [Path(spec.path), *_map_server_image(spec)]
    _prepare_output(args.json, "--json", inputs)
    _prepare_output(args.plot, "--plot", inputs)
    start = _endpoint(args.start, spec.start, "start", args.map)
    goal = _endpoint(args.goal, spec.goal, "goal", args.map)
    seed = args.seed if args.seed is not None else int(np.random.SeedSequence().entropy) & 0xFFFFFFFF

    printer = None if args.quiet else ProgressPrinter(err, config.generations)
    try:
        with _Interrupt() as interrupt:
            result = plan(spec.world, start, goal, config, rng=seed, progress=printer,
                          should_cancel=interrupt)
    except EndpointError as exc:
        hint = f" (the map's {exc.which}; override with --{exc.which} X Y)" \
            if getattr(args, exc.which, None) is None else ""
        raise CliError(f"{exc}{hint}") from None
    finally:
        if printer is not None:
            printer.finish()
    result = sorted_result(result)
    choice = choose(result, preference, args.alternatives, args.all)

    if not args.quiet and len(result):
        print(format_table(result, choice), file=out)
    print(format_summary(result, seed, choice), file=out)
    out.flush()

    if args.json is not None:
        doc = result_document(result, map_path=str(args.map), map_name=spec.name, seed=seed,
                              config=config, robot_radius=spec.world.robot_radius,
                              choice=choice)
        text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
        _write_output(args.json, "--json", lambda p: p.write_text(text, encoding="utf-8"))
    if args.plot is not None and len(result) == 0:
        print(f"{PROG}: warning: no path found yet, --plot {str(args.plot)!r} not written",
              file=err)
    elif args.plot is not None:
        from .plotting import save_result_figure  # matplotlib only when a figure is asked for

        fmt = args.plot.suffix[1:].lower() or "png"
        title = f"{spec.name}: seed {seed}"
        shown = dataclasses.replace(result, best_index=choice.selected)
        label = ("best compromise" if preference.kind == "knee"
                 else f"selected ({preference.text.strip()})")
        _write_output(args.plot, "--plot", lambda p: save_result_figure(
            p, spec.world, shown, title, color_by=args.color_by, front=args.front, format=fmt,
            best_label=label))
    return EXIT_INTERRUPTED if interrupt.requested else EXIT_OK


def _write_output(path: Path, flag: str, write: Callable[[Path], None]) -> None:
    try:
        _write_atomic(path, write)
    except OSError as exc:
        raise CliError(f"{flag}: cannot write {str(path)!r}: {exc.strerror or exc}") from None


def main(argv: Sequence[str] | None = None, *, stdout: TextIO | None = None,
         stderr: TextIO | None = None) -> int:
    """Entry point of ``moea_plan``; returns the exit status (see the module docstring).

    ``argv`` defaults to ``sys.argv[1:]``; ``stdout`` / ``stderr`` default to the process's
    streams (tests pass their own).
    """
    out = stdout if stdout is not None else sys.stdout
    err = stderr if stderr is not None else sys.stderr
    parser = build_parser()
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help / --version printed; argparse wants to exit
            return int(exc.code or 0)
        return run(args, out, err)
    except CliError as exc:
        print(f"{PROG}: error: {exc}", file=err)
        return exc.code
    except NoValidPathError as exc:
        print(f"{PROG}: error: {exc}", file=err)
        return EXIT_NO_PATH
    except PlannerError as exc:
        print(f"{PROG}: error: {exc}", file=err)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=err)
        return EXIT_INTERRUPTED
