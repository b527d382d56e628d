"""Map loading: the three formats, the bundled maps, map_server pixel semantics, bad input."""
import json
import os
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from moea_planner.core.errors import InvalidMapError
from moea_planner.core.world import MapWarning
from moea_planner import maps as maps_module
from moea_planner.core import occupancy as occupancy_module
from moea_planner.core.occupancy import grid_world, occupancy_to_polygons
from moea_planner.maps import BUNDLED_MAPS, MapSpec, bundled_map, load_map, occupancy_from_pixels

REPO = Path(__file__).resolve().parents[1]


def shared_maps_dir() -> Path:
    return Path(os.environ.get("MOEA_PLANNER_SHARED_MAPS", REPO.parent / "shared" / "maps"))


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def map_server_yaml(tmp_path: Path, pixels: np.ndarray, name="m", image_name=None, **keys) -> Path:
    """Write ``pixels`` (image rows, row 0 = top) as a PGM/PNG plus a map_server YAML."""
    image_name = image_name or f"{name}.pgm"
    Image.fromarray(pixels).save(tmp_path / image_name)
    fields = {"image": image_name, "resolution": 1.0, "origin": [0.0, 0.0, 0.0], "negate": 0,
              "occupied_thresh": 0.65, "free_thresh": 0.196}
    fields.update(keys)
    lines = [f"{k}: {json.dumps(v)}" for k, v in fields.items() if v is not None]
    return write(tmp_path / f"{name}.yaml", "\n".join(lines) + "\n")


def free_at(spec: MapSpec, *points) -> list[bool]:
    return spec.world.is_free(np.array(points, dtype=float)).tolist()


# ---------------------------------------------------------------------------- formats
def test_bundled_scenario_e():
    spec = load_map(bundled_map("scenario_e"))
    assert spec.format == "polygon" and spec.name == "scenario_e"
    assert spec.world.bounds == (0.0, 0.0, 2000.0, 2000.0)
    assert len(spec.world.obstacles) >= 18
    np.testing.assert_array_equal(spec.start, [120, 120])
    np.testing.assert_array_equal(spec.goal, [1800, 1800])
    spec.world.check_endpoints(spec.start, spec.goal)
    assert not spec.world.path_free(np.array([spec.start, spec.goal]))   # straight line blocked
    assert all(o.is_valid for o in spec.world.obstacles)


def test_bundled_narrow_passage_gap_closes_with_robot_radius():
    spec = load_map(bundled_map("narrow_passage"))
    spec.world.check_endpoints(spec.start, spec.goal)
    gap, detour = (30.0, 15.0), (30.0, 35.0)
    assert free_at(spec, gap, detour) == [True, True]
    wide = load_map(bundled_map("narrow_passage"), robot_radius=0.7)
    assert free_at(wide, gap, detour) == [False, True]
    wide.world.check_endpoints(wide.start, wide.goal)                   # still connected


def test_bundled_office_is_a_map_server_map():
    spec = load_map(bundled_map("office"))
    assert spec.format == "map_server" and spec.start is None and spec.goal is None
    assert spec.world.bounds == pytest.approx((-5.0, -3.75, 5.0, 3.75))
    start, goal = (-2.475, -1.475), (2.025, 2.525)                      # the pair in office.yaml
    spec.world.check_endpoints(start, goal)
    outside = (-4.9, 0.0)                                               # unknown area west of the building
    assert free_at(spec, outside) == [False]
    opened = load_map(bundled_map("office"), unknown_is_obstacle=False)
    assert free_at(opened, outside) == [True]
    assert opened.world.free.area > spec.world.free.area


def test_every_bundled_map_loads():
    for name in BUNDLED_MAPS:
        assert load_map(bundled_map(name)).world.free.area > 0
    with pytest.raises(InvalidMapError, match="no bundled map 'nope'"):
        bundled_map("nope")


def test_polygon_json_with_holes_border_and_metadata(tmp_path):
    doc = {"name": "ring", "border": [[0, 0], [10, 0], [10, 10], [0, 10]],
           "obstacles": [{"exterior": [[2, 2], [8, 2], [8, 8], [2, 8]], "holes": [[[4, 4], [6, 4], [6, 6], [4, 6]]]},
                         [[0, 9], [1, 9], [1, 10]]],
           "start": [1, 1], "goal": [5, 5], "robot_radius": 0.25}
    spec = load_map(write(tmp_path / "ring.json", json.dumps(doc)))
    assert spec.name == "ring" and spec.world.robot_radius == 0.25
    assert free_at(spec, (5, 5), (3, 3), (1, 1)) == [True, False, True]
    assert spec.path == (tmp_path / "ring.json").resolve()
    # Detected by content, not extension; a YAML flow mapping (not JSON) also loads.
    twin = load_map(write(tmp_path / "ring.txt", json.dumps(doc)))
    assert twin.world.free.area == pytest.approx(spec.world.free.area)
    flow = load_map(write(tmp_path / "flow.yaml", "{bounds: [0, 0, 3, 3], obstacles: [], name: flow}"))
    assert flow.name == "flow" and flow.world.bounds == (0.0, 0.0, 3.0, 3.0)


