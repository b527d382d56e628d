"""Map files -> :class:`~moea_planner.core.world.World` (the polygon workspace of paper §3).

Three formats, told apart by content (not by file extension):

* **polygon YAML/JSON** — a mapping with ``bounds: [xmin, ymin, xmax, ymax]`` or
  ``border: [[x, y], ...]``, ``obstacles: [[[x, y], ...], ...]`` (an obstacle may also be
  ``{exterior: [[x, y], ...], holes: [[[x, y], ...], ...]}``) and optional ``start``,
  ``goal``, ``robot_radius``, ``name``, ``description``.
* **CTU IMR text map** — ``[SCALE]`` / ``[BORDER]`` / ``[OBSTACLE]`` blocks of ``x y`` lines
  (the collection the paper's scenarios come from); coordinates are used as written and the
  scale is ignored.
* **ROS map_server YAML** — ``image``, ``resolution``, ``origin: [x, y, yaw]``, ``negate``,
  ``occupied_thresh``, ``free_thresh``, optional ``mode`` (trinary | scale | raw), plus a
  PGM/PNG/BMP image next to it. Pixels become OccupancyGrid values exactly as nav2's
  ``map_io`` computes them, then :func:`~moea_planner.core.occupancy.grid_world` turns cells
  with value >= 65 (and unknown cells unless ``unknown_is_obstacle=False``) into obstacles.

Every malformed input raises :class:`~moea_planner.core.errors.InvalidMapError` whose message
starts with the file name and names the offending key, line or value. That includes input
beyond the limits: coordinates beyond ±:data:`~moea_planner.core.world.COORDINATE_LIMIT`
(1e12 map units), images of more than :data:`MAX_IMAGE_PIXELS` (64 000 000) pixels (refused
from the header, before decoding), documents nested too deeply for the parsers.
"""
from __future__ import annotations

import json
import math
import re
import reprlib
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from PIL import Image, UnidentifiedImageError

from .core.errors import InvalidMapError
from .core.occupancy import MAX_GRID_CELLS, grid_world
from .core.world import COORDINATE_LIMIT, World

#: Directory of the maps bundled with the package.
DATA_DIR = Path(__file__).resolve().parent / "data"
#: Names of the bundled maps, for :func:`bundled_map`.
BUNDLED_MAPS = ("scenario_e", "narrow_passage", "office")
#: Largest map file read (bytes), far above any polygon map's text: a bigger file is most
#: likely not a map, and reading it whole would only fill the memory.
MAX_MAP_FILE_BYTES = 256 * 2**20

_POLYGON_KEYS = ("name", "description", "bounds", "border", "obstacles", "start", "goal",
                 "robot_radius")
_MAP_SERVER_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
_MAP_SERVER_MODES = ("trinary", "scale", "raw")
_CTU_TAGS = ("SCALE", "BORDER", "OBSTACLE")
#: OccupancyGrid value from which a cell of a map_server map is an obstacle (as grid_world).
_OCCUPIED_THRESHOLD = 65
#: GraphicsMagick (which nav2's map_io uses) stores channels as 16-bit quanta.
_QUANTUM_MAX = 65535.0
#: Largest image read, pixels: :data:`~moea_planner.core.occupancy.MAX_GRID_CELLS`
#: (64 000 000 = 8000 x 8000, four times the 4000 x 4000 benchmark maps), checked from the
#: header before any pixel is decoded. It is below Pillow's default decompression-bomb
#: threshold (``PIL.Image.MAX_IMAGE_PIXELS`` = 89 478 485, which this module leaves alone),
#: so Pillow does not warn about an image this module accepts.
MAX_IMAGE_PIXELS = MAX_GRID_CELLS
#: Bytes of an image file searched for its PNM header (comments included).
_IMAGE_HEAD_BYTES = 1 << 20
_PNM_KINDS = {b"P1": "PBM", b"P2": "PGM", b"P3": "PPM", b"P4": "PBM", b"P5": "PGM", b"P6": "PPM",
              b"Pf": "PFM"}
