"""moea_plan end to end: in-process through ``main(argv)``, plus one ``python -m`` subprocess."""
import dataclasses
import io
import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

import moea_planner
from moea_planner import cli
from moea_planner.core import OBJECTIVE_NAMES, PlannerConfig, Progress, evaluate_path
from moea_planner.core.corridor import CorridorMeasure
from moea_planner.maps import load_map

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
REPO_ROOT = Path(moea_planner.__file__).resolve().parents[1]
FAST = ["--population", "8", "--generations", "3"]


def write_map(tmp_path, name="map.yaml", **content):
    doc = {"bounds": [0, 0, 100, 100],
           "obstacles": [[[30, 20], [60, 20], [60, 70], [30, 70]],
                         [[70, 50], [90, 50], [80, 80]]],
           "start": [10, 10], "goal": [90, 90]}
    doc.update(content)
    doc = {k: v for k, v in doc.items() if v is not None}
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.fixture
def map_file(tmp_path):
    return write_map(tmp_path)


def run(*argv):
    """main(argv) in-process; returns (exit code, stdout text, stderr text)."""
    out, err = io.StringIO(), io.StringIO()
    code = cli.main([str(a) for a in argv], stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def table_rows(stdout):
    """(selected, index, length, safety, smoothness, points, route, alternative) of each
    table row."""
    rows = []
    for line in stdout.splitlines():
        fields = line[1:].split()
        if len(fields) == 6 and fields[0].isdigit():
            rows.append((line.startswith("*"), int(fields[0]), *map(float, fields[1:4]),
                         int(fields[4]), int(fields[5]), line.startswith("+")))
    return rows


# --------------------------------------------------------------------------- success
def test_quick_run_prints_the_table_and_summary_and_nothing_on_stderr(map_file):
    code, out, err = run(map_file, "--seed", 7, *FAST, "--all")
    assert code == 0
    assert err == ""
    rows = table_rows(out)
    assert len(rows) >= 1
    assert [r[1] for r in rows] == list(range(len(rows)))
    lengths = [r[2] for r in rows]
    assert lengths == sorted(lengths)
    assert sum(r[0] for r in rows) == 1
    assert all(r[5] >= 2 for r in rows)
    summary = out.splitlines()[-1]
    best = next(r[1] for r in rows if r[0])
    assert summary.startswith(f"{len(rows)} Pareto path")
    assert f"selected #{best}" in summary
    assert "3 generations, stop: generations" in summary
    assert summary.endswith("| seed 7")


def test_quiet_prints_only_the_summary_line(map_file):
    code, out, err = run(map_file, "--seed", 7, "--quiet", *FAST)
    assert code == 0 and err == ""
    assert len(out.splitlines()) == 1
    assert "stop: generations" in out and "seed 7" in out


def test_json_schema_and_recomputed_objectives(map_file, tmp_path):
    out_json = tmp_path / "deep" / "er" / "result.json"
    code, out, err = run(map_file, "--seed", 3, *FAST, "--json", out_json)
    assert code == 0 and err == ""
    doc = json.loads(out_json.read_text())
    for key, kind in {"map": str, "start": list, "goal": list, "seed": int, "elapsed_s": float,
                      "generations": int, "best": int, "paths": list, "stop_reason": str,
                      "config": dict, "objective_names": list}.items():
        assert isinstance(doc[key], kind), key
    assert doc["map"] == str(map_file)
    assert doc["start"] == [10.0, 10.0] and doc["goal"] == [90.0, 90.0]
    assert doc["seed"] == 3
    assert doc["generations"] == 3 and doc["stop_reason"] == "generations"
    assert doc["elapsed_s"] > 0
    assert doc["objective_names"] == list(OBJECTIVE_NAMES)
    assert set(doc["config"]) == {f.name for f in dataclasses.fields(PlannerConfig)}
    assert doc["config"]["population_size"] == 8 and doc["config"]["generations"] == 3
    assert 0 <= doc["best"] < len(doc["paths"])

    world = load_map(map_file).world
    lengths = []
    for entry in doc["paths"]:
        assert set(entry) >= {"points", "length", "safety", "smoothness"}
        points = np.array(entry["points"], dtype=float)
        assert points.ndim == 2 and points.shape[1] == 2 and len(points) >= 2
        assert points[0].tolist() == doc["start"] and points[-1].tolist() == doc["goal"]
        assert world.path_free(points)
        measure = (CorridorMeasure(doc["start"], doc["goal"], doc["config"]["endpoint_zone"])
                   if doc["config"]["safety"] == "corridor" else None)
        recomputed = evaluate_path(world, points, measure)
        reported = [entry[name] for name in OBJECTIVE_NAMES]
        assert reported == pytest.approx(recomputed, rel=1e-6, abs=1e-9)
        lengths.append(entry["length"])
    # same order as the printed table
    assert lengths == sorted(lengths)
    rows = table_rows(out)
    assert [r[2] for r in rows] == pytest.approx([lengths[r[1]] for r in rows], abs=1e-4)
    assert next(r[1] for r in rows if r[0]) == doc["best"] == doc["selected"]
    assert doc["preference"] == "knee"
    assert [entry["route"] for entry in doc["paths"]][0] == 0
    assert all(0 <= k < len(doc["paths"]) for k in doc["alternatives"])


def test_same_seed_gives_the_same_paths(map_file, tmp_path):
    for name in ("a.json", "b.json"):
        assert run(map_file, "--seed", 11, *FAST, "--json", tmp_path / name)[0] == 0
    a, b = (json.loads((tmp_path / n).read_text()) for n in ("a.json", "b.json"))
    assert a["paths"] == b["paths"] and a["best"] == b["best"]


def test_without_seed_a_reported_seed_reproduces_the_run(map_file, tmp_path):
    assert run(map_file, *FAST, "--quiet", "--json", tmp_path / "a.json")[0] == 0
    a = json.loads((tmp_path / "a.json").read_text())
    assert isinstance(a["seed"], int) and 0 <= a["seed"] < 2 ** 32
    assert run(map_file, *FAST, "--quiet", "--seed", a["seed"], "--json", tmp_path / "b.json")[0] == 0
    b = json.loads((tmp_path / "b.json").read_text())
    assert a["paths"] == b["paths"]


def test_start_and_goal_flags_override_the_map(map_file, tmp_path):
    code, _, err = run(map_file, "--seed", 1, *FAST, "--start", 5, 95, "--goal", 95, 5,
                       "--json", tmp_path / "r.json")
    assert code == 0 and err == ""
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["start"] == [5.0, 95.0] and doc["goal"] == [95.0, 5.0]
    assert all(p["points"][0] == [5.0, 95.0] and p["points"][-1] == [95.0, 5.0]
               for p in doc["paths"])


def test_robot_radius_inflates_the_obstacles(map_file, tmp_path):
    code, _, _ = run(map_file, "--seed", 1, *FAST, "--robot-radius", 4, "--json", tmp_path / "r.json")
    assert code == 0
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["robot_radius"] == 4.0
    world = load_map(map_file, robot_radius=4.0).world
    for entry in doc["paths"]:
        points = np.array(entry["points"])
        assert world.path_free(points)
        assert entry["safety"] == pytest.approx(evaluate_path(world, points)[1], rel=1e-6, abs=1e-9)


def test_plot_writes_a_png(map_file, tmp_path):
    out_png = tmp_path / "figs" / "sub" / "plan.png"
    code, _, err = run(map_file, "--seed", 2, *FAST, "--plot", out_png, "--color-by", "safety")
    assert code == 0 and err == ""
    data = out_png.read_bytes()
    assert len(data) > 0 and data[:8] == PNG_SIGNATURE
    with Image.open(out_png) as img:
        img.verify()
    assert sorted(p.name for p in out_png.parent.iterdir()) == ["plan.png"]  # no temp file left


def test_time_budget_stops_before_the_first_generation(map_file, tmp_path):
    code, out, _ = run(map_file, "--seed", 1, "--max-time", "1e-9", "--json", tmp_path / "r.json")
    assert code == 0
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["stop_reason"] == "time_budget"
    assert doc["config"]["max_planning_time"] == 1e-9
    assert "stop: time_budget" in out


def test_start_equal_to_goal_is_the_trivial_path(map_file, tmp_path):
    code, out, _ = run(map_file, "--start", 10, 10, "--goal", 10, 10, "--json", tmp_path / "r.json")
    assert code == 0
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["stop_reason"] == "trivial" and len(doc["paths"]) == 1
    assert doc["paths"][0]["length"] == 0.0


def test_map_warnings_are_printed_as_one_line_each(tmp_path):
    path = write_map(tmp_path, obstacles=[[[30, 20], [60, 20], [60, 70], [30, 70]],
                                          [[1, 1], [2, 2], [1, 1]]])
    code, _, err = run(path, "--seed", 1, *FAST, "--quiet")
    assert code == 0
    lines = err.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("moea_plan: warning: ") and "skipped" in lines[0]


def test_first_ctrl_c_stops_after_the_generation_and_keeps_the_result(map_file, tmp_path,
                                                                      monkeypatch):
    real_plan = cli.plan

    def plan_interrupted_at_generation_2(*args, progress, should_cancel, **kwargs):
        def on_progress(p):
            if p.generation == 2:
                signal.raise_signal(signal.SIGINT)

        return real_plan(*args, progress=on_progress, should_cancel=should_cancel, **kwargs)

    monkeypatch.setattr(cli, "plan", plan_interrupted_at_generation_2)
    previous = signal.getsignal(signal.SIGINT)
    code, out, _ = run(map_file, "--seed", 1, "--population", 8, "--generations", 50,
                       "--json", tmp_path / "r.json")
    assert signal.getsignal(signal.SIGINT) is previous
    assert code == 130
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["stop_reason"] == "cancelled" and doc["generations"] == 2
    assert "stop: cancelled" in out


# --------------------------------------------------------------------------- failures
def assert_one_error_line(err, pattern):
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("moea_plan: error: "), err
    assert "Traceback" not in err
    assert re.search(pattern, lines[0]), lines[0]


@pytest.mark.parametrize("argv,pattern", [
    (["--start", "nan", "50"], r"argument --start: not a finite number: 'nan'"),
    (["--goal", "1", "inf"], r"argument --goal: not a finite number: 'inf'"),
    (["--start", "abc", "50"], r"argument --start: not a number: 'abc'"),
    (["--start", "45", "50"], r"start \(45, 50\) is inside an obstacle"),
    (["--goal", "150", "50"], r"goal \(150, 50\) is outside the workspace"),
    (["--goal", "80", "60"], r"goal \(80, 60\) is inside an obstacle"),
    (["--population", "0"], r"argument --population: invalid config population_size=0: "
                            r"must be an integer >= 1"),
    (["--generations", "-1"], r"argument --generations: invalid config generations=-1"),
    (["--population", "2.5"], r"argument --population: not an integer: '2.5'"),
    (["--population", "99999999999999999999"], r"argument --population: invalid config "
                                               r"population_size=99999999999999999999: must be at most 100,000"),
    (["--robot-radius", "-1"], r"argument --robot-radius: must be >= 0, got '-1'"),
    (["--robot-radius", "nan"], r"argument --robot-radius: not a finite number: 'nan'"),
    (["--max-time", "-0.5"], r"argument --max-time: must be >= 0, got '-0.5'"),
    (["--seed", "-3"], r"argument --seed: must be an integer >= 0, got '-3'"),
    (["--seed", "x"], r"argument --seed: not an integer: 'x'"),
    (["--frobnicate"], r"unrecognized arguments: --frobnicate"),
    (["--plot", "out.xyz"], r"--plot 'out.xyz': unsupported image format '.xyz'"),
    (["--robot-radius", "60"], r"map\.yaml: robot_radius 60 leaves no free space"),
    (["--robot-radius", "1e308"], r"map\.yaml: robot_radius 1e\+308 leaves no free space inside the "
                                  r"border \(it exceeds half the border's smaller side, 50;"),
])
def test_bad_input_exits_2_with_one_line(map_file, argv, pattern):
    code, out, err = run(map_file, *FAST, *argv)
    assert code == 2
    assert out == ""
    assert_one_error_line(err, pattern)


def test_missing_map_file(tmp_path):
    missing = tmp_path / "nope.yaml"
    code, out, err = run(missing)
    assert code == 2 and out == ""
    assert_one_error_line(err, rf"map file not found: {missing}$")


def test_unparsable_map_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("bounds: [0, 0, 10\nobstacles: {{{")
    code, _, err = run(bad)
    assert code == 2
    assert_one_error_line(err, r"bad\.yaml: YAML syntax error at line \d+")


MAP_SERVER_YAML = ("image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                   "occupied_thresh: 0.65\nfree_thresh: 0.196\n")


@pytest.mark.parametrize("files, pattern", [
    pytest.param({"map.json": "[" * 100_000},
                 r"map\.json: JSON nested too deeply to parse \(100,000 levels of \[ and \{\)", id="json-deep"),
    pytest.param({"map.yaml": MAP_SERVER_YAML, "m.pgm": b"P5\n200 abc\n255\n" + b"\xfe" * 64},
                 r"map\.yaml: image file .*m\.pgm: bad PGM header: height must be a positive integer, "
                 r"got 'abc'$", id="pgm-height-abc"),
    pytest.param({"map.yaml": MAP_SERVER_YAML, "m.pgm": b"P2\n2 2\n255\n254 254 x 254\n"},
                 r"m\.pgm has bad image data: invalid literal for int\(\) with base 10: b'x'$",
                 id="plain-pgm-pixel-x"),
    pytest.param({"map.yaml": MAP_SERVER_YAML, "m.pgm": b"P5\n2 2\n0\n" + bytes(4)},
                 r"m\.pgm: bad PGM header: maxval must be in 1\.\.65535, got 0$", id="pgm-maxval-0"),
    pytest.param({"map.yaml": MAP_SERVER_YAML, "m.pgm": b"P5\n2 2\n70000\n" + bytes(8)},
                 r"m\.pgm: bad PGM header: maxval must be in 1\.\.65535, got 70000$", id="pgm-maxval-70000"),
    pytest.param({"map.yaml": MAP_SERVER_YAML, "m.pgm": b"P5\n100000 100000\n255\n" + bytes(64)},
                 r"m\.pgm declares 100000 x 100000 = 10,000,000,000 pixels, more than the limit of "
                 r"64,000,000$", id="pgm-100000-squared"),
    pytest.param({"map.yaml": MAP_SERVER_YAML.replace("m.pgm", "m.png"),
                  "m.png": b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x01\x86\xa0\x00\x01\x86\xa0"
                           b"\x08\x00\x00\x00\x00" + bytes(4)},
                 r"m\.png declares 100000 x 100000 = 10,000,000,000 pixels, more than the limit", id="png-100000-squared"),
    pytest.param({"map.yaml": "bounds: [0, 0, 1.0e+308, 1.0e+308]\nstart: [1, 1]\ngoal: [2, 2]\n"},
                 r"map\.yaml: bounds\[2\] is 1e\+308, beyond the coordinate limit ±1e\+12 map units$",
                 id="yaml-bounds-1e308"),
    pytest.param({"map.json": '{"bounds": [0, 0, 1e308, 1e308], "start": [1, 1], "goal": [2, 2]}'},
                 r"map\.json: bounds\[2\] is 1e\+308, beyond the coordinate limit ±1e\+12 map units$",
                 id="json-bounds-1e308"),
])
def test_malformed_map_contents_exit_2_with_one_line(tmp_path, files, pattern):
    # Each of these used to end in a traceback (RecursionError, ValueError from Pillow,
    # DecompressionBombError, or NaN from 1e308 bounds once planning started).
    for name, content in files.items():
        if isinstance(content, bytes):
            (tmp_path / name).write_bytes(content)
        else:
            (tmp_path / name).write_text(content)
    code, out, err = run(tmp_path / next(iter(files)), *FAST, "--start", 0.5, 0.5, "--goal", 1, 1)
    assert code == 2 and out == ""
    assert_one_error_line(err, pattern)


def test_start_from_the_map_inside_an_obstacle_names_the_map_and_the_flag(tmp_path):
    path = write_map(tmp_path, start=[45, 45])
    code, _, err = run(path, *FAST)
    assert code == 2
    assert_one_error_line(err, r"start \(45, 45\) is inside an obstacle.*"
                               r"the map's start; override with --start X Y")


def test_map_without_start_needs_the_flag(tmp_path):
    path = write_map(tmp_path, start=None)
    code, _, err = run(path, *FAST)
    assert code == 2
    assert_one_error_line(err, r"defines no start; give --start X Y")


def test_no_path_exits_3(tmp_path):
    # a wall across the whole workspace separates start from goal
    path = write_map(tmp_path, obstacles=[[[40, -1], [60, -1], [60, 101], [40, 101]]])
    code, out, err = run(path, *FAST, "--json", tmp_path / "r.json")
    assert code == 3 and out == ""
    assert_one_error_line(err, r"no valid path")
    assert not (tmp_path / "r.json").exists()


@pytest.mark.parametrize("flag", ["--json", "--plot"])
def test_never_overwrites_the_input_map(map_file, flag):
    before = map_file.read_bytes()
    target = map_file.with_suffix(".png") if flag == "--plot" else map_file
    if flag == "--plot":  # a map whose name ends in .png: the same file is the plot target
        target = map_file.rename(target)
        before = target.read_bytes()
    code, _, err = run(target, *FAST, flag, target)
    assert code == 2
    assert_one_error_line(err, rf"{flag} '.*' would overwrite the input file")
    assert target.read_bytes() == before


@pytest.fixture
def map_server_map(tmp_path):
    """A 2 m x 2 m map_server map (5 cm cells) with a wall in the middle: yaml path, image path."""
    pixels = np.full((40, 40), 254, dtype=np.uint8)
    pixels[8:32, 18:22] = 0
    image = tmp_path / "room.png"
    Image.fromarray(pixels).save(image)
    yaml_path = tmp_path / "room.yaml"
    yaml_path.write_text("image: room.png\nresolution: 0.05\norigin: [-1.0, -1.0, 0.0]\n"
                         "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n")
    return yaml_path, image


def test_map_server_map_with_start_and_goal_flags(map_server_map, tmp_path):
    yaml_path, _ = map_server_map
    code, _, err = run(yaml_path, "--start", -0.8, 0, "--goal", 0.8, 0, "--seed", 1, *FAST,
                       "--json", tmp_path / "r.json")
    assert code == 0 and err == ""
    doc = json.loads((tmp_path / "r.json").read_text())
    world = load_map(yaml_path).world
    assert all(world.path_free(np.array(p["points"])) for p in doc["paths"])
    # the wall spans y in [-0.6, 0.6]: the straight line is blocked
    assert min(p["length"] for p in doc["paths"]) > 1.6


def test_map_server_map_needs_start_and_goal(map_server_map):
    code, _, err = run(map_server_map[0], *FAST)
    assert code == 2
    assert_one_error_line(err, r"room\.yaml' defines no start; give --start X Y")


def test_never_overwrites_the_map_server_image(map_server_map):
    yaml_path, image = map_server_map
    before = image.read_bytes()
    code, _, err = run(yaml_path, "--start", -0.8, 0, "--goal", 0.8, 0, *FAST, "--plot", image)
    assert code == 2
    assert_one_error_line(err, r"--plot '.*room\.png' would overwrite the input file")
    assert image.read_bytes() == before


def _potholes():
    directory = os.environ.get("MOEA_PLANNER_SHARED_MAPS", str(REPO_ROOT.parent / "shared" / "maps"))
    path = Path(directory) / "potholes.txt"
    if not path.is_file():
        pytest.skip(f"benchmark map {path} not found (set MOEA_PLANNER_SHARED_MAPS)")
    return path


def test_potholes_scenario_e_through_the_cli(tmp_path):
    potholes = _potholes()
    out_json, out_png = tmp_path / "e.json", tmp_path / "e.png"
    code, _, err = run(potholes, "--start", 120, 120, "--goal", 1800, 1800, "--seed", 1,
                       "--population", 10, "--generations", 5, "--json", out_json,
                       "--plot", out_png, "--front", "2d")
    assert code == 0 and err == ""
    doc = json.loads(out_json.read_text())
    world = load_map(potholes).world
    for entry in doc["paths"]:
        points = np.array(entry["points"])
        assert world.path_free(points)
        assert entry["length"] > np.hypot(1680, 1680)  # the straight line is blocked
    assert out_png.read_bytes()[:8] == PNG_SIGNATURE


def test_json_and_plot_on_the_same_file(map_file, tmp_path):
    code, _, err = run(map_file, *FAST, "--json", tmp_path / "x.png", "--plot", tmp_path / "x.png")
    assert code == 2
    assert_one_error_line(err, r"--json and --plot name the same file")


def test_output_parent_that_is_a_file(map_file, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, _, err = run(map_file, *FAST, "--json", blocker / "r.json")
    assert code == 2
    assert_one_error_line(err, r"--json: cannot create directory")


def test_help_documents_quiet_and_exit_codes(capsys):
    assert cli.main(["--help"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: moea_plan ")
    assert "MAP" in text
    assert "only the summary line" in text
    assert "3 no collision-free path" in text


# --------------------------------------------------------------------------- progress
def progress(generation, elapsed):
    return Progress(generation, 5, np.array([100.0, -2.0, 10.0]), elapsed)


def test_progress_is_silent_during_the_first_second_then_one_line_per_second():
    stream = io.StringIO()
    printer = cli.ProgressPrinter(stream, 100, tty=False)
    for g, t in [(1, 0.2), (2, 0.9), (3, 1.05), (4, 1.5), (5, 2.0), (6, 2.1), (7, 3.2)]:
        printer(progress(g, t))
    printer.finish()
    lines = stream.getvalue().splitlines()
    assert [line.split(",")[0] for line in lines] == [
        "moea_plan: generation 3/100", "moea_plan: generation 5/100",
        "moea_plan: generation 7/100"]
    assert "5 paths, best length 100 safety -2 smoothness 10 deg, 1.1 s" in lines[0]


def test_progress_on_a_terminal_rewrites_one_line():
    stream = io.StringIO()
    printer = cli.ProgressPrinter(stream, 10, tty=True)
    printer(progress(1, 0.5))
    printer.finish()
    assert stream.getvalue() == ""  # quick run: nothing, not even the final newline
    for g, t in [(2, 1.0), (3, 1.05), (4, 1.2)]:
        printer(progress(g, t))
    printer.finish()
    text = stream.getvalue()
    assert text.count("\r\x1b[K") == 2 and text.endswith("\n") and text.count("\n") == 1


# --------------------------------------------------------------------------- subprocess
def _subprocess_env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get("PYTHONPATH")) if p)
    return env


def test_python_dash_m_runs_the_cli(map_file, tmp_path):
    out_json = tmp_path / "r.json"
    proc = subprocess.run(
        [sys.executable, "-m", "moea_planner", str(map_file), "--seed", "5", *FAST, "--quiet",
         "--json", str(out_json)],
        capture_output=True, text=True, env=_subprocess_env(), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout.strip().endswith("seed 5")
    assert json.loads(out_json.read_text())["seed"] == 5
    bad = subprocess.run([sys.executable, "-m", "moea_planner", str(tmp_path / "missing.yaml")],
                         capture_output=True, text=True, env=_subprocess_env(), timeout=120)
    assert bad.returncode == 2
    assert bad.stderr.startswith("moea_plan: error: map file not found: ")
    assert len(bad.stderr.splitlines()) == 1


@pytest.mark.slow
def test_long_run_reports_progress_on_stderr(map_file):
    # an unreachable generation count with a 2.5 s budget: the run lasts at least 2.5 s
    proc = subprocess.run([sys.executable, "-m", "moea_planner", str(map_file), "--seed", "1",
                           "--population", "8", "--generations", "1000000", "--max-time", "2.5"],
                          capture_output=True, text=True, env=_subprocess_env(), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "stop: time_budget" in proc.stdout
    lines = proc.stderr.splitlines()
    assert 1 <= len(lines) <= 3, proc.stderr
    assert all(line.startswith("moea_plan: generation ") and "/1000000, " in line
               for line in lines)
    assert all(float(line.rsplit(", ", 1)[1].removesuffix(" s")) >= 1.0 for line in lines)


# --------------------------------------------------------------------------- choosing (issue 19)
def test_select_alternatives_and_representative_table(map_file, tmp_path):
    out_json = tmp_path / "r.json"
    code, out, err = run(map_file, "--seed", 2, "--population", 20, "--generations", 10,
                         "--select", "min-clearance:5", "--alternatives", "2", "--json", out_json)
    assert code == 0 and err == ""
    doc = json.loads(out_json.read_text())
    objectives = np.array([[p[k] for k in OBJECTIVE_NAMES] for p in doc["paths"]])
    ok = np.flatnonzero(-objectives[:, 1] >= 5)
    expected = ok[np.argmin(objectives[ok, 0])] if len(ok) else int(np.argmin(objectives[:, 1]))
    assert doc["selected"] == expected and doc["preference"] == "min-clearance:5"
    rows = table_rows(out)
    assert next(r[1] for r in rows if r[0]) == doc["selected"]
    assert {r[1] for r in rows if r[7]} <= set(doc["alternatives"]) and len(doc["alternatives"]) <= 2
    shown = {r[1] for r in rows}
    assert len(shown) <= min(len(doc["paths"]), 1 + 2 + 3 + cli.TABLE_ROWS)
    assert {int(np.argmin(objectives[:, k])) for k in range(3)} <= shown    # the extremes
    if len(doc["paths"]) > len(shown):
        assert "--all" in out
    code, out, _ = run(map_file, "--seed", 2, "--population", 20, "--generations", 10, "--all")
    assert len(table_rows(out)) == len(doc["paths"])


@pytest.mark.parametrize("argv, pattern", [
    (["--select", "fastest"], r"argument --select: 'fastest': unknown preference; use one of knee"),
    (["--select", "weights:1,2"], r"argument --select: 'weights:1,2': weights must be three"),
    (["--alternatives", "-1"], r"argument --alternatives: must be an integer >= 0, got -1"),
    (["--safety", "tube"], r"argument --safety: invalid choice: 'tube'"),
    (["--endpoint-zone", "-2"], r"argument --endpoint-zone: must be >= 0, got '-2'"),
])
def test_bad_choosing_flags_exit_2_with_one_line(map_file, argv, pattern):
    code, out, err = run(map_file, *FAST, *argv)
    assert code == 2 and out == ""
    assert_one_error_line(err, pattern)


def test_path_and_corridor_safety_flags(map_file, tmp_path):
    for safety, zone in (("path", None), ("corridor", "20")):
        argv = ["--seed", 4, *FAST, "--safety", safety, "--json", tmp_path / f"{safety}.json"]
        if zone:
            argv += ["--endpoint-zone", zone]
        assert run(map_file, *argv)[0] == 0
        doc = json.loads((tmp_path / f"{safety}.json").read_text())
        assert doc["config"]["safety"] == safety
        world = load_map(map_file).world
        measure = CorridorMeasure(doc["start"], doc["goal"], 20.0) if zone else None
        for entry in doc["paths"]:
            assert entry["safety"] == pytest.approx(
                evaluate_path(world, np.array(entry["points"]), measure)[1], abs=1e-9)



def test_a_run_stopped_before_the_first_path_reports_an_empty_set(map_file, tmp_path, monkeypatch):
    real_plan = cli.plan
    monkeypatch.setattr(cli, "plan", lambda *a, should_cancel, **k: real_plan(
        *a, should_cancel=lambda: True, **k))
    code, out, err = run(map_file, "--seed", 1, *FAST, "--json", tmp_path / "r.json",
                         "--plot", tmp_path / "r.png")
    assert code == 0
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["paths"] == [] and doc["selected"] == -1 and doc["stop_reason"] == "cancelled"
    assert out.startswith("0 Pareto paths, 0 routes, no path found yet")
    assert "--plot" in err and "not written" in err and not (tmp_path / "r.png").exists()