def test_polygon_yaml_defaults(tmp_path):
    spec = load_map(write(tmp_path / "plain.yml", "bounds: [0, 0, 4, 3]\n"))
    assert spec.name == "plain" and spec.start is None and spec.goal is None
    assert spec.world.obstacles == () and spec.world.robot_radius == 0.0


def test_robot_radius_argument_overrides_the_file(tmp_path):
    path = write(tmp_path / "r.yaml", "bounds: [0, 0, 10, 10]\nrobot_radius: 1.5\nobstacles: []\n")
    assert load_map(path).world.robot_radius == 1.5
    assert load_map(path, robot_radius=0.0).world.robot_radius == 0.0
    assert load_map(path, robot_radius=0.5).world.robot_radius == 0.5


def test_degenerate_obstacle_warns(tmp_path):
    path = write(tmp_path / "d.yaml", "bounds: [0, 0, 10, 10]\nobstacles:\n  - [[1, 1], [2, 2], [1, 1]]\n")
    with pytest.warns(MapWarning, match="obstacle 0 skipped"):
        spec = load_map(path)
    assert spec.world.obstacles == ()


def test_empty_obstacle_warns_in_yaml_and_ctu(tmp_path):
    path = write(tmp_path / "e.yaml", "bounds: [0, 0, 10, 10]\nobstacles: [[]]\n")
    with pytest.warns(MapWarning, match="obstacle 0 skipped: fewer than 3 distinct"):
        assert load_map(path).world.obstacles == ()
    path = write(tmp_path / "e.txt", "[BORDER]\n0 0\n9 0\n9 9\n[OBSTACLE]\n[OBSTACLE]\n1 1\n2 1\n2 2\n")
    with pytest.warns(MapWarning, match="obstacle 0 skipped: fewer than 3 distinct"):
        assert len(load_map(path).world.obstacles) == 1


def test_ctu_text_map(tmp_path):
    text = ("[SCALE]\n0.01\n\n[BORDER]\n0 0\n100 0\n100 50\n0 50\n\n"
            "[OBSTACLE]\n10 10\n20 10\n20 20\n10 20\n\n[OBSTACLE]\n50,5\n60,5\n55,15\n")
    spec = load_map(write(tmp_path / "ctu.txt", text))
    assert spec.format == "ctu" and spec.name == "ctu" and spec.start is None
    assert spec.world.bounds == (0.0, 0.0, 100.0, 50.0)
    assert len(spec.world.obstacles) == 2
    assert free_at(spec, (15, 15), (55, 8), (80, 40)) == [False, False, True]
    assert load_map(tmp_path / "ctu.txt", robot_radius=2.0).world.robot_radius == 2.0


def test_potholes_benchmark_map():
    path = shared_maps_dir() / "potholes.txt"
    if not path.is_file():
        pytest.skip(f"shared benchmark map not found at {path} (set MOEA_PLANNER_SHARED_MAPS)")
    spec = load_map(path)
    assert spec.world.bounds == (0.0, 0.0, 2000.0, 2000.0)
    assert len(spec.world.obstacles) == 23
    for start, goal in (((400, 100), (1450, 1450)), ((253.6, 403.5), (1895.3, 1206.9)),
                        ((120, 120), (1800, 1800))):                     # scenarios B, C, E
        spec.world.check_endpoints(start, goal)
        assert not spec.world.path_free(np.array([start, goal]))


# ---------------------------------------------------------------------------- map_server
def test_map_server_flip_origin_and_resolution(tmp_path):
    pixels = np.full((3, 4), 254, dtype=np.uint8)
    pixels[0, 3] = 0                                  # image top-right -> map top-right
    spec = load_map(map_server_yaml(tmp_path, pixels, resolution=0.5, origin=[-1.0, 2.0, 0.0]))
    assert spec.world.bounds == (-1.0, 2.0, 1.0, 3.5)
    (cell,) = spec.world.obstacles
    assert cell.bounds == (0.5, 3.0, 1.0, 3.5)


def test_map_server_yaw_rotates_about_the_origin(tmp_path):
    pixels = np.full((2, 4), 254, dtype=np.uint8)
    spec = load_map(map_server_yaml(tmp_path, pixels, origin=[1.0, 0.0, float(np.pi / 2)]))
    assert spec.world.bounds == pytest.approx((-1.0, 0.0, 1.0, 4.0))