#: One PNM header field after optional whitespace and ``#`` comments.
_PNM_FIELD = re.compile(rb"(?:\s+|#[^\r\n]*)*([^\s#]*)")
#: Short reprs in messages: a huge or deeply nested value (a YAML alias bomb) stays one line.
_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxtuple, _SHORT.maxdict = 3, 8, 8, 8
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 80, 80, 40


@dataclass(frozen=True, eq=False)
class MapSpec:
    """A loaded map.

    Attributes:
        world: the workspace.
        start, goal: (2,) float64 from the file, or None when the file has none (CTU and
            map_server files never do).
        name: the file's ``name`` key, else the file name without extension.
        path: the resolved path of the map file.
        format: ``"polygon"``, ``"ctu"`` or ``"map_server"``.
    """

    world: World
    start: np.ndarray | None
    goal: np.ndarray | None
    name: str
    path: Path
    format: str = "polygon"


def bundled_map(name: str) -> Path:
    """Path of a map shipped with the package (one of :data:`BUNDLED_MAPS`)."""
    if name not in BUNDLED_MAPS:
        raise InvalidMapError(f"no bundled map {name!r}; bundled maps: {', '.join(BUNDLED_MAPS)}")
    return DATA_DIR / f"{name}.yaml"


def load_map(path: str | Path, *, robot_radius: float | None = None,
             unknown_is_obstacle: bool = True) -> MapSpec:
    """Read a map file of any supported format.

    Args:
        path: the map file (polygon YAML/JSON, CTU text, or map_server YAML).
        robot_radius: obstacle inflation in map units (metres for map_server maps); overrides
            the file's ``robot_radius``; None = the file's value, else 0.
        unknown_is_obstacle: map_server maps only: whether unknown cells are obstacles.

    Raises:
        InvalidMapError: missing or unreadable file, unknown format, syntax error, missing
            key, wrong type or value (the message names the file and the key or line); also a
            coordinate beyond ±1e12 map units (:data:`~moea_planner.core.world.COORDINATE_LIMIT`),
            a robot_radius above half the workspace's smaller side, an image of more than
            :data:`MAX_IMAGE_PIXELS` pixels or with a bad header, a document nested too deeply.
    """
    if robot_radius is not None:
        robot_radius = _number(robot_radius, "robot_radius argument", minimum=0.0)
    if not isinstance(unknown_is_obstacle, (bool, np.bool_)):
        raise InvalidMapError(f"unknown_is_obstacle must be a bool, got {unknown_is_obstacle!r}")
    file = Path(path).expanduser()
    if not file.exists():
        raise InvalidMapError(f"map file not found: {file}")
    if file.is_dir():
        raise InvalidMapError(f"map path is a directory, not a file: {file}")
    if not file.is_file():     # a device, FIFO or socket: reading it could block or never end
        raise InvalidMapError(f"map path is not a regular file: {file}")
    file = file.resolve()
    try:
        size = file.stat().st_size
        if size > MAX_MAP_FILE_BYTES:
            raise InvalidMapError(f"{file}: map file too large ({size:,} bytes; at most "
                                  f"{MAX_MAP_FILE_BYTES:,})")
        raw = file.read_bytes()
    except OSError as exc:
        raise InvalidMapError(f"{file}: cannot read map file: {exc.strerror or exc}") from exc
    if re.match(rb"P[1-6]\s", raw) or raw.startswith(b"\x89PNG\r\n"):
        raise InvalidMapError(f"{file}: this is an image; pass the map_server YAML that "
                              "refers to it (image:, resolution:, origin: ...)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InvalidMapError(f"{file}: not a text map file (not UTF-8 at byte {exc.start}); "
                              "for an image pass the map_server YAML that refers to it") from exc
    try:
        if _looks_like_ctu(text):
            return _load_ctu(text, file, robot_radius)
        doc = _parse_document(text, file)
        if "image" in doc:
            return _load_map_server(doc, file, robot_radius, bool(unknown_is_obstacle))
        if any(key in doc for key in ("bounds", "border", "obstacles")):
            return _load_polygons(doc, file, robot_radius)
        raise InvalidMapError(
            f"unknown map format: top-level keys {sorted(map(str, doc))} match neither a polygon "
            "map (bounds/border, obstacles) nor a map_server map (image, resolution, origin, ...)")
    except InvalidMapError as exc:
        message = str(exc)
        if message.startswith(str(file)):
            raise
        raise InvalidMapError(f"{file}: {message}") from exc