def test_map_server_trinary_thresholds_and_negate(tmp_path):
    # occ = 1 - v/255: v=89 -> 0.651 occupied, v=90 -> 0.647 unknown,
    # v=205 -> 0.196 unknown (not < 0.196), v=206 -> 0.192 free.
    values = np.array([[0, 89, 90, 205, 206, 254]], dtype=np.uint8)
    grid = occupancy_from_pixels(values[..., None].astype(float) * 257, None,
                                 occupied_thresh=0.65, free_thresh=0.196)
    assert grid.tolist() == [[100, 100, -1, -1, 0, 0]]
    negated = occupancy_from_pixels(values[..., None].astype(float) * 257, None, negate=True,
                                    occupied_thresh=0.65, free_thresh=0.196)
    assert negated.tolist() == [[0, -1, -1, 100, 100, 100]]       # occ = v/255
    # nav2's map_saver writes free_thresh 0.25, which reads its own 205 grey as free.
    assert occupancy_from_pixels(np.array([[[205 * 257.0]]]), None, free_thresh=0.25).tolist() == [[0]]

    pixels = np.array([[254, 0, 205]], dtype=np.uint8)
    spec = load_map(map_server_yaml(tmp_path, pixels))
    assert free_at(spec, (0.5, 0.5), (1.5, 0.5), (2.5, 0.5)) == [True, False, False]
    spec = load_map(map_server_yaml(tmp_path, pixels), unknown_is_obstacle=False)
    assert free_at(spec, (2.5, 0.5)) == [True]
    spec = load_map(map_server_yaml(tmp_path, pixels, negate=1))
    assert free_at(spec, (0.5, 0.5), (1.5, 0.5)) == [False, True]
    spec = load_map(map_server_yaml(tmp_path, pixels, negate=True, occupied_thresh=0.99, free_thresh=0.5))
    assert free_at(spec, (0.5, 0.5), (1.5, 0.5), (2.5, 0.5)) == [False, True, False]


def test_map_server_colour_alpha_and_modes(tmp_path):
    rgba = np.zeros((1, 3, 4), dtype=np.uint8)
    rgba[0, 0] = (255, 255, 255, 255)                 # white opaque: free
    rgba[0, 1] = (255, 255, 255, 0)                   # transparent white: trinary averages alpha in
    rgba[0, 2] = (255, 0, 0, 255)                     # red: mean 85 -> occ 0.667 occupied
    spec = load_map(map_server_yaml(tmp_path, rgba, image_name="c.png"))
    # (255*3 + 0)/4 = 191.25 -> occ 0.25: unknown with free_thresh 0.196
    assert free_at(spec, (0.5, 0.5), (1.5, 0.5), (2.5, 0.5)) == [True, False, False]
    spec = load_map(map_server_yaml(tmp_path, rgba, image_name="c.png", free_thresh=0.3),
                    unknown_is_obstacle=True)
    assert free_at(spec, (1.5, 0.5)) == [True]
    # Scale mode: non-opaque pixels are unknown, in-between values scale to 0..100.
    quanta = rgba[..., :3].astype(float) * 257
    alpha = rgba[..., 3].astype(float) * 257
    assert occupancy_from_pixels(quanta, alpha, mode="scale").tolist() == [[0, -1, 100]]
    grey = np.array([[[140 * 257.0]]])                # occ 0.451 -> rint((0.451-0.25)/0.4*100) = 50
    assert occupancy_from_pixels(grey, None, mode="scale").tolist() == [[50]]
    # Raw mode: value = round(brightness * 255) if in 0..100, else unknown; negate ignored.
    raw = np.array([[0, 37, 100, 101, 255]], dtype=float)[..., None] * 257
    assert occupancy_from_pixels(raw, None, mode="raw", negate=True).tolist() == [[0, 37, 100, -1, -1]]
    spec = load_map(map_server_yaml(tmp_path, np.array([[0, 80, 100]], dtype=np.uint8), mode="raw"))
    assert free_at(spec, (0.5, 0.5), (1.5, 0.5), (2.5, 0.5)) == [True, False, False]


def test_map_server_16_bit_and_palette_images(tmp_path):
    sixteen = np.array([[65535, 0]], dtype=np.uint16)
    Image.fromarray(sixteen).save(tmp_path / "s.png")
    spec = load_map(map_server_yaml(tmp_path, np.zeros((1, 1), np.uint8), name="s16", image_name="x.pgm",
                                    image="s.png"))
    assert free_at(spec, (0.5, 0.5), (1.5, 0.5)) == [True, False]
    bilevel = Image.fromarray(np.array([[255, 0]], dtype=np.uint8)).convert("1")
    bilevel.save(tmp_path / "b.png")
    spec = load_map(map_server_yaml(tmp_path, np.zeros((1, 1), np.uint8), name="b", image_name="y.pgm",
                                    image="b.png"))
    assert free_at(spec, (0.5, 0.5), (1.5, 0.5)) == [True, False]


def test_map_server_image_path_relative_to_the_yaml(tmp_path, monkeypatch):
    sub = tmp_path / "maps"
    sub.mkdir()
    path = map_server_yaml(sub, np.full((2, 2), 254, dtype=np.uint8))
    monkeypatch.chdir(tmp_path)
    assert load_map(Path("maps") / path.name).world.bounds == (0.0, 0.0, 2.0, 2.0)
    absolute = write(tmp_path / "abs.yaml", path.read_text().replace("image: \"m.pgm\"", f"image: \"{sub / 'm.pgm'}\""))
    assert load_map(absolute).world.bounds == (0.0, 0.0, 2.0, 2.0)


# ---------------------------------------------------------------------------- bad input
def test_missing_file_directory_and_image_given(tmp_path):
    with pytest.raises(InvalidMapError, match="map file not found: .*nope.yaml"):
        load_map(tmp_path / "nope.yaml")
    with pytest.raises(InvalidMapError, match="is a directory"):
        load_map(tmp_path)
    Image.fromarray(np.zeros((2, 2), np.uint8)).save(tmp_path / "img.pgm")
    with pytest.raises(InvalidMapError, match="this is an image; pass the map_server YAML"):
        load_map(tmp_path / "img.pgm")
    (tmp_path / "bin.yaml").write_bytes(b"\xff\xfe\x00bounds")
    with pytest.raises(InvalidMapError, match="not UTF-8"):
        load_map(tmp_path / "bin.yaml")


def test_device_and_oversized_files_are_not_read(tmp_path, monkeypatch):
    with pytest.raises(InvalidMapError, match="not a regular file: /dev/zero"):
        load_map("/dev/zero")                 # would be read for ever
    os.mkfifo(tmp_path / "pipe.yaml")
    with pytest.raises(InvalidMapError, match="not a regular file"):
        load_map(tmp_path / "pipe.yaml")      # would block with no writer
    path = write(tmp_path / "big.yaml", "bounds: [0, 0, 10, 10]\n" + "# padding\n" * 20)
    monkeypatch.setattr(maps_module, "MAX_MAP_FILE_BYTES", 100)
    with pytest.raises(InvalidMapError, match=r"map file too large \(223 bytes; at most 100\)"):
        load_map(path)