# ---------------------------------------------------------------------------- parsing
class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate mapping keys (PyYAML silently keeps the last) and
    reports a scalar it cannot convert as InvalidMapError with its line (see
    :func:`_checked_scalar`)."""


def _construct_unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if isinstance(key, str):
            if key in seen:
                raise InvalidMapError(f"duplicate key {key!r} at line {key_node.start_mark.line + 1}")
            seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _construct_unique_mapping)


def _checked_scalar(kind: str, convert):
    """PyYAML's constructor of ``!!kind`` scalars, with its failures on a malformed scalar as
    InvalidMapError: ValueError (``2001-13-45`` read as a date, an integer of more than 4300
    digits, ``!!int abc``), OverflowError, and, for explicitly tagged scalars the resolver never
    matched, KeyError (``!!bool x``), IndexError (``!!int ""``), AttributeError
    (``!!timestamp x``)."""
    def construct(loader: _UniqueKeyLoader, node: yaml.ScalarNode):
        try:
            return convert(loader, node)
        except (ValueError, OverflowError, KeyError, IndexError, AttributeError) as exc:
            detail = f": {exc}" if isinstance(exc, (ValueError, OverflowError)) else ""
            raise InvalidMapError(f"line {node.start_mark.line + 1}: cannot read "
                                  f"{_SHORT.repr(node.value)} as a YAML {kind}{detail}") from exc
    return construct


for _kind in ("bool", "int", "float", "timestamp"):
    _UniqueKeyLoader.add_constructor(
        f"tag:yaml.org,2002:{_kind}",
        _checked_scalar(_kind, getattr(yaml.constructor.SafeConstructor, f"construct_yaml_{_kind}")))


def _unique_json_object(pairs: list) -> dict:
    doc = {}
    for key, value in pairs:
        if key in doc:
            raise InvalidMapError(f"duplicate key {key!r}")
        doc[key] = value
    return doc


def _parse_document(text: str, file: Path) -> dict:
    doc = None
    if text.lstrip().startswith(("{", "[")):
        try:
            doc = json.loads(text, object_pairs_hook=_unique_json_object)
        except json.JSONDecodeError as exc:
            json_error = exc
            try:                                  # a YAML flow mapping / sequence too
                doc = yaml.load(text, Loader=_UniqueKeyLoader)
            except (yaml.YAMLError, RecursionError):
                raise InvalidMapError(f"{file}: JSON syntax error at line {json_error.lineno}, "
                                      f"column {json_error.colno}: {json_error.msg}") from json_error
        except RecursionError:
            raise InvalidMapError(_too_deep(text, file, "JSON")) from None
        except InvalidMapError:
            raise
        except ValueError as exc:     # not a syntax error: an integer of more than 4300 digits
            raise InvalidMapError(f"{file}: JSON value cannot be read: {exc}") from exc
    else:
        try:
            doc = yaml.load(text, Loader=_UniqueKeyLoader)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise InvalidMapError(f"{file}: YAML syntax error{where}: {problem}") from exc
        except RecursionError:
            raise InvalidMapError(_too_deep(text, file, "YAML")) from None
    if doc is None:
        raise InvalidMapError(f"{file}: the map file is empty")
    if not isinstance(doc, dict):
        raise InvalidMapError(
            f"{file}: expected a mapping of keys at the top level, got a {type(doc).__name__}")
    return doc


def _too_deep(text: str, file: Path, kind: str) -> str:
    """The message for a document whose nesting exhausted the parser's recursion (PyYAML and
    json recurse once per level). The depth shown counts brackets, strings included; it is
    only given when brackets explain the failure (block YAML nests by indentation)."""
    data = text.encode("utf-8", "replace")
    depth = deepest = 0
    for start in range(0, len(data), 1 << 20):     # 1 MiB at a time: a bounded temporary
        codes = np.frombuffer(data, np.uint8, count=min(1 << 20, len(data) - start), offset=start)
        running = depth + np.cumsum((codes == ord("[")).astype(np.int64) + (codes == ord("{"))
                                    - (codes == ord("]")) - (codes == ord("}")))
        deepest, depth = max(deepest, int(running.max())), int(running[-1])
    nested = f" ({deepest:,} levels of [ and {{)" if deepest > 100 else ""
    return (f"{file}: {kind} nested too deeply to parse{nested}; a map needs at most 6 levels "
            "of lists and mappings")


def _looks_like_ctu(text: str) -> bool:
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            return bool(re.fullmatch(r"\[[A-Za-z_]+\]", line))
    return False


# ---------------------------------------------------------------------------- value checks
def _describe(value) -> str:
    if isinstance(value, str) and re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+", value.strip()):
        return (f"the string {value!r} (YAML 1.1 reads exponent numbers without a decimal "
                "point as text: write 1.0e3, not 1e3)")
    if isinstance(value, int) and value.bit_length() > 128:   # repr() refuses > 4300 digits
        return f"an integer of {value.bit_length()} bits (int)"
    return f"{_SHORT.repr(value)} ({type(value).__name__})"


def _is_number(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def _number(value, key: str, *, minimum: float | None = None, maximum: float | None = None,
            strict_minimum: bool = False) -> float:
    if not _is_number(value):
        raise InvalidMapError(f"{key} must be a number, got {_describe(value)}")
    try:
        value = float(value)
    except OverflowError:                           # an integer beyond the float range
        raise InvalidMapError(f"{key} must be finite, got {_describe(value)}") from None
    if not math.isfinite(value):
        raise InvalidMapError(f"{key} must be finite, got {value!r}")
    if minimum is not None and (value < minimum or (strict_minimum and value == minimum)):
        raise InvalidMapError(f"{key} must be {'>' if strict_minimum else '>='} {minimum:g}, got {value:g}")
    if maximum is not None and value > maximum:
        raise InvalidMapError(f"{key} must be <= {maximum:g}, got {value:g}")
    return value


def _point(value, key: str, size: int = 2) -> np.ndarray:
    """``size`` coordinates, each finite and within ±COORDINATE_LIMIT (as World requires)."""
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise InvalidMapError(f"{key} must be a list of {size} numbers, got {_describe(value)}")
    point = np.array([_number(v, f"{key}[{k}]") for k, v in enumerate(value)], dtype=float)
    for k, v in enumerate(point):
        if abs(v) > COORDINATE_LIMIT:
            raise InvalidMapError(f"{key}[{k}] is {v:g}, beyond the coordinate limit "
                                  f"±{COORDINATE_LIMIT:g} map units")
    return point


def _ring_coordinates(value, key: str) -> list[list[float]]:
    if not isinstance(value, (list, tuple)):
        raise InvalidMapError(f"{key} must be a list of [x, y] vertices, got {_describe(value)}")
    return [_point(v, f"{key} vertex {k}").tolist() for k, v in enumerate(value)]


def _border(coords: list, where: str) -> list:
    # Checked here because World.from_coordinates would first warn "border skipped".
    distinct = len({tuple(v) for v in coords})
    if distinct < 3:
        raise InvalidMapError(f"{where} needs at least 3 distinct vertices, got {distinct}")
    return coords


def _obstacle(value, index: int):
    key = f"obstacles[{index}]"
    if isinstance(value, dict):
        unknown = sorted(set(map(str, value)) - {"exterior", "holes"})
        if unknown:
            raise InvalidMapError(f"{key} has unknown key(s) {unknown}; expected 'exterior' and optional 'holes'")
        if "exterior" not in value:
            raise InvalidMapError(f"{key} must have an 'exterior' list of [x, y] vertices")
        holes = value.get("holes") or []
        if not isinstance(holes, (list, tuple)):
            raise InvalidMapError(f"{key}.holes must be a list of rings, got {_describe(holes)}")
        return {"exterior": _ring_coordinates(value["exterior"], f"{key}.exterior"),
                "holes": [_ring_coordinates(h, f"{key}.holes[{k}]") for k, h in enumerate(holes)]}
    return _ring_coordinates(value, key)


# ---------------------------------------------------------------------------- formats
def _load_polygons(doc: dict, file: Path, robot_radius: float | None) -> MapSpec:
    unknown = sorted(str(k) for k in doc if k not in _POLYGON_KEYS)
    if unknown:
        raise InvalidMapError(f"unknown key(s) {unknown} in a polygon map; allowed: {', '.join(_POLYGON_KEYS)}")
    name = doc.get("name", file.stem)
    if not isinstance(name, str) or not name.strip():
        raise InvalidMapError(f"name must be a non-empty string, got {_describe(name)}")
    if "description" in doc and not isinstance(doc["description"], str):
        raise InvalidMapError(f"description must be a string, got {_describe(doc['description'])}")
    has_bounds, has_border = "bounds" in doc, "border" in doc
    if has_bounds == has_border:
        raise InvalidMapError("give exactly one of 'bounds' [xmin, ymin, xmax, ymax] or "
                              "'border' [[x, y], ...] for the workspace"
                              + (" (both are present)" if has_bounds else ""))
    bounds = _point(doc["bounds"], "bounds", size=4).tolist() if has_bounds else None
    border = _border(_ring_coordinates(doc["border"], "border"), "border") if has_border else None
    obstacles = doc.get("obstacles")
    if obstacles is None:
        obstacles = []
    if not isinstance(obstacles, (list, tuple)):
        raise InvalidMapError(f"obstacles must be a list of polygons, got {_describe(obstacles)}")
    polygons = [_obstacle(o, k) for k, o in enumerate(obstacles)]
    endpoints = {key: (_point(doc[key], key) if doc.get(key) is not None else None)
                 for key in ("start", "goal")}
    if robot_radius is None:
        robot_radius = (_number(doc["robot_radius"], "robot_radius", minimum=0.0)
                        if doc.get("robot_radius") is not None else 0.0)
    world = World.from_coordinates(polygons, bounds=bounds, border=border, robot_radius=robot_radius)
    return MapSpec(world, endpoints["start"], endpoints["goal"], name.strip(), file, "polygon")


def _load_ctu(text: str, file: Path, robot_radius: float | None) -> MapSpec:
    """CTU IMR text map: tag lines then one ``x y`` vertex per line."""
    blocks: list[tuple[str, int, list]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        tag = re.fullmatch(r"\[([A-Za-z_]+)\]", line)
        if tag:
            name = tag.group(1).upper()
            if name not in _CTU_TAGS:
                raise InvalidMapError(f"line {number}: unknown block [{tag.group(1)}]; "
                                      f"expected one of {', '.join(f'[{t}]' for t in _CTU_TAGS)}")
            blocks.append((name, number, []))
            continue
        if not blocks:
            raise InvalidMapError(f"line {number}: data {line!r} before the first [BORDER]/[OBSTACLE] tag")
        try:
            values = [float(v) for v in line.replace(",", " ").replace(";", " ").split()]
        except ValueError:
            raise InvalidMapError(f"line {number}: expected numbers, got {line!r}") from None
        kind = blocks[-1][0]
        owner = (f"obstacle {sum(b[0] == 'OBSTACLE' for b in blocks) - 1}"
                 if kind == "OBSTACLE" else f"the [{kind}] block")
        if not all(math.isfinite(v) for v in values):
            raise InvalidMapError(f"line {number}: non-finite coordinate "
                                  f"{next(v for v in values if not math.isfinite(v))!r} of {owner} "
                                  f"in {line!r}")
        expected = 1 if kind == "SCALE" else 2
        if len(values) != expected:
            raise InvalidMapError(f"line {number}: a [{kind}] line holds {expected} number(s), got {line!r}")
        far = [v for v in values if abs(v) > COORDINATE_LIMIT]
        if far and kind != "SCALE":             # the scale is ignored, any finite one will do
            raise InvalidMapError(f"line {number}: coordinate {far[0]:g} of {owner} is beyond the "
                                  f"limit ±{COORDINATE_LIMIT:g} map units")
        blocks[-1][2].append(values)
    borders = [b for b in blocks if b[0] == "BORDER"]
    if not borders:
        raise InvalidMapError("no [BORDER] block: the workspace boundary is missing")
    if len(borders) > 1:
        raise InvalidMapError(f"{len(borders)} [BORDER] blocks (lines {', '.join(str(b[1]) for b in borders)}); "
                              "expected one")
    for kind, number, rows in blocks:
        if kind == "SCALE" and len(rows) != 1:
            raise InvalidMapError(f"line {number}: [SCALE] holds one number, got {len(rows)} lines")
    obstacles = [rows for kind, _, rows in blocks if kind == "OBSTACLE"]
    border = _border(borders[0][2], f"[BORDER] block (line {borders[0][1]})")
    world = World.from_coordinates(obstacles, border=border,
                                   robot_radius=0.0 if robot_radius is None else robot_radius)
    return MapSpec(world, None, None, file.stem, file, "ctu")


def _load_map_server(doc: dict, file: Path, robot_radius: float | None,
                     unknown_is_obstacle: bool) -> MapSpec:
    missing = [key for key in _MAP_SERVER_REQUIRED if key not in doc]
    if missing:
        raise InvalidMapError(f"map_server map is missing key(s) {missing} "
                              f"(required: {', '.join(_MAP_SERVER_REQUIRED)})")
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise InvalidMapError(f"image must be a non-empty file name, got {_describe(image)}")
    resolution = _number(doc["resolution"], "resolution", minimum=0.0, strict_minimum=True)
    origin = doc["origin"]
    if not isinstance(origin, (list, tuple)) or len(origin) != 3:
        raise InvalidMapError(f"origin must be [x, y, yaw] (3 numbers), got {_describe(origin)}")
    x0, y0, yaw = (_number(v, f"origin[{k}]") for k, v in enumerate(origin))
    negate = doc["negate"]
    if isinstance(negate, bool) or (_is_number(negate) and negate in (0, 1)):
        negate = bool(negate)
    else:
        raise InvalidMapError(f"negate must be 0, 1, true or false, got {_describe(negate)}")
    occupied = _number(doc["occupied_thresh"], "occupied_thresh", minimum=0.0, maximum=1.0)
    free = _number(doc["free_thresh"], "free_thresh", minimum=0.0, maximum=1.0)
    if not free < occupied:
        raise InvalidMapError(f"free_thresh ({free:g}) must be smaller than occupied_thresh ({occupied:g})")
    mode = doc.get("mode", "trinary")
    if mode not in _MAP_SERVER_MODES:
        raise InvalidMapError(f"mode must be one of {', '.join(_MAP_SERVER_MODES)}, got {_describe(mode)}")
    image_path = Path(image).expanduser()
    if not image_path.is_absolute():
        image_path = file.parent / image_path
    if not image_path.is_file():
        raise InvalidMapError(f"image file {image_path} (key 'image': {image!r}) not found")
    try:
        channels, alpha = _read_image(image_path)
        data = occupancy_from_pixels(channels, alpha, mode=mode, negate=negate,
                                     occupied_thresh=occupied, free_thresh=free)
        world = grid_world(np.flipud(data), resolution, (x0, y0), yaw=yaw,
                           occupied_threshold=_OCCUPIED_THRESHOLD,
                           unknown_is_obstacle=unknown_is_obstacle,
                           robot_radius=0.0 if robot_radius is None else robot_radius)
    except MemoryError:     # an image within MAX_IMAGE_PIXELS on a machine short of memory
        raise InvalidMapError(f"image file {image_path}: not enough memory to turn its pixels "
                              "into a map") from None
    return MapSpec(world, None, None, file.stem, file, "map_server")


# ---------------------------------------------------------------------------- images
def _read_image(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Colour channels (H, W, C) and alpha (H, W) or None, as 16-bit quanta (0..65535) float64.

    Row 0 is the image's top row. Grey images have one channel; palette and bilevel images are
    expanded as GraphicsMagick reads them.

    An image of more than :data:`MAX_IMAGE_PIXELS` pixels is refused before any pixel is
    decoded: from this module's own reading of the header for PNM (PBM/PGM/PPM), PNG and BMP
    files, from Pillow's lazily opened header for other formats. For those, Pillow's own
    decompression-bomb check runs first while opening: beyond twice its
    ``PIL.Image.MAX_IMAGE_PIXELS`` it raises (reported here as too large), between once and
    twice it warns before this module refuses the image.
    """
    try:
        with path.open("rb") as fp:
            head = fp.read(_IMAGE_HEAD_BYTES)
    except OSError as exc:
        raise InvalidMapError(f"image file {path} cannot be read: {exc.strerror or exc}") from exc
    size = _header_size(path, head)
    if size is not None:
        _check_pixel_count(path, *size)
    try:
        with Image.open(path) as img:
            _check_pixel_count(path, *img.size)
            img.load()
            mode = img.mode
            if mode == "P":
                img = img.convert("RGBA" if "transparency" in img.info else "RGB")
            elif mode == "PA":
                img = img.convert("RGBA")
            elif mode == "1":
                img = img.convert("L")
            elif mode in ("L", "RGB") and "transparency" in img.info:
                img = img.convert("LA" if mode == "L" else "RGBA")
            mode = img.mode
            pixels = np.asarray(img)
    except InvalidMapError:
        raise
    except UnidentifiedImageError:
        raise InvalidMapError(f"image file {path} is not a readable image (PGM, PNG or BMP expected)") from None
    except Image.DecompressionBombError as exc:
        raise InvalidMapError(f"image file {path} is too large ({exc}); at most "
                              f"{MAX_IMAGE_PIXELS:,} pixels are read") from None
    except (ValueError, SyntaxError) as exc:
        # ValueError: Pillow's PNM reader (a bad header field or pixel token); SyntaxError:
        # its PNG reader on a broken chunk found while decoding.
        raise InvalidMapError(f"image file {path} has bad image data: {_pillow_message(exc)}") from None
    except OSError as exc:
        raise InvalidMapError(f"image file {path} cannot be read: {exc}") from exc
    if mode in ("I;16", "I;16B", "I;16L", "I"):
        if pixels.min() < 0 or pixels.max() > 65535:
            raise InvalidMapError(f"image file {path}: 32-bit pixel values are not supported")
        return pixels.astype(np.float64)[..., None], None
    if mode not in ("L", "LA", "RGB", "RGBA"):
        raise InvalidMapError(f"image file {path}: unsupported image mode {mode!r} "
                              "(use 8-bit grey, grey+alpha, RGB or RGBA)")
    quanta = pixels.astype(np.float64) * 257.0          # 8-bit -> 16-bit quantum
    if quanta.ndim == 2:
        quanta = quanta[..., None]
    if mode in ("LA", "RGBA"):
        return quanta[..., :-1], quanta[..., -1]
    return quanta, None