@pytest.mark.parametrize("text, match", [
    ("", "the map file is empty"),
    ("# only a comment\n", "the map file is empty"),
    ("bounds: [0, 0\nobstacles: []\n", r"YAML syntax error at line \d+, column \d+"),
    ("{\"bounds\": [0, 0, 1, 1],,}", "JSON syntax error at line 1"),
    ("{\"bounds\": [0, 0, 1, 1], \"bounds\": [0, 0, 2, 2]}", "duplicate key 'bounds'"),
    ("- 1\n- 2\n", "expected a mapping of keys at the top level, got a list"),
    ("width: 3\nheight: 4\n", r"unknown map format: top-level keys \['height', 'width'\]"),
    ("bounds: [0, 0, 1, 1]\nbounds: [0, 0, 2, 2]\n", "duplicate key 'bounds' at line 2"),
    ("bounds: [0, 0, 1, 1]\nobstacle: []\n", r"unknown key\(s\) \['obstacle'\]"),
    ("bounds: [0, 0, 1, 1]\nborder: [[0, 0], [1, 0], [1, 1]]\n", "both are present"),
    ("obstacles: []\n", "give exactly one of 'bounds'"),
    ("bounds: [0, 0, 1]\n", "bounds must be a list of 4 numbers"),
    ("bounds: [0, 0, 1, x]\n", r"bounds\[3\] must be a number, got 'x'"),
    ("bounds: [0, 0, 1e3, 1e3]\n", "write 1.0e3, not 1e3"),
    ("bounds: [0, 0, .nan, 1]\n", r"bounds\[2\] must be finite"),
    ("bounds: [0, 0, true, 1]\n", r"bounds\[2\] must be a number, got True"),
    ("bounds: [5, 0, 1, 1]\n", "xmax > xmin"),
    ("bounds: [0, 0, 1, 1]\nobstacles: 3\n", "obstacles must be a list of polygons"),
    ("bounds: [0, 0, 9, 9]\nobstacles:\n  - [[1, 1], [2, 2, 3], [1, 2]]\n",
     r"obstacles\[0\] vertex 1 must be a list of 2 numbers"),
    ("bounds: [0, 0, 9, 9]\nobstacles:\n  - [[1, 1], [2, 'a'], [1, 2]]\n",
     r"obstacles\[0\] vertex 1\[1\] must be a number"),
    ("bounds: [0, 0, 9, 9]\nobstacles:\n  - {holes: []}\n", r"obstacles\[0\] must have an 'exterior'"),
    ("bounds: [0, 0, 9, 9]\nobstacles:\n  - {exterior: [], hole: []}\n", r"unknown key\(s\) \['hole'\]"),
    ("bounds: [0, 0, 9, 9]\nobstacles:\n  - {exterior: [[1, 1], [2, 1], [2, 2]], holes: 5}\n", r"holes must be a list"),
    ("bounds: [0, 0, 9, 9]\nstart: [1]\n", "start must be a list of 2 numbers"),
    ("bounds: [0, 0, 9, 9]\ngoal: 'here'\n", "goal must be a list of 2 numbers"),
    ("bounds: [0, 0, 9, 9]\nrobot_radius: -1\n", "robot_radius must be >= 0, got -1"),
    ("bounds: [0, 0, 9, 9]\nrobot_radius: 'big'\n", "robot_radius must be a number"),
    ("bounds: [0, 0, 9, 9]\nrobot_radius: 5\n", "leaves no free space"),
    ("bounds: [0, 0, 9, 9]\nname: 3\n", "name must be a non-empty string"),
    ("border: [[0, 0], [1, 1], [0, 0]]\n", "border needs at least 3 distinct vertices, got 2"),
    # Beyond the coordinate limit: 1e308 bounds overflowed the extent's area to inf and the
    # seeding's free fraction to NaN ("cannot convert float NaN to integer").
    ("bounds: [0, 0, 1.0e+308, 1.0e+308]\n", r"bounds\[2\] is 1e\+308, beyond the coordinate limit "
                                            r"±1e\+12 map units"),
    ("{\"bounds\": [0, 0, 1e308, 1e308]}", r"bounds\[2\] is 1e\+308, beyond the coordinate limit"),
    ("bounds: [0, 0, 9, 9]\nobstacles:\n  - [[1, 1], [1.0e+13, 1], [1, 2]]\n",
     r"obstacles\[0\] vertex 1\[0\] is 1e\+13, beyond the coordinate limit ±1e\+12"),
    ("bounds: [0, 0, 9, 9]\nstart: [-2.0e+12, 1]\n", r"start\[0\] is -2e\+12, beyond the coordinate limit"),
    # A huge radius buffered the obstacles into NaN (GEOSException from buffer).
    ("bounds: [0, 0, 9, 9]\nobstacles: [[[1, 1], [2, 1], [2, 2]]]\nrobot_radius: 1.0e+308\n",
     r"robot_radius 1e\+308 leaves no free space inside the border \(it exceeds half the border's "
     r"smaller side, 4\.5"),
    # An integer beyond the float range (OverflowError from float()).
    ("bounds: [0, 0, 1" + "0" * 400 + ", 1]\n", r"bounds\[2\] must be finite, got an integer of 1329 bits"),
    # Scalars PyYAML's constructors cannot convert (ValueError, or KeyError, IndexError,
    # AttributeError for explicit tags), named with their line.
    ("name: x\nbounds: 2001-13-45\n", r"line 2: cannot read '2001-13-45' as a YAML timestamp: month must "
                                      r"be in 1\.\.12"),
    ("bounds: [0, 0, !!int x1, 1]\n", r"line 1: cannot read 'x1' as a YAML int: invalid literal for int\(\)"),
    ("bounds: [0, 0, 1, 1]\nname: !!bool x\n", r"line 2: cannot read 'x' as a YAML bool$"),
    ("bounds: [0, 0, !!float '', 1]\n", r"line 1: cannot read '' as a YAML float$"),
    ("bounds: [0, 0, 1, 1]\ndescription: !!timestamp soon\n", r"line 2: cannot read 'soon' as a YAML timestamp$"),
    ("{\"bounds\": [0, 0, " + "1" * 5000 + ", 1]}", r"JSON value cannot be read: Exceeds the limit \(4300 digits\)"),
])
def test_bad_polygon_and_yaml_files(tmp_path, text, match):
    path = write(tmp_path / "bad.yaml", text)
    with pytest.raises(InvalidMapError, match=match) as info:
        load_map(path)
    assert str(info.value).startswith(str(path.resolve()))          # every message names the file


@pytest.mark.parametrize("text, match", [
    pytest.param("[" * 100_000, r"JSON nested too deeply to parse \(100,000 levels of \[ and \{\); "
                                r"a map needs at most 6 levels", id="json-100000-brackets"),
    pytest.param("{\"a\": " * 100_000, r"JSON nested too deeply to parse \(100,000 levels",
                 id="json-100000-objects"),
    pytest.param("bounds: " + "[" * 100_000, r"YAML nested too deeply to parse \(100,000 levels",
                 id="yaml-flow-100000-brackets"),
    pytest.param("a:\n" + "".join(" " * i + "-\n" for i in range(1, 3000)),
                 r"YAML nested too deeply to parse; a map needs", id="yaml-block-3000-levels"),
])
def test_too_deeply_nested_documents(tmp_path, text, match):
    # The parsers recurse once per level: they used to raise RecursionError.
    path = write(tmp_path / "deep.json", text)
    with pytest.raises(InvalidMapError, match=match) as info:
        load_map(path)
    assert str(info.value).startswith(str(path.resolve()))