def _header_size(path: Path, head: bytes) -> tuple[int, int] | None:
    """(width, height) declared by the header of a PNM, PNG or BMP file; None for another
    format (Pillow reads its header). A malformed PNM header raises InvalidMapError naming
    the field, where Pillow would raise a bare ValueError."""
    magic = head[:2]
    if magic in _PNM_KINDS and head[2:3].isspace():
        kind = _PNM_KINDS[magic]
        extra = {b"P1": (), b"P4": (), b"Pf": ("scale",)}.get(magic, ("maxval",))
        values, pos = {}, 2
        for field in ("width", "height", *extra):
            match = _PNM_FIELD.match(head, pos)
            token, pos = match.group(1), match.end()
            if not token:
                raise InvalidMapError(f"image file {path}: the {kind} header ends before its {field}")
            if field == "scale":                    # PFM: a float, left to Pillow
                break
            shown = token[:20].decode("latin-1") + ("..." if len(token) > 20 else "")
            if not token.isdigit() or len(token) > 18:
                raise InvalidMapError(f"image file {path}: bad {kind} header: {field} must be "
                                      f"a positive integer, got {shown!r}")
            values[field] = int(token)
            if field == "maxval" and not 1 <= values[field] <= 65535:
                raise InvalidMapError(f"image file {path}: bad {kind} header: maxval must be in "
                                      f"1..65535, got {values[field]}")
            if field != "maxval" and values[field] == 0:
                raise InvalidMapError(f"image file {path}: bad {kind} header: {field} must be "
                                      "a positive integer, got 0")
        return values["width"], values["height"]
    if head.startswith(b"\x89PNG\r\n\x1a\n") and head[12:16] == b"IHDR" and len(head) >= 24:
        return struct.unpack(">II", head[16:24])
    if head.startswith(b"BM") and len(head) >= 26:
        if struct.unpack("<I", head[14:18])[0] == 12:        # OS/2 BITMAPCOREHEADER
            width, height = struct.unpack("<HH", head[18:22])
        else:
            width, height = struct.unpack("<ii", head[18:26])
        return abs(width), abs(height)                     # a negative height is top-down
    return None