def test_a_yaml_alias_bomb_is_described_in_one_short_line(tmp_path):
    # 19 levels of aliases doubling the list: repr() of it has 2**19 numbers (2**40 at 40
    # levels would exhaust the memory); the message shows a shortened repr.
    levels = ", ".join(["&a0 [0, 0]"] + [f"&a{k} [*a{k - 1}, *a{k - 1}]" for k in range(1, 19)])
    path = write(tmp_path / "bomb.yaml", f"bounds: [{levels}]\n")
    with pytest.raises(InvalidMapError, match=r"bounds must be a list of 4 numbers, got \[\[0, 0\], ") as info:
        load_map(path)
    assert len(str(info.value)) < len(str(path)) + 300


@pytest.mark.parametrize("text, match", [
    ("[BORDER]\n0 0\n1 0\n1 1\n[WALL]\n", r"line 5: unknown block \[WALL\]"),
    ("[BORDER]\n0 0\n1 zero\n", "line 3: expected numbers, got '1 zero'"),
    ("[BORDER]\n0 0\n1 0 2\n", r"line 3: a \[BORDER\] line holds 2 number"),
    ("[BORDER]\n0 0\nnan 0\n1 1\n", r"line 3: non-finite coordinate nan of the \[BORDER\] block"),
    ("[BORDER]\n0 0\n9 0\n9 9\n[OBSTACLE]\n1 1\n2 1\n2 2\n[OBSTACLE]\n3 3\n4 -inf\n",
     "line 11: non-finite coordinate -inf of obstacle 1 in '4 -inf'"),
    ("[SCALE]\n1 2\n[BORDER]\n0 0\n1 0\n1 1\n", r"line 2: a \[SCALE\] line holds 1 number"),
    ("[OBSTACLE]\n0 0\n1 0\n1 1\n", r"no \[BORDER\] block"),
    ("[BORDER]\n0 0\n1 0\n1 1\n[BORDER]\n0 0\n2 0\n2 2\n", r"2 \[BORDER\] blocks \(lines 1, 5\)"),
    ("[BORDER]\n0 0\n1 0\n", r"\[BORDER\] block \(line 1\) needs at least 3 distinct vertices, got 2"),
    ("[BORDER]\n0 0\n1e308 0\n1 1\n", r"line 3: coordinate 1e\+308 of the \[BORDER\] block is beyond the "
                                      r"limit ±1e\+12 map units"),
    ("[BORDER]\n0 0\n9 0\n9 9\n[OBSTACLE]\n1 1\n2 -1e13\n2 2\n",
     r"line 7: coordinate -1e\+13 of obstacle 0 is beyond the limit"),
])
def test_bad_ctu_files(tmp_path, text, match):
    with pytest.raises(InvalidMapError, match=match):
        load_map(write(tmp_path / "bad.txt", text))


@pytest.mark.parametrize("key", ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"])
def test_map_server_missing_key(tmp_path, key):
    path = map_server_yaml(tmp_path, np.full((2, 2), 254, np.uint8), **{key: None})
    if key == "image":
        # Without 'image' the file is not recognisable as a map_server map at all.
        match = "unknown map format"
    else:
        match = rf"missing key\(s\) \['{key}'\]"
    with pytest.raises(InvalidMapError, match=match):
        load_map(path)


@pytest.mark.parametrize("keys, match", [
    ({"image": ""}, "image must be a non-empty file name"),
    ({"image": 5}, "image must be a non-empty file name"),
    ({"resolution": 0}, "resolution must be > 0, got 0"),
    ({"resolution": -0.05}, "resolution must be > 0"),
    ({"resolution": "fine"}, "resolution must be a number, got 'fine'"),
    ({"origin": [0, 0]}, r"origin must be \[x, y, yaw\] \(3 numbers\)"),
    ({"origin": [0, "a", 0]}, r"origin\[1\] must be a number"),
    ({"negate": 2}, "negate must be 0, 1, true or false, got 2"),
    ({"negate": "no"}, "negate must be 0, 1, true or false"),
    ({"occupied_thresh": 1.5}, "occupied_thresh must be <= 1, got 1.5"),
    ({"free_thresh": -0.1}, "free_thresh must be >= 0"),
    ({"free_thresh": 0.7}, r"free_thresh \(0.7\) must be smaller than occupied_thresh \(0.65\)"),
    ({"mode": "binary"}, "mode must be one of trinary, scale, raw, got 'binary'"),
    ({"image": "missing.pgm"}, r"image file .*missing.pgm \(key 'image': 'missing.pgm'\) not found"),
])
def test_map_server_bad_values(tmp_path, keys, match):
    path = map_server_yaml(tmp_path, np.full((2, 2), 254, np.uint8), **keys)
    with pytest.raises(InvalidMapError, match=match) as info:
        load_map(path)
    assert str(info.value).startswith(str(path.resolve()))


def test_map_server_unreadable_images(tmp_path):
    write(tmp_path / "fake.pgm", "not an image")
    path = map_server_yaml(tmp_path, np.zeros((1, 1), np.uint8), name="f", image_name="ok.pgm", image="fake.pgm")
    with pytest.raises(InvalidMapError, match="is not a readable image"):
        load_map(path)
    Image.fromarray(np.zeros((2, 2), dtype=np.float32)).save(tmp_path / "float.tiff")
    path = map_server_yaml(tmp_path, np.zeros((1, 1), np.uint8), name="t", image_name="ok.pgm", image="float.tiff")
    with pytest.raises(InvalidMapError, match="unsupported image mode 'F'"):
        load_map(path)
    path = map_server_yaml(tmp_path, np.zeros((2, 2), np.uint8), name="black")
    with pytest.raises(InvalidMapError, match="every cell of the 2x2 grid is an obstacle"):
        load_map(path)


def png_bytes(width: int, height: int, idat: bytes) -> bytes:
    """A grey 8-bit PNG whose IHDR declares width x height, with ``idat`` as its only data."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", idat) + chunk(b"IEND", b""))


def bmp_bytes(width: int, height: int) -> bytes:
    """The 54-byte header of an 8-bit BMP declaring width x height, plus a few pixel bytes."""
    header = struct.pack("<2sIHHI", b"BM", 54 + 16, 0, 0, 54)
    info = struct.pack("<IiiHHIIiiII", 40, width, height, 1, 8, 0, 16, 2835, 2835, 0, 0)
    return header + info + bytes(16)


_TINY_PIXELS = zlib.compress(b"\x00\xfe\xfe" * 2)


@pytest.mark.parametrize("image, match", [
    # Pillow raised ValueError for these.
    pytest.param(b"P5\n200 abc\n255\n" + b"\xfe" * 64,
                 r"m\.pgm: bad PGM header: height must be a positive integer, got 'abc'", id="pgm-height-abc"),
    pytest.param(b"P2\n2 2\n255\n254 254 x 254\n",
                 r"m\.pgm has bad image data: invalid literal for int\(\) with base 10: b'x'",
                 id="plain-pgm-pixel-x"),
    pytest.param(b"P5\n2 2\n0\n" + bytes(4), r"bad PGM header: maxval must be in 1\.\.65535, got 0",
                 id="pgm-maxval-0"),
    pytest.param(b"P5\n2 2\n70000\n" + bytes(8), r"bad PGM header: maxval must be in 1\.\.65535, got 70000",
                 id="pgm-maxval-70000"),
    pytest.param(b"P6 # comment\n2 -2\n255\n" + bytes(12),
                 r"bad PPM header: height must be a positive integer, got '-2'", id="ppm-negative-height"),
    pytest.param(b"P5\n2 0\n255\n", r"bad PGM header: height must be a positive integer, got 0",
                 id="pgm-height-0"),
    pytest.param(b"P5\n2", r"the PGM header ends before its height", id="pgm-truncated-header"),
    pytest.param(b"P5\n2 2\n00000000255\n" + bytes(4), r"has bad image data: Token too long in file header: "
                                                      r"00000000255", id="pgm-token-too-long"),
    # Pillow raised DecompressionBombError while opening; the header alone is read now.
    pytest.param(b"P5\n100000 100000\n255\n" + bytes(64),
                 r"m\.pgm declares 100000 x 100000 = 10,000,000,000 pixels, more than the limit of 64,000,000",
                 id="pgm-100000-squared"),
    pytest.param(png_bytes(100_000, 100_000, _TINY_PIXELS),
                 r"m\.pgm declares 100000 x 100000 = 10,000,000,000 pixels, more than the limit", id="png-100000-squared"),
    pytest.param(bmp_bytes(100_000, -100_000),
                 r"m\.pgm declares 100000 x 100000 = 10,000,000,000 pixels, more than the limit", id="bmp-100000-squared"),
    # Pillow's PNG reader raised SyntaxError on a chunk found broken while decoding (IEND cut
    # off; a chunk of a garbage type follows the unfinished IDAT).
    pytest.param(png_bytes(2, 2, _TINY_PIXELS[:6])[:-12] + b"\x00\x00\x00\x04\xa2\x1f\xabk" + bytes(8),
                 r"has bad image data: broken PNG file", id="png-broken-chunk"),
])
def test_map_server_malformed_image_headers_and_pixels(tmp_path, image, match):
    path = map_server_yaml(tmp_path, np.zeros((1, 1), np.uint8))
    (tmp_path / "m.pgm").write_bytes(image)        # whatever the extension, the content decides
    with pytest.raises(InvalidMapError, match=match) as info:
        load_map(path)
    assert str(info.value).startswith(f"{path.resolve()}: image file {tmp_path / 'm.pgm'}")


def test_map_server_pixel_limit_is_checked_before_decoding(tmp_path, monkeypatch):
    monkeypatch.setattr(maps_module, "MAX_IMAGE_PIXELS", 6)
    assert load_map(map_server_yaml(tmp_path, np.full((2, 3), 254, np.uint8))).world.bounds == (0, 0, 3, 2)
    for image_name in ("m.pgm", "m.png", "m.bmp", "m.tiff"):     # own header reading / Pillow's
        path = map_server_yaml(tmp_path, np.full((3, 3), 254, np.uint8), image_name=image_name)
        with pytest.raises(InvalidMapError, match=rf"{image_name} declares 3 x 3 = 9 pixels, more than the limit of 6"):
            load_map(path)
    def no_decoding(*args, **kwargs):
        raise AssertionError("pixels decoded")
    monkeypatch.setattr(maps_module.Image, "open", no_decoding)
    with pytest.raises(InvalidMapError, match="declares 3 x 3 = 9 pixels"):
        load_map(map_server_yaml(tmp_path, np.full((3, 3), 254, np.uint8)))


def test_map_server_grid_beyond_the_coordinate_limit(tmp_path):
    path = map_server_yaml(tmp_path, np.full((2, 2), 254, np.uint8))
    huge = write(tmp_path / "huge.yaml", path.read_text().replace("resolution: 1.0", "resolution: 1.0e+308"))
    with pytest.raises(InvalidMapError, match=r"huge\.yaml: the 2 x 2 grid at resolution 1e\+308 from origin "
                                              r"\(0, 0\) reaches a coordinate of inf, beyond the limit ±1e\+12 m"):
        load_map(huge)
    far = write(tmp_path / "far.yaml", path.read_text().replace("origin: [0.0, 0.0, 0.0]",
                                                                "origin: [-1.0e+13, 0.0, 0.0]"))
    with pytest.raises(InvalidMapError, match=r"from origin \(-1e\+13, 0\) reaches a coordinate of 1e\+13"):
        load_map(far)


def test_grid_limits_apply_to_occupancy_data_too(monkeypatch):
    # The same limits guard OccupancyGrid messages (the ROS node calls grid_world directly).
    monkeypatch.setattr(occupancy_module, "MAX_GRID_CELLS", 12)
    assert grid_world(np.zeros((3, 4), np.int8), 1.0).bounds == (0, 0, 4, 3)
    with pytest.raises(InvalidMapError, match=r"the occupancy grid has 4 x 4 = 16 cells, more than the limit of 12"):
        grid_world(np.zeros((4, 4), np.int8), 1.0)
    with pytest.raises(InvalidMapError, match=r"4 x 4 = 16 cells"):
        occupancy_to_polygons(np.zeros((4, 4), bool), 1.0)
    with pytest.raises(InvalidMapError, match=r"the 3 x 4 grid at resolution 1e\+308 from origin \(0, 0\) "
                                              r"reaches a coordinate of inf"):
        grid_world(np.zeros((3, 4), np.int8), 1e308)
    with pytest.raises(InvalidMapError, match=r"resolution 1 from origin \(0, 1e\+308\) reaches a coordinate of 1e\+308"):
        occupancy_to_polygons(np.ones((2, 2), bool), 1.0, (0.0, 1e308))
    with pytest.raises(InvalidMapError, match=r"robot_radius 1e\+308 leaves no free space"):
        grid_world(np.zeros((3, 4), np.int8), 1.0, robot_radius=1e308)


@pytest.mark.parametrize("radius, match", [
    (-1.0, "robot_radius argument must be >= 0"),
    (float("nan"), "robot_radius argument must be finite"),
    ("1", "robot_radius argument must be a number"),
    (True, "robot_radius argument must be a number"),
])
def test_bad_robot_radius_argument(radius, match):
    with pytest.raises(InvalidMapError, match=match):
        load_map(bundled_map("narrow_passage"), robot_radius=radius)
    with pytest.raises(InvalidMapError, match="unknown_is_obstacle must be a bool"):
        load_map(bundled_map("office"), unknown_is_obstacle="no")


def test_maps_and_occupancy_do_not_import_rclpy():
    code = ("import sys, moea_planner.maps, moea_planner.core.occupancy; "
            "sys.exit(1 if 'rclpy' in sys.modules else 0)")
    result = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
                            env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=120)
    assert result.returncode == 0, result.stderr