def _check_pixel_count(path: Path, width: int, height: int) -> None:
    if width * height > MAX_IMAGE_PIXELS:
        raise InvalidMapError(f"image file {path} declares {width} x {height} = {width * height:,} "
                              f"pixels, more than the limit of {MAX_IMAGE_PIXELS:,}")


def _pillow_message(exc: Exception) -> str:
    """Pillow's message, whose argument is sometimes bytes (b"Token too long ..."), cut to
    one readable line."""
    text = exc.args[0] if exc.args else exc
    text = text.decode("latin-1") if isinstance(text, bytes) else str(text)
    return text if len(text) <= 200 else text[:200] + "..."


def occupancy_from_pixels(channels: np.ndarray, alpha: np.ndarray | None, *, mode: str = "trinary",
                          negate: bool = False, occupied_thresh: float = 0.65,
                          free_thresh: float = 0.25) -> np.ndarray:
    """OccupancyGrid values of image pixels, as nav2's ``map_io::loadMapFromFile`` computes them.

    Args:
        channels: (H, W, C) colour channels as 16-bit quanta 0..65535 (8-bit value × 257);
            C = 1 for grey (counted as three equal RGB channels) or 3 for RGB.
        alpha: (H, W) opacity quanta (65535 = opaque) or None for an image without alpha.
        mode: ``"trinary"`` (alpha averaged in with the colours), ``"scale"`` (non-opaque
            pixels unknown, values between the thresholds scaled to 0..100) or ``"raw"``
            (value = round(brightness × 255) when in 0..100, else unknown; negate ignored).
        negate: whether black means free.
        occupied_thresh, free_thresh: thresholds on the occupancy ``1 - brightness``.

    Returns:
        (H, W) int8 in image row order (row 0 = top): 100 occupied, 0 free, -1 unknown, and
        intermediate values in scale/raw mode.
    """
    if channels.ndim != 3 or channels.shape[-1] not in (1, 3):
        raise InvalidMapError(f"expected (H, W, 1) or (H, W, 3) colour channels, got shape {channels.shape}")
    # Sums of integer quanta are exact; dividing the sum (not averaging twice) matches
    # map_io's ``sum / channels.size()`` bit for bit.
    total = 3.0 * channels[..., 0] if channels.shape[-1] == 1 else channels.sum(axis=-1)
    count = 3.0
    if mode == "trinary" and alpha is not None:
        total = total + alpha                           # map_io averages alpha in
        count = 4.0
    shade = total / count / _QUANTUM_MAX
    occ = shade if negate else 1.0 - shade
    out = np.full(shade.shape, -1, dtype=np.int8)
    if mode == "raw":
        percent = np.floor(shade * 255.0 + 0.5)       # std::round: halves away from zero
        inside = (percent >= 0) & (percent <= 100)
        out[inside] = percent[inside].astype(np.int8)
        return out
    occupied_cell = occupied_thresh < occ
    free_cell = occ < free_thresh
    if mode == "scale":
        opaque = np.ones(shade.shape, dtype=bool) if alpha is None else alpha == _QUANTUM_MAX
        between = opaque & ~occupied_cell & ~free_cell
        scaled = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
        out[between] = scaled[between].astype(np.int8)
        occupied_cell &= opaque
        free_cell &= opaque
    out[occupied_cell] = 100
    out[free_cell] = 0
    return out
