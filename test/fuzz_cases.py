"""Random hostile worlds for fuzzing the planner, and an oracle that judges each call.

Shared by ``test/test_fuzz.py`` (hypothesis picks the structural knobs, a seed the rest) and
``benchmarks/fuzz.py`` (the long mode: knobs and seed from one ``numpy.random.Generator``).
Nothing here imports hypothesis, and the verdict never uses the planner's own predicates
(``World.free``, ``covers`` on the merged free space, ``World.regions``/``pinches``,
``evaluate_path``); only :func:`known_bug`, which puts an already failed case down to a
reproduced bug, looks inside the planner's World.

A case (:func:`make_case`) is a plain-coordinate request: a border (``bounds`` or a polygon),
obstacle specs as :meth:`World.from_coordinates` takes them, start, goal, robot radius, a small
config and the planner seed. Worlds are built in the unit square from *features* (convex,
star-shaped, self-intersecting (bow-ties), holed, spiky/duplicate/collinear vertices,
degenerate, touching along an edge or at a point, overlapping, duplicated, nested, cell grids,
walls with slits of 1e-6–1e-2 of the extent, closed or pinched, slivers 1e-12–1e-7 thin,
obstacles on, across or a narrow gap from the border, near-total cover, 256-gons...) inside a
box or a polygon border, and mapped to an extent of 1e-6–1e6 map units (aspect up to 1e±3)
with origins up to ±1e6; endpoints are free, anywhere, obstacle corners ±1e-9 (absolute or of
the extent) or exactly, on edges, on the border, at feature anchors (pinch points, slit
middles, hole centres, shared edges), outside, or equal to each other. 15 % of the cases have
a robot radius (up to 0.6 of the smaller side), 30 % vary the seeding and operator options.

:func:`run_case` plans it and :func:`judge` applies the oracle rules (see its docstring;
docs/benchmarks.md "Fuzzing" states them too). :func:`reproduction` prints a case as a few
lines of Python.
"""
from __future__ import annotations

import hashlib
import math
import threading
import time
import traceback
import warnings
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box

from moea_planner.core import (ConfigError, EndpointInvalidError, EndpointOccupiedError,
                               EndpointOutsideError, InvalidMapError, MapWarning,
                               NoValidPathError, PlannerConfig, PlannerError, World, plan,
                               shortest_path)

REPO = Path(__file__).resolve().parents[1]

# ----------------------------------------------------------------------------- knobs
#: Structural features a world is made of (weights: how often each is drawn).
FEATURES = {
    "convex": 6, "star": 4, "scramble": 3, "bowtie": 3, "rect": 4, "orthogonal": 3,
    "donut": 3, "spiky": 3, "degenerate": 2, "touch_edge": 4, "pinch": 4, "t_touch": 3,
    "interp_touch": 2, "overlap": 4, "grid": 3, "wall": 5, "border_touch": 4,
    "border_gap": 3, "narrow_pair": 4, "big": 1, "cover_all": 0.3, "circle": 2, "tiny": 2,
    "sliver": 2, "duplicate": 2, "nested": 2,
}
FEATURE_NAMES = tuple(FEATURES)
#: The names repeated by weight: drawing uniformly from it draws by weight (both modes).
FEATURE_POOL = tuple(name for name, w in FEATURES.items() for _ in range(max(1, round(3 * w))))
#: Where an endpoint is put (repeated entries: drawn more often; hypothesis samples the same
#: tuples).
ENDPOINT_KINDS = ("free",) * 9 + ("uniform", "corner", "corner", "edge", "edge", "border",
                                  "anchor", "anchor", "anchor", "outside")
GOAL_ONLY_KINDS = ("same", "near_start")
BORDER_KINDS = ("box",) * 7 + ("box_polygon", "convex", "star")
ORIGIN_KINDS = ("zero", "near", "far")

#: Planner settings drawn per case: small, so that a case takes well under a second.
POPULATIONS = (8, 10, 12)
GENERATIONS = (2, 3, 4)
MAX_PLANNING_TIME = 5.0          # safety net; a case slower than CASE_TIMEOUT fails
CASE_TIMEOUT = 20.0

#: World documents its robot-radius inflation as containing the exact Minkowski sum and
#: exceeding it "by at most 4.5 % anywhere" (GEOS's widest chord, 1.5 x 22.5 degrees,
#: circumscribed: 1 / cos(3 pi / 32)). The oracle uses only these documented bounds, never
#: World's buffer.
RADIUS_SCALE = 1.0 / math.cos(3 * math.pi / 32)

#: World rejects (InvalidMapError) a map whose extent is below this fraction of its largest
#: coordinate's magnitude: below float64's resolution for planning (world.py).
MIN_RELATIVE_EXTENT = 1e-9


@dataclass(frozen=True)
class Knobs:
    """The discrete / structural choices of one case (what hypothesis varies and shrinks)."""

    scale_exp: float = 1.0                   # extent = 10 ** scale_exp map units
    aspect_exp: float = 0.0                  # height = extent * 10 ** aspect_exp
    origin: str = "zero"
    border: str = "box"
    features: tuple = ("convex",)
    start: str = "free"
    goal: str = "free"
    radius: bool = False


def draw_knobs(rng: np.random.Generator) -> Knobs:
    """Knobs for the long mode: the same option tables as the hypothesis strategies."""
    n = int(rng.integers(0, 7))
    feats = tuple(str(FEATURE_POOL[k]) for k in rng.integers(0, len(FEATURE_POOL), n))
    return Knobs(
        scale_exp=float(rng.uniform(-6, 6)),
        aspect_exp=float(rng.choice([0.0, rng.uniform(-1, 1), rng.uniform(-3, 3)])),
        origin=str(rng.choice(ORIGIN_KINDS)),
        border=str(rng.choice(BORDER_KINDS)),
        features=feats,
        start=str(rng.choice(ENDPOINT_KINDS)),
        goal=str(rng.choice(GOAL_ONLY_KINDS)) if rng.random() < 0.05 else str(rng.choice(ENDPOINT_KINDS)),
        radius=bool(rng.random() < 0.15),
    )


@dataclass
class Case:
    """One planning request in plain coordinates (what :func:`reproduction` prints)."""

    obstacles: list
    start: tuple
    goal: tuple
    bounds: tuple | None = None
    border: list | None = None
    robot_radius: float = 0.0
    config: dict = field(default_factory=dict)
    seed: int = 0
    knobs: Knobs | None = None

    def world(self) -> World:
        kw = {"bounds": list(self.bounds)} if self.bounds is not None else {"border": self.border}
        return World.from_coordinates(self.obstacles, robot_radius=self.robot_radius, **kw)

    def planner_config(self) -> PlannerConfig:
        return PlannerConfig(**self.config)


# ----------------------------------------------------------------------------- features
# Each works in the unit square and returns (obstacle specs, anchor points); a spec is a list
# of (x, y) or {"exterior": [...], "holes": [[...], ...]}. Anchors are special points an
# endpoint may be put on: pinch points, slit middles, hole centres, points on shared edges.

def _size(rng, lo=-2.5, hi=-0.7):
    return 10 ** rng.uniform(lo, hi)


def _centre(rng):
    return rng.uniform(0.05, 0.95, 2)


def _gap(rng):
    """A narrow gap, 1e-6 .. 1e-2 of the extent."""
    return 10 ** rng.uniform(-6, -2)


def _rect(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def _convex(rng, c=None, s=None):
    c = _centre(rng) if c is None else c
    s = _size(rng) if s is None else s
    pts = c + s * rng.normal(size=(int(rng.integers(3, 9)), 2))
    hull = shapely.MultiPoint(pts).convex_hull
    if isinstance(hull, Polygon):
        return [tuple(p) for p in np.asarray(hull.exterior.coords)[:-1]]
    return [tuple(p) for p in pts]          # degenerate: World skips it with a MapWarning


def _star(rng, c=None, s=None, k=None):
    c = _centre(rng) if c is None else c
    s = _size(rng) if s is None else s
    k = int(rng.integers(5, 15)) if k is None else k
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    r = s * rng.uniform(0.25, 1.0, k)
    return [tuple(p) for p in c + np.column_stack([r * np.cos(ang), r * np.sin(ang)])]


def f_convex(rng):
    return [_convex(rng)], []


def f_star(rng):
    return [_star(rng)], []


def f_scramble(rng):
    """Random points in random order: usually self-intersecting (World repairs it)."""
    c, s = _centre(rng), _size(rng)
    return [[tuple(p) for p in c + s * rng.uniform(-1, 1, (int(rng.integers(4, 9)), 2))]], []


def f_bowtie(rng):
    c, s = _centre(rng), _size(rng)
    x0, y0, x1, y1 = c[0] - s, c[1] - s * rng.uniform(0.3, 1), c[0] + s, c[1] + s
    if rng.random() < 0.5:
        ring = [(x0, y0), (x1, y1), (x1, y0), (x0, y1)]                # crossing at one point
    else:
        ring = [(x0, y0), (x1, y0), (x0, y1), (x1, y1), (x1, y1 + s), (x0, y1 + s)]
    return [ring], [tuple(c)]


def f_rect(rng):
    c, s = _centre(rng), _size(rng)
    w, h = s * rng.uniform(0.2, 2, 2)
    return [_rect(c[0] - w, c[1] - h, c[0] + w, c[1] + h)], []


def f_orthogonal(rng):
    """An L or U shape (non-convex, axis-aligned)."""
    c, s = _centre(rng), _size(rng)
    x0, y0 = c - s
    x1, y1 = c + s
    t = s * rng.uniform(0.1, 0.8)
    if rng.random() < 0.5:
        ring = [(x0, y0), (x1, y0), (x1, y0 + t), (x0 + t, y0 + t), (x0 + t, y1), (x0, y1)]
        return [ring], [(x0 + t, y0 + t)]
    ring = [(x0, y0), (x1, y0), (x1, y1), (x1 - t, y1), (x1 - t, y0 + t), (x0 + t, y0 + t),
            (x0 + t, y1), (x0, y1)]
    return [ring], [(0.5 * (x0 + x1), 0.5 * (y0 + y1 + t))]


def f_donut(rng):
    """An obstacle with a hole (an enclosed pocket of free space), or a C with a slit."""
    c, s = _centre(rng), _size(rng, -2, -0.8)
    outer = _rect(c[0] - s, c[1] - s, c[0] + s, c[1] + s)
    t = s * rng.uniform(0.2, 0.6)
    hole = _rect(c[0] - t, c[1] - t, c[0] + t, c[1] + t)
    if rng.random() < 0.6:
        if rng.random() < 0.3:          # the hole touches the shell at a corner-point
            hole = [(c[0] - s, c[1] - t), (c[0] - t, c[1] - t), (c[0] - t, c[1] + t)]
        return [{"exterior": outer, "holes": [hole]}], [tuple(c)]
    g = min(_gap(rng), t)               # a C shape: the pocket opens through a slit of width g
    ring = [(c[0] - s, c[1] - s), (c[0] + s, c[1] - s), (c[0] + s, c[1] - g / 2),
            (c[0] + t, c[1] - g / 2), (c[0] + t, c[1] - t), (c[0] - t, c[1] - t),
            (c[0] - t, c[1] + t), (c[0] + t, c[1] + t), (c[0] + t, c[1] + g / 2),
            (c[0] + s, c[1] + g / 2), (c[0] + s, c[1] + s), (c[0] - s, c[1] + s)]
    return [ring], [tuple(c), (c[0] + 0.5 * (s + t), c[1])]


def f_spiky(rng):
    """Duplicate consecutive vertices, collinear midpoints and a zero-width spike."""
    c, s = _centre(rng), _size(rng)
    x0, y0, x1, y1 = c[0] - s, c[1] - s, c[0] + s, c[1] + s
    ring = [(x0, y0), (x0, y0), (0.5 * (x0 + x1), y0), (x1, y0), (x1, y1)]
    if rng.random() < 0.7:              # spike out of the top edge and back
        m = (0.5 * (x0 + x1), y1)
        ring += [m, (m[0], y1 + s), m]
    ring += [(x0, y1), (x0, 0.5 * (y0 + y1))]
    return [ring], [(0.5 * (x0 + x1), y1 + 0.5 * s)]


def f_degenerate(rng):
    c, s = _centre(rng), _size(rng)
    kind = int(rng.integers(0, 4))
    if kind == 0:
        return [[tuple(c), tuple(c + s), tuple(c + 2 * s)]], []        # collinear: zero area
    if kind == 1:
        return [[tuple(c), tuple(c + s), tuple(c), tuple(c + s)]], []  # two distinct points
    if kind == 2:
        return [[]], []
    return [[tuple(c)]], []


def f_touch_edge(rng):
    """Two rectangles sharing (part of) an edge exactly: a zero-width gap, closed."""
    c, s = _centre(rng), _size(rng)
    x0, x1, x2 = c[0] - s, c[0], c[0] + s * rng.uniform(0.3, 1.5)
    ya0, ya1 = c[1] - s, c[1] + s
    yb0, yb1 = c[1] - s * rng.uniform(-0.5, 1.5), c[1] + s * rng.uniform(0.2, 2)
    a, b = _rect(x0, ya0, x1, ya1), _rect(x1, yb0, x2, yb1)
    lo, hi = max(ya0, yb0), min(ya1, yb1)
    anchors = [(x1, 0.5 * (lo + hi))] if hi > lo else [(x1, ya1)]
    if rng.random() < 0.5:              # transpose: share a horizontal edge instead
        a, b = [(y, x) for x, y in a], [(y, x) for x, y in b]
        anchors = [(y, x) for x, y in anchors]
    return [a, b], anchors


def f_pinch(rng):
    """Obstacles meeting at exactly one point: triangles apex to apex or squares corner to
    corner (the free space pinches there; docs: passable)."""
    p, s = _centre(rng), _size(rng)
    if rng.random() < 0.5:
        a, b = s * rng.uniform(0.3, 1, 2)
        t1 = [tuple(p), (p[0] - a, p[1] + b), (p[0] - a, p[1] - s)]
        t2 = [tuple(p), (p[0] + b, p[1] - a), (p[0] + s, p[1] + a)]
        return [t1, t2], [tuple(p)]
    w = s * rng.uniform(0.3, 1)
    return [_rect(p[0] - w, p[1] - w, p[0], p[1]), _rect(p[0], p[1], p[0] + w, p[1] + w)], [tuple(p)]


def f_t_touch(rng):
    """A triangle whose apex lies exactly on an axis-aligned edge of a rectangle."""
    c, s = _centre(rng), _size(rng)
    x0, y0, x1, y1 = c[0] - s, c[1] - s, c[0] + s, c[1]
    xm = c[0] + s * rng.uniform(-0.9, 0.9)
    d, h = s * rng.uniform(0.2, 1, 2)
    tri = [(xm, y1), (xm + d, y1 + h), (xm - d, y1 + h)]
    return [_rect(x0, y0, x1, y1), tri], [(xm, y1)]


def f_interp_touch(rng):
    """A triangle whose apex is interpolated on another polygon's slanted edge (touching to
    within rounding: a gap or overlap of an ulp, or exact)."""
    poly = _convex(rng, s=_size(rng, -2, -1))
    if len(poly) < 3:
        return [poly], []
    k = int(rng.integers(len(poly)))
    p, q = np.array(poly[k]), np.array(poly[(k + 1) % len(poly)])
    v = p + rng.uniform(0.1, 0.9) * (q - p)
    e = q - p
    normal = np.array([e[1], -e[0]])                 # outward for a counter-clockwise ring
    if not Polygon(poly).exterior.is_ccw:
        normal = -normal
    out = v + 0.5 * normal + 0.3 * e
    out2 = v + 0.5 * normal - 0.3 * e
    return [poly, [tuple(v), tuple(out), tuple(out2)]], [tuple(v)]


def f_overlap(rng):
    c, s = _centre(rng), _size(rng)
    first = _convex(rng, c, s) if rng.random() < 0.5 else _star(rng, c, s)
    second = _convex(rng, c + s * rng.uniform(-1, 1, 2), s)
    return [first, second], []


def f_grid(rng):
    """k x k cells, each occupied with probability 1/2: neighbours share edges, diagonal
    ones corners (pinches)."""
    k = int(rng.integers(2, 7))
    w = _size(rng, -2.2, -1.2)
    x0, y0 = rng.uniform(0.02, 0.95 - k * w, 2) if k * w < 0.9 else (0.05, 0.05)
    xs, ys = x0 + np.arange(k + 1) * w, y0 + np.arange(k + 1) * w
    occ = rng.random((k, k)) < 0.5
    cells = [_rect(xs[i], ys[j], xs[i + 1], ys[j + 1]) for i in range(k) for j in range(k) if occ[i, j]]
    anchors = [(xs[i], ys[j]) for i, j in rng.integers(0, k + 1, (3, 2))]
    return cells, anchors


def f_wall(rng):
    """A wall across the whole workspace with one passage: a slit 1e-6..1e-2 of the extent
    wide, none (the halves share an edge: closed), or a single point (a pinch). Anchors: the
    passage and a point on each side of the wall."""
    yw, t = rng.uniform(0.2, 0.8), _size(rng, -2.5, -1)
    xg = rng.uniform(0.1, 0.9)
    left = 0.0 if rng.random() < 0.5 else -0.1          # on the border or across it
    right = 1.0 if rng.random() < 0.5 else 1.1
    kind = rng.choice(["slit", "slit", "closed", "pinched"])
    if kind == "pinched":
        a = [(left, yw), (xg, yw + 0.5 * t), (left, yw + t)]
        b = [(xg, yw + 0.5 * t), (right, yw), (right, yw + t)]
        hole = (xg, yw + 0.5 * t)
    else:
        g = _gap(rng) if kind == "slit" else 0.0
        a = _rect(left, yw, xg, yw + t)
        b = _rect(xg + g, yw, right, yw + t)
        hole = (xg + 0.5 * g, yw + 0.5 * t)
    walls = [a, b]
    if rng.random() < 0.5:
        walls = [[(y, x) for x, y in w] for w in walls]
        hole = hole[::-1]
        sides = [(yw - 0.05, rng.uniform(0, 1)), (yw + t + 0.05, rng.uniform(0, 1))]
    else:
        sides = [(rng.uniform(0, 1), yw - 0.05), (rng.uniform(0, 1), yw + t + 0.05)]
    return walls, [hole, *sides]


def f_border_touch(rng):
    """Rectangles and triangles on the border: a side exactly on it, across it, in a corner,
    or an apex touching it at one point."""
    s = _size(rng)
    kind = int(rng.integers(0, 4))
    u = rng.uniform(0.1, 0.9)
    if kind == 0:
        poly, anchor = _rect(0.0, u - s, s, u + s), (0.0, u)
    elif kind == 1:
        poly, anchor = _rect(u - s, 1.0 - s, u + s, 1.0 + s), (u, 1.0)
    elif kind == 2:
        poly, anchor = _rect(1.0 - s, 0.0, 1.0, s), (1.0, 0.0)
    else:
        poly, anchor = [(u, 0.0), (u + s, s), (u - s, s)], (u, 0.0)
    if rng.random() < 0.5:
        poly = [(y, x) for x, y in poly]
        anchor = anchor[::-1]
    return [poly], [anchor]


def f_border_gap(rng):
    """A rectangle a narrow gap away from the border."""
    g, s, u = _gap(rng), _size(rng, -2, -1), rng.uniform(0.1, 0.9)
    poly = _rect(g, u - s, g + s, u + s)
    anchor = (0.5 * g, u)
    if rng.random() < 0.5:
        poly = [(1.0 - x, y) for x, y in poly]
        anchor = (1.0 - anchor[0], anchor[1])
    return [poly], [anchor]


def f_narrow_pair(rng):
    """Two obstacles a narrow gap apart."""
    c, s, g = _centre(rng), _size(rng), _gap(rng)
    if rng.random() < 0.5:
        a = _rect(c[0] - s, c[1] - s, c[0], c[1] + s)
        b = _rect(c[0] + g, c[1] - s, c[0] + g + s, c[1] + s)
    else:
        a = [(c[0], c[1]), (c[0] - s, c[1] + s), (c[0] - s, c[1] - s)]
        b = [(c[0] + g, c[1]), (c[0] + g + s, c[1] - s), (c[0] + g + s, c[1] + s)]
    return [a, b], [(c[0] + 0.5 * g, c[1])]


def f_big(rng):
    """One obstacle covering all but a thin margin: little free area."""
    g = _gap(rng) * 10 ** rng.uniform(0, 2)
    return [_rect(g, g, 1 - g, 1 - g)], [(0.5 * g, 0.5), (0.5, 0.5 * g)]


def f_cover_all(rng):
    return [_rect(-0.1, -0.1, 1.1, 1.1)], []


def f_circle(rng):
    c, s = _centre(rng), _size(rng)
    k = int(rng.integers(64, 257))
    ang = np.linspace(0, 2 * np.pi, k, endpoint=False)
    return [[tuple(p) for p in c + s * np.column_stack([np.cos(ang), np.sin(ang)])]], []


def f_sliver(rng):
    """A wall 1e-12..1e-7 of the extent thin, across the workspace or free-standing: thinner
    than the 1e-6 hair by which World.chords_free erodes the obstacles."""
    w, y = 10 ** rng.uniform(-12, -7), rng.uniform(0.1, 0.9)
    x0, x1 = (-0.1, 1.1) if rng.random() < 0.5 else tuple(np.sort(rng.uniform(0, 1, 2)))
    poly = _rect(x0, y, x1, y + w)
    sides = [(0.5, y - 0.05), (0.5, y + w + 0.05), (0.5 * (x0 + x1), y + 0.5 * w)]
    if rng.random() < 0.5:
        poly, sides = [(b, a) for a, b in poly], [(b, a) for a, b in sides]
    return [poly], sides


def f_duplicate(rng):
    """The same obstacle twice (and once more as a rotated copy of its ring)."""
    poly = _convex(rng) if rng.random() < 0.5 else _star(rng)
    return [poly, list(poly), poly[1:] + poly[:1]], []


def f_nested(rng):
    """An obstacle inside another one, possibly touching its boundary from inside."""
    c, s = _centre(rng), _size(rng)
    outer = _rect(c[0] - s, c[1] - s, c[0] + s, c[1] + s)
    t = s * rng.uniform(0.2, 0.9)
    inner = _rect(c[0] - s, c[1] - t, c[0] + t, c[1] + t) if rng.random() < 0.5 else _star(rng, c, t)
    return [outer, inner], [tuple(c), (c[0] - s, c[1])]


def f_tiny(rng):
    """An obstacle 1e-9..1e-4 of the extent across."""
    return [_convex(rng, s=10 ** rng.uniform(-9, -4))], []


_FEATURE_FUNCS = {name: globals()["f_" + name] for name in FEATURES}


# ----------------------------------------------------------------------------- cases
def _origin(kind: str, extent: float, rng) -> float:
    if kind == "zero":
        return 0.0
    if kind == "near":
        return float(rng.uniform(-1, 1) * extent)
    return float(rng.choice([-1, 1]) * 10 ** rng.uniform(0, 6))


def _border_ring(kind: str, rng) -> list | None:
    """A border polygon in unit coordinates (None: the box given as ``bounds``)."""
    if kind == "box":
        return None
    if kind == "box_polygon":       # the unit box as a polygon, with a duplicate and a collinear vertex
        return [(0.0, 0.0), (0.5, 0.0), (1.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    if kind == "convex":
        pts = np.vstack([rng.uniform(0, 1, (12, 2)), [[0, 0], [1, 1]]])
        hull = shapely.MultiPoint(pts).convex_hull
        return [tuple(p) for p in np.asarray(hull.exterior.coords)[:-1]]
    k = int(rng.integers(6, 13))
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    r = 0.5 * rng.uniform(0.4, 1.0, k)
    return [tuple(p) for p in 0.5 + np.column_stack([r * np.cos(ang), r * np.sin(ang)])]


def make_case(knobs: Knobs, rng: np.random.Generator) -> Case:
    """Build a case from its knobs; everything else is drawn from ``rng``."""
    ex = 10.0 ** knobs.scale_exp
    ey = ex * 10.0 ** knobs.aspect_exp
    ox, oy = _origin(knobs.origin, ex, rng), _origin(knobs.origin, ey, rng)

    def place(points) -> list:
        """Unit -> map coordinates; equal unit coordinates give equal map coordinates, so
        shared vertices and axis-aligned contacts stay exact."""
        return [(float(ox + ex * x), float(oy + ey * y)) for x, y in points]

    obstacles, anchors = [], []
    for name in knobs.features:
        specs, points = _FEATURE_FUNCS[name](rng)
        for spec in specs:
            if isinstance(spec, dict):
                obstacles.append({"exterior": [list(p) for p in place(spec["exterior"])],
                                  "holes": [[list(p) for p in place(h)] for h in spec["holes"]]})
            else:
                obstacles.append([list(p) for p in place(spec)])
        anchors.extend(place(points))
    ring = _border_ring(knobs.border, rng)
    bounds = (ox, oy, float(ox + ex), float(oy + ey))
    border = [list(p) for p in place(ring)] if ring is not None else None
    radius = (float(min(ex, ey) * (10 ** rng.uniform(-5, -1.5) if rng.random() < 0.9
                                   else rng.uniform(0.2, 0.6)))
              if knobs.radius else 0.0)
    case = Case(obstacles=obstacles, start=(0.0, 0.0), goal=(0.0, 0.0),
                bounds=None if border is not None else bounds, border=border,
                robot_radius=radius, seed=int(rng.integers(0, 2**31)), knobs=knobs)
    geoms = oracle_geometry(case)
    start = _endpoint(knobs.start, rng, geoms, anchors, None)
    goal = _endpoint(knobs.goal, rng, geoms, anchors, start)
    case.start, case.goal = start, goal
    case.config = dict(population_size=int(rng.choice(POPULATIONS)),
                       generations=int(rng.choice(GENERATIONS)),
                       repository_size=int(rng.choice([20, 40])),
                       safety_grid=int(rng.choice([32, 64, 128])),
                       safest_seed="grid" if rng.random() < 0.2 else "widest",
                       max_planning_time=MAX_PLANNING_TIME)
    if rng.random() < 0.3:              # other valid settings, other code paths
        case.config.update(seed_shortest_path=bool(rng.random() < 0.6),
                           seed_safest_path=bool(rng.random() < 0.6),
                           safety_bottleneck_only=bool(rng.random() < 0.5),
                           random_rotation_points=(0, int(rng.integers(0, 4))))
        if "route_seeds" in PlannerConfig.__dataclass_fields__:
            case.config["route_seeds"] = int(rng.choice([0, 1, 2, 4]))
    return case


def _offset(rng, scale: float) -> np.ndarray:
    """A displacement of 0, 1e-9 map units or 1e-9 of the extent, in a random direction."""
    d = float(rng.choice([0.0, 1e-9, 1e-9 * scale]))
    a = rng.uniform(0, 2 * np.pi)
    return d * np.array([np.cos(a), np.sin(a)])


def _endpoint(kind: str, rng, geoms: "OracleGeometry", anchors: list, other) -> tuple:
    xmin, ymin, xmax, ymax = geoms.border.bounds
    scale = max(xmax - xmin, ymax - ymin)
    rings = [np.asarray(r.coords)[:-1] for o in geoms.obstacles
             for p in getattr(o, "geoms", [o]) for r in [p.exterior, *p.interiors]]
    border_rings = [np.asarray(r.coords)[:-1] for p in getattr(geoms.border, "geoms", [geoms.border])
                    for r in [p.exterior, *p.interiors]]
    if kind == "same" and other is not None:
        return other
    if kind == "near_start" and other is not None:
        return tuple(float(v) for v in np.asarray(other) + _offset(rng, scale))
    if kind == "corner" and rings:
        ring = rings[int(rng.integers(len(rings)))]
        v = ring[int(rng.integers(len(ring)))]
        return tuple(float(c) for c in v + _offset(rng, scale))
    if kind in ("edge", "border") and (rings if kind == "edge" else border_rings):
        pool = rings if kind == "edge" else border_rings
        ring = pool[int(rng.integers(len(pool)))]
        k = int(rng.integers(len(ring)))
        p, q = ring[k], ring[(k + 1) % len(ring)]
        t = rng.uniform(0, 1) if rng.random() < 0.8 else float(rng.choice([0.0, 1.0]))
        v = p + t * (q - p)
        v[p == q] = p[p == q]            # axis-aligned edge: exactly on it
        return (float(v[0]), float(v[1]))
    if kind == "anchor" and anchors:
        a = anchors[int(rng.integers(len(anchors)))]
        return (float(a[0]), float(a[1]))
    if kind == "outside":
        d = float(rng.choice([1e-9 * scale, 0.1 * scale, 10 * scale]))
        side = int(rng.integers(4))
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        x, y = [(xmin - d, y), (xmax + d, y), (x, ymin - d), (x, ymax + d)][side]
        return (float(x), float(y))
    # "free" (rejection sampling against the original obstacles) or "uniform"
    for _ in range(50 if kind != "uniform" else 1):
        p = (float(rng.uniform(xmin, xmax)), float(rng.uniform(ymin, ymax)))
        if kind == "uniform" or geoms.point_clearly_free(np.array(p)):
            return p
    return p


# ----------------------------------------------------------------------------- oracle geometry
def _repair(spec) -> Polygon | MultiPolygon | None:
    """One obstacle spec as the documented input rules make it: < 3 distinct vertices or zero
    area skipped, degenerate holes dropped, self-intersections repaired by make_valid keeping
    the areal part. Written from the documentation, not from World's code."""
    if isinstance(spec, dict):
        ext, holes = spec["exterior"], spec.get("holes") or []
    else:
        ext, holes = spec, []
    ext = np.asarray(ext, float).reshape(-1, 2)
    if len(np.unique(ext, axis=0)) < 3:
        return None
    holes = [np.asarray(h, float).reshape(-1, 2) for h in holes]
    poly = Polygon(ext, [h for h in holes if len(np.unique(h, axis=0)) >= 3])
    if not poly.is_valid:
        fixed = shapely.make_valid(poly)
        parts = [g for g in shapely.get_parts(fixed) if isinstance(g, Polygon)]
        for g in shapely.get_parts(fixed):
            if isinstance(g, (shapely.GeometryCollection, MultiPolygon)):
                parts.extend(p for p in shapely.get_parts(g) if isinstance(p, Polygon))
        poly = MultiPolygon(parts) if len(parts) > 1 else (parts[0] if parts else Polygon())
    if poly.is_empty or poly.area <= 0:
        return None
    return poly


@dataclass
class OracleGeometry:
    """The case's input as the oracle sees it.

    obstacles: the repaired original obstacles (not inflated, not merged).
    border: the border polygon as given (repaired if needed).
    tol: rounding allowance, map units: 2^-48 times the largest coordinate magnitude M of
        the case (16-32 ulps of M): GEOS rounds every overlay vertex (obstacle crossings,
        points interpolated on an edge) to float64, so a path through one may lie a few ulps
        on the wrong side of an original edge.
    """

    obstacles: list
    border: Polygon
    radius: float
    tol: float
    _union: object = None
    _blocked: object = None
    _solid_blocked: object = None

    @property
    def union(self):
        """Union of the obstacles, computed here (shapely.union_all, not World's merge)."""
        if self._union is None:
            self._union = shapely.union_all(self.obstacles) if self.obstacles else Polygon()
            shapely.prepare(self._union)
        return self._union

    @property
    def blocked(self):
        """The obstacles' union together with the outside of the border (a band around it):
        an edge an obstacle shares with another or with the border is interior to it."""
        if self._blocked is None:
            self._blocked = blocked_region(self.obstacles, self.border)
        return self._blocked

    @property
    def solid_blocked(self):
        """:attr:`blocked` without the obstacles no point can lie deeper than tol inside
        (:func:`_inradius_bound`): slivers thinner than the coordinates' rounding, whose
        relate results within a union are meaningless (fuzz.py --seed 24, case 2862: a path
        across a 5e-13 sliver in a 1e5 map counted as 6e3 deep inside the union)."""
        if self._solid_blocked is None:
            solid = [o for o in self.obstacles if _inradius_bound(o, self.tol) > self.tol]
            self._solid_blocked = (self.blocked if len(solid) == len(self.obstacles)
                                   else blocked_region(solid, self.border))
        return self._solid_blocked

    def point_clearly_free(self, p: np.ndarray) -> bool:
        """Inside the border and farther than the (inflated) radius + tol from every obstacle
        and the border line: every correct planner must accept it."""
        pt = Point(p)
        margin = self.radius * RADIUS_SCALE + self.tol
        if not self.border.covers(pt) or self.border.boundary.distance(pt) <= margin:
            return False
        return all(o.distance(pt) > margin for o in self.obstacles)


def blocked_region(obstacles, border):
    """union_all of the obstacles and a band outside the border (prepared).

    Computed on coordinates shifted by the border's lower-left corner wherever that shift is
    exact for every vertex: far from the origin GEOS's snapping fallback, at the precision
    of the coordinates, closed a slit 1.7e-8 wide (seed 22, case 92: the planner's path along
    its edge then counted as crossing a zero-width gap)."""
    xmin, ymin, xmax, ymax = border.bounds
    corner = np.array([xmin, ymin])
    geoms = np.array([border, *obstacles], dtype=object)
    coords = shapely.get_coordinates(geoms)
    shift = corner if np.array_equal((coords - corner) + corner, coords) else np.zeros(2)
    border, *obstacles = shapely.transform(geoms, lambda c: c - shift)
    xmin, ymin, xmax, ymax = border.bounds
    pad = max(xmax - xmin, ymax - ymin)
    outside = box(xmin - pad, ymin - pad, xmax + pad, ymax + pad).difference(border)
    blocked = shapely.transform(shapely.union_all(list(obstacles) + [outside]), lambda c: c + shift)
    shapely.prepare(blocked)
    return blocked


def oracle_geometry(case: Case) -> OracleGeometry:
    obstacles = [g for g in (_repair(s) for s in case.obstacles) if g is not None]
    if case.border is not None:
        border = _repair(case.border)
        border = border if border is not None else Polygon()
    else:
        border = box(*case.bounds)
    coords = [np.asarray(case.start, float), np.asarray(case.goal, float),
              shapely.get_coordinates(border).ravel()]
    coords += [shapely.get_coordinates(o).ravel() for o in obstacles]
    m = max(float(np.max(np.abs(c))) if np.size(c) else 0.0 for c in coords)
    m = m if math.isfinite(m) and m > 0 else 1.0
    return OracleGeometry(obstacles, border, case.robot_radius, 2.0 ** -48 * m)


# ----------------------------------------------------------------------------- running a case
@dataclass
class Outcome:
    """What one call did and what the oracle says about it.

    kind: "result", "trivial", the documented error's class name, "untyped:<Class>",
        "timeout".
    failures: oracle rule violations ("rule: detail"); empty when the call is correct.
    notes: tolerated observations (rounding-level penetration, no path through a pinch, ...).
    """

    kind: str
    failures: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    seconds: float = 0.0
    max_poll_gap: float = 0.0
    n_paths: int = 0
    stop_reason: str = ""
    message: str = ""
    radius_excess: float = 0.0      # largest robot-radius shortfall of a path, in radii
    witness: object = None          # the oracle's path when it says NoValidPathError was wrong
    bug: str | None = None          # the reproduced bug a failure is put down to (known_bug)


def _call(case: Case):
    """Build the world and plan; returns (result or exception, seconds for both, longest gap
    between cancel polls once the world was built, unexpected warnings)."""
    t0 = time.perf_counter()
    polls = [t0]

    def should_cancel() -> bool:
        polls.append(time.perf_counter())
        return False

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            world = case.world()
            polls[0] = time.perf_counter()
            value = plan(world, case.start, case.goal, case.planner_config(), rng=case.seed,
                         should_cancel=should_cancel)
        except Exception as exc:                   # judged below: typed or not
            value = exc
    polls.append(time.perf_counter())
    others = [f"{w.category.__name__}: {w.message}" for w in caught
              if not issubclass(w.category, MapWarning)]
    gaps = np.diff(polls)
    return value, polls[-1] - t0, float(gaps.max()) if len(gaps) else 0.0, others


def run_case(case: Case, timeout: float | None = CASE_TIMEOUT) -> Outcome:
    """Plan the case (in a thread joined with ``timeout`` seconds when given, so a hang fails
    instead of blocking) and judge it."""
    t0 = time.perf_counter()
    if timeout is None:
        value, seconds, gap, others = _call(case)
    else:
        box_: list = []
        worker = threading.Thread(target=lambda: box_.append(_call(case)), daemon=True)
        worker.start()
        worker.join(timeout)
        if worker.is_alive():
            return Outcome("timeout", [f"timeout: no answer after {timeout:g} s"],
                           seconds=time.perf_counter() - t0)
        value, seconds, gap, others = box_[0]
    outcome = judge(case, value)
    outcome.seconds, outcome.max_poll_gap = seconds, gap
    outcome.failures += [f"warning: {w}" for w in others]
    if seconds > CASE_TIMEOUT:
        outcome.failures.append(f"slow: {seconds:.1f} s > {CASE_TIMEOUT:g} s")
    return outcome


# ----------------------------------------------------------------------------- the oracle
def judge(case: Case, value) -> Outcome:
    """Apply the oracle rules to what ``plan`` returned or raised.

    Rules (tol = :attr:`OracleGeometry.tol`, r = robot radius, S = RADIUS_SCALE; "blocked" =
    ``union_all`` of the repaired obstacles and a band outside the border, computed here):

    * Errors: only documented ``PlannerError`` subclasses, no other exception, no warning
      but ``MapWarning``, an answer within CASE_TIMEOUT; never ``ConfigError`` or
      ``EndpointInvalidError`` (every case is valid and finite). An outside / occupied error
      is wrong when it names another point or the oracle finds the point clearly free
      (inside the border, farther than r·S + tol from every original obstacle and the
      border line). ``InvalidMapError`` is wrong (r = 0) when more than 1 % of the border's
      area is free, unless the map's extent is below MIN_RELATIVE_EXTENT of its largest
      coordinate (documented rejection: below float64's resolution).
    * ``NoValidPathError`` is wrong when a witness path exists: a breadth-first search over
      the visibility graph of start, goal and the vertices of the oracle's free space
      (border minus blocked; with r > 0 obstacles grown and border shrunk by r·S with
      circumscribing arcs, so it lies inside any free space the planner may use), its
      edges accepted when they do not enter the interior of blocked (so never along an
      edge two obstacles, or an obstacle and the border, share) and pass no pinch point (a
      vertex where that free space touches itself) other than start or goal; the witness
      is re-checked against each original obstacle with ``relate_pattern``. A connection
      only through pinch points is tolerated (note "no path via pinch"), and so is one the
      oracle's overlays claim but no witness confirms (note "oracle unconfirmed").
    * Every returned path: (N, 2) finite, N >= 2, first point == start and last == goal
      exactly, no zero-length segment (except start == goal). With r = 0 it enters no
      repaired original obstacle's interior (``relate_pattern(line, obstacle,
      "T********")``), the border covers it, and it does not enter blocked's interior; a
      violation no deeper than tol is noted ("rounding"), deeper ones fail. With r > 0 its
      distance to every original obstacle and to the border line is >= r - tol.
    * Objectives: length = sum of ``np.hypot`` within 1e-9 relative + tol; clearance c =
      min ``shapely.distance`` to each repaired obstacle's boundary and the border's
      boundary, equal within 1e-9 relative + tol (r = 0) or within [c - r·S, c - r] ± tol
      (r > 0); smoothness = mean |heading change| from ``arctan2`` of each segment (0 at a
      zero-length neighbour) within 1e-9 relative + 1e-9 degrees.
    * The set: objectives (M, 3) finite, len(paths) == M, mutually non-dominated, sorted by
      length, best_index in range; empty only when stopped by the time budget or a cancel;
      stop_reason "trivial" exactly when start == goal.
    """
    geoms = oracle_geometry(case)
    start, goal = np.asarray(case.start, float), np.asarray(case.goal, float)
    if isinstance(value, BaseException):
        return _judge_error(case, geoms, value, start, goal)
    out = Outcome("trivial" if value.stop_reason == "trivial" else "result",
                  n_paths=len(value.paths), stop_reason=value.stop_reason)
    f = out.failures
    if (value.stop_reason == "trivial") != bool(np.array_equal(start, goal)):
        f.append(f"set: stop_reason {value.stop_reason!r} with start == goal: "
                 f"{np.array_equal(start, goal)}")
    if value.stop_reason not in ("generations", "time_budget", "cancelled", "trivial"):
        f.append(f"set: unknown stop_reason {value.stop_reason!r}")
    obj = np.asarray(value.objectives, float)
    if obj.shape != (len(value.paths), 3) or not np.isfinite(obj).all():
        f.append(f"set: objectives shape {obj.shape} / non-finite for {len(value.paths)} paths")
        return out
    if not value.paths:
        if value.stop_reason not in ("time_budget", "cancelled"):
            f.append(f"set: empty result with stop_reason {value.stop_reason!r}")
        return out
    if value.stop_reason == "time_budget":
        out.notes.append("time budget ran out")
    if not 0 <= value.best_index < len(value.paths):
        f.append(f"set: best_index {value.best_index} of {len(value.paths)}")
    if len(obj) > 1:
        le = (obj[:, None, :] <= obj[None, :, :]).all(axis=2)
        lt = (obj[:, None, :] < obj[None, :, :]).any(axis=2)
        dominated = (le & lt).any(axis=0)
        if dominated.any():
            f.append(f"set: {int(dominated.sum())} dominated rows, e.g. {obj[np.argmax(dominated)].tolist()}")
        if (np.diff(obj[:, 0]) < 0).any():
            f.append("set: paths not sorted by length")
    for k, (path, row) in enumerate(zip(value.paths, obj)):
        excess = [0.0]
        f.extend(f"{rule}: path {k} {msg}" for rule, msg in
                 _judge_path(geoms, path, row, start, goal, out.notes, excess))
        out.radius_excess = max(out.radius_excess, excess[0])
    return out


def _judge_error(case, geoms, exc, start, goal) -> Outcome:
    name = type(exc).__name__
    if not isinstance(exc, PlannerError):
        tb = traceback.extract_tb(exc.__traceback__)
        where = f"{Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else "?"
        return Outcome(f"untyped:{name}", [f"untyped: {name}: {exc} (at {where})"], message=str(exc))
    out = Outcome(name, message=str(exc))
    f = out.failures
    if isinstance(exc, (ConfigError, EndpointInvalidError)):
        f.append(f"error: {name} on a valid request: {exc}")
    elif isinstance(exc, (EndpointOutsideError, EndpointOccupiedError)):
        point = start if exc.which == "start" else goal
        if tuple(exc.point) != tuple(point):
            f.append(f"error: {name} names {exc.point}, the {exc.which} is {tuple(point)}")
        if geoms.point_clearly_free(point):
            f.append(f"error: {name} but the {exc.which} {tuple(point)} is clearly free")
    elif isinstance(exc, InvalidMapError):
        free = geoms.border.difference(geoms.union) if geoms.obstacles else geoms.border
        bounds = np.asarray(geoms.border.bounds)
        extent = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
        if extent < MIN_RELATIVE_EXTENT * float(np.abs(bounds).max()):
            out.notes.append("below float resolution: rejected as documented")
        elif geoms.border.area > 0 and free.area > 0.01 * geoms.border.area and case.robot_radius == 0:
            f.append(f"error: InvalidMapError but {free.area / geoms.border.area:.3g} of the "
                     f"border is free: {exc}")
    elif isinstance(exc, NoValidPathError):
        verdict, witness = no_path_verdict(geoms, start, goal)
        if verdict == "connected":
            out.witness = witness
            f.append(f"missed path: NoValidPathError but a witness exists: {witness.tolist()}")
        elif verdict == "pinch":
            out.notes.append("no path via pinch")
        elif verdict == "unconfirmed":
            out.notes.append(f"oracle unconfirmed: {witness}")
    return out


def _depth(line, poly, inside: bool = True) -> float:
    """How deep ``line`` goes into ``poly`` (inside) or out of it (not inside): an upper
    bound on the largest distance of such a point from ``poly``'s boundary.

    Each piece is cut into 64 sub-segments; along a sub-segment the distance to one boundary
    edge is convex, so it is at most the larger of its ends' distances to that edge, and the
    distance to the boundary at most the smallest such value over the edges: tight both for
    pieces that run along the boundary (rounding) and for deep ones."""
    part = shapely.intersection(line, poly) if inside else shapely.difference(line, poly)
    rings = shapely.get_rings(poly) if isinstance(poly, Polygon) else shapely.get_rings(
        shapely.get_parts(poly))
    edges = []
    for ring in np.atleast_1d(rings):
        c = shapely.get_coordinates(ring)
        edges.append(np.stack([c[:-1], c[1:]], axis=1))
    edges = shapely.linestrings(np.concatenate(edges))
    deepest = 0.0
    for piece in shapely.get_parts(part):
        if not isinstance(piece, LineString) or piece.length == 0:
            continue
        c = shapely.get_coordinates(piece)
        t = np.linspace(0, 1, 65)[:, None]
        pts = np.concatenate([a + t * (b - a) for a, b in zip(c[:-1], c[1:])])
        d = shapely.distance(shapely.points(pts)[:, None], edges[None, :])    # (P, E)
        bound = np.maximum(d[:-1], d[1:]).min(axis=1)
        deepest = max(deepest, float(bound.max()))
    return deepest


def _inradius_bound(poly, tol: float) -> float:
    """An upper bound on how deep any point can lie inside ``poly``: its largest inscribed
    circle's radius (found to tol / 4). Caps the depth where GEOS's overlays fail, as on
    slivers thinner than an ulp of their coordinates (their relate and intersection results
    are meaningless)."""
    q = max(tol / 4, 1e-300)
    return float(shapely.maximum_inscribed_circle(poly, q).length) + q


def _judge_path(geoms: OracleGeometry, path, row, start, goal, notes: list,
                excess: list) -> list:
    """(rule, detail) of every rule the path breaks; ``excess[0]`` gets the largest
    robot-radius shortfall (in radii) of a path or its reported clearance."""
    errs = []
    p = np.asarray(path, float)
    if p.ndim != 2 or p.shape[1:] != (2,) or len(p) < 2 or not np.isfinite(p).all():
        return [("malformed", f"has shape {p.shape}")]
    if not (np.array_equal(p[0], start) and np.array_equal(p[-1], goal)):
        errs.append(("endpoints", f"runs {p[0].tolist()} .. {p[-1].tolist()}"))
    seg = np.diff(p, axis=0)
    zero = ~(seg != 0).any(axis=1)
    trivial = np.array_equal(start, goal)
    if zero.any() and not (trivial and len(p) == 2):
        errs.append(("zero-length segment", f"at point {int(np.argmax(zero))}"))
    tol, r = geoms.tol, geoms.radius
    geom = Point(p[0]) if trivial else LineString(p)
    # feasibility
    if r == 0:
        for k, o in enumerate(geoms.obstacles):
            if shapely.relate_pattern(geom, o, "T********"):
                d = min(_depth(geom, o) if not trivial else o.boundary.distance(geom),
                        _inradius_bound(o, tol))
                (notes.append(f"rounding: {d / tol:.3g} tol into an obstacle") if d <= tol else
                 errs.append(("infeasible", f"enters original obstacle {k} by {d:.3g} (tol {tol:.3g})")))
        if not trivial and not errs and shapely.relate_pattern(geom, geoms.blocked, "T********"):
            d = _depth(geom, geoms.blocked)
            if d > tol and geoms.solid_blocked is not geoms.blocked:
                # Crossing the rounding-level obstacles is tolerated above; judge the union
                # of the others.
                solid = geoms.solid_blocked
                d = _depth(geom, solid) if shapely.relate_pattern(geom, solid, "T********") else 0.0
                if d <= tol:
                    notes.append("sub-resolution obstacle: the union's relate is judged without it")
            if d > tol:
                errs.append(("zero-width gap crossed", f"runs {d:.3g} deep through the union "
                             "of the obstacles and the outside of the border"))
        if not geoms.border.covers(geom):
            d = _depth(geom, geoms.border, inside=False) if not trivial else geoms.border.distance(geom)
            (notes.append(f"rounding: {d / tol:.3g} tol outside the border") if d <= tol else
             errs.append(("infeasible", f"leaves the border by {d:.3g} (tol {tol:.3g})")))
    else:
        for k, o in enumerate(geoms.obstacles):
            d = o.distance(geom)
            if d < r - tol:
                excess[0] = max(excess[0], (r - d) / r)
                errs.append(("radius violated", f"passes {d:.6g} from obstacle {k}, robot "
                             f"radius {r:.6g} ({d / r:.4f} r)"))
        d = geoms.border.boundary.distance(geom) if geoms.border.covers(geom) else -math.inf
        if d < r - tol:
            excess[0] = max(excess[0], (r - d) / r)
            errs.append(("radius violated", f"passes within the robot radius {r:.6g} of the border"))
    # objectives
    length = float(np.hypot(seg[:, 0], seg[:, 1]).sum())
    if abs(length - row[0]) > 1e-9 * length + tol:
        errs.append(("length", f"reported {row[0]!r}, oracle {length!r}"))
    c = min([geoms.border.boundary.distance(geom)] + [o.boundary.distance(geom) for o in geoms.obstacles])
    clearance = -row[1]
    if r == 0:
        if abs(clearance - c) > 1e-9 * c + tol:
            errs.append(("clearance", f"reported {clearance!r}, oracle {c!r}"))
    elif not (c - r * RADIUS_SCALE - tol - 1e-9 * c <= clearance <= c - r + tol + 1e-9 * c):
        if clearance > c - r:
            excess[0] = max(excess[0], (clearance - (c - r)) / r)
        else:
            excess[0] = math.inf          # more pessimistic than documented: not that bug
        errs.append(("clearance", f"reported {clearance!r}, oracle range "
                     f"[{c - r * RADIUS_SCALE!r}, {c - r!r}]"))
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.abs(np.diff(heading))
    turn = np.minimum(turn, 2 * np.pi - turn)
    turn[zero[:-1] | zero[1:]] = 0.0
    smooth = float(np.degrees(turn).mean()) if len(turn) else 0.0
    if abs(smooth - row[2]) > 1e-9 * abs(smooth) + 1e-9:
        errs.append(("smoothness", f"reported {row[2]!r}, oracle {smooth!r}"))
    return errs


# ----------------------------------------------------------------------------- no-path oracle
def _inflated(geoms: OracleGeometry):
    """Obstacles and border for the no-path oracle: with a radius, grown (shrunk) by r·S with
    arcs that circumscribe that circle, so this free space lies inside any the planner may use."""
    if geoms.radius == 0:
        return geoms.obstacles, geoms.border
    q = 16
    d = geoms.radius * RADIUS_SCALE / math.cos(math.pi / (4 * q)) * (1 + 1e-9) + geoms.tol
    obstacles = [o.buffer(d, quad_segs=q) for o in geoms.obstacles]
    return obstacles, geoms.border.buffer(-d, quad_segs=q)


def no_path_verdict(geoms: OracleGeometry, start, goal):
    """("connected", witness) / ("pinch", witness) / ("unconfirmed", why) / ("none", None):
    whether start and goal are joined in the oracle's free space (see :func:`judge`).
    "unconfirmed": the oracle's own free space (GEOS overlays) says joined but no witness
    survives the re-check against the original obstacles (GEOS's union_all can be wrong by
    its snapping fallback): tolerated and counted, never a failure."""
    obstacles, border = _inflated(geoms)
    blocked = blocked_region(obstacles, border)
    free = border.difference(blocked)
    parts = [g for g in shapely.get_parts(free) if isinstance(g, Polygon) and g.area > 0]
    if not parts:
        return "none", None
    s, g = Point(start), Point(goal)
    in_s = [k for k, part in enumerate(parts) if part.intersects(s)]
    in_g = [k for k, part in enumerate(parts) if part.intersects(g)]
    if not in_s or not in_g:
        return "none", None
    # Parts that share a point (a pinch) are linked; parts never share an edge.
    label = list(range(len(parts)))

    def find(a):
        while label[a] != a:
            label[a] = label[label[a]]
            a = label[a]
        return a

    tree = shapely.STRtree(parts)
    i, j = tree.query(parts, predicate="intersects")
    for a, b in zip(i.tolist(), j.tolist()):
        if a < b:
            label[find(a)] = find(b)
    same_part = bool(set(in_s) & set(in_g))
    if not {find(a) for a in in_s} & {find(b) for b in in_g}:
        return "none", None
    # Vertices of the free space; those on several rings (or twice on one) are pinches.
    coords = np.concatenate([shapely.get_coordinates(r)[:-1]
                             for r in shapely.get_rings(np.array(parts, dtype=object))])
    uniq, counts = np.unique(coords, axis=0, return_counts=True)
    pinches = uniq[counts > 1]
    at_end = (pinches[:, None, :] == np.array([start, goal])[None]).all(axis=2).any(axis=1)
    pinches = pinches[~at_end]
    forbidden = shapely.multipoints(pinches) if len(pinches) else None
    witness = _bfs(start, goal, uniq[counts == 1], border, blocked, forbidden)
    if witness is not None and _witness_ok(geoms, obstacles, border, witness):
        return "connected", witness
    if same_part:
        return "unconfirmed", "start and goal in one part of the oracle's free space, no witness"
    witness = _bfs(start, goal, uniq, border, blocked, None)
    if witness is not None and _witness_ok(geoms, obstacles, border, witness):
        return "pinch", witness
    return "unconfirmed", ("parts linked at a point, but no witness passes the check against "
                           "the original obstacles")


def _enters(union, lines) -> np.ndarray:
    """Whether each line's interior meets the polygon's interior (crosses or is contained:
    the DE-9IM I∩I test through prepared predicates)."""
    return shapely.crosses(union, lines) | shapely.contains(union, lines)


def _bfs(start, goal, vertices, border, union, forbidden):
    """Breadth-first search over straight segments between start, goal and ``vertices``;
    returns the node sequence (K, 2) or None."""
    nodes = np.vstack([start, goal, vertices]) if len(vertices) else np.array([start, goal])
    keep = np.ones(len(nodes), bool)
    for k in (0, 1):
        keep[2:] &= ~(nodes[2:] == nodes[k]).all(axis=1)
    nodes = nodes[keep]
    n = len(nodes)
    parent = np.full(n, -1)
    seen = np.zeros(n, bool)
    seen[0] = True
    queue = deque([0])
    if np.array_equal(nodes[0], nodes[1]):
        return nodes[[0, 1]]
    while queue:
        u = queue.popleft()
        cand = np.flatnonzero(~seen)
        if not len(cand):
            break
        coords = np.empty((len(cand), 2, 2))
        coords[:, 0] = nodes[u]
        coords[:, 1] = nodes[cand]
        lines = shapely.linestrings(coords)
        ok = shapely.covers(border, lines)
        if union is not None:
            ok[ok] = ~_enters(union, lines[ok])
        if forbidden is not None:
            ok[ok] = ~shapely.intersects(forbidden, lines[ok])
        for v in cand[ok].tolist():
            seen[v] = True
            parent[v] = u
            queue.append(v)
        if seen[1]:
            route = [1]
            while route[-1] != 0:
                route.append(int(parent[route[-1]]))
            return nodes[route[::-1]]
    return None


def _witness_ok(geoms, obstacles, border, witness) -> bool:
    """The witness re-checked against each (inflated) original obstacle with relate_pattern."""
    line = LineString(witness)
    if not border.covers(line) and _depth(line, border, inside=False) > geoms.tol:
        return False
    return not any(shapely.relate_pattern(line, o, "T********") and _depth(line, o) > geoms.tol
                   for o in obstacles)


# ----------------------------------------------------------------------------- known bugs
# Planner bugs this fuzzer found, each reproduced in test_fuzz.py as a regression test. A failing outcome is put down to one only when
# it has that bug's signature, checked through the planner's own World (for classification
# only: the verdict came from the oracle).

#: Worst shortfall of the robot-radius inflation before it was fixed (scale 1 / cos(pi / 16)
#: for every corner while GEOS rounds a fillet's chord count to the nearest integer, so a
#: chord spans up to 33.75 degrees): 2.43 % of r too close.
INFLATION_SHORTFALL = 1 - math.cos(3 * math.pi / 32) / math.cos(math.pi / 16)


#: Names of the known bugs below that the current core still has: the fuzz test tolerates a
#: failure only with one of these signatures (the others would be regressions). All eight
#: found so far are fixed; the classifier still names a failure that brings one back.
OPEN_BUGS: set[str] = set()


def known_bug(case: Case, outcome) -> str | None:
    """The reproduced bug whose exact signature this failing outcome has, or None."""
    rules = {f.split(":")[0] for f in outcome.failures}
    if (case.robot_radius > 0 and rules <= {"radius violated", "clearance"}
            and outcome.radius_excess <= INFLATION_SHORTFALL + 1e-9):
        geoms = oracle_geometry(case)
        if _shortest_edge(geoms.obstacles + [geoms.border]) < SHORT_EDGE * case.robot_radius:
            return "inflation short beside an edge much shorter than the radius"
        if any(isinstance(g, MultiPolygon) for g in geoms.obstacles + [geoms.border]):
            return "radius inflation ignores multi-part obstacles"
        return "radius inflation not conservative"
    if rules == {"untyped"} and "zero-size array to reduction" in outcome.message:
        return "tolerant dominance emptied the repository"
    if (rules == {"error"} and outcome.kind == "InvalidMapError"
            and "resolution" in outcome.message and _world_builds(case)):
        return "widest seed's sub-World rejected below resolution"
    if rules == {"missed path"} and _shortest_path_found(case):
        return "widest seed's NoValidPathError escapes"
    if rules == {"missed path"} and chords_free_disagrees(case, outcome.witness):
        return "chords_free rejects free segments"
    if (case.robot_radius == 0 and rules <= {"infeasible", "clearance", "zero-width gap crossed"}
            and free_space_deviation(case) > oracle_geometry(case).tol):
        return "free space deviates from the input far from the origin"
    return None


#: An edge shorter than this fraction of the robot radius made GEOS merge the fillets of its
#: two corners into chords wider than the inflation scale allowed for (fixed by checking every
#: inflated outline's distance, World's ``_inflated``).
SHORT_EDGE = 1e-2


def _shortest_edge(geometries) -> float:
    """The shortest non-zero edge of the geometries' rings, map units (inf without one)."""
    shortest = math.inf
    for ring in shapely.get_rings(shapely.get_parts(np.array(geometries, dtype=object))):
        step = np.hypot(*np.diff(shapely.get_coordinates(ring), axis=0).T)
        step = step[step > 0]
        if len(step):
            shortest = min(shortest, float(step.min()))
    return shortest


def _world_builds(case: Case) -> bool:
    """Whether World accepts the map (so an InvalidMapError came from inside plan)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)
        try:
            case.world()
        except InvalidMapError:
            return False
    return True


def _shortest_path_found(case: Case) -> bool:
    """Whether the planner's own exact shortest-path seed exists (so a NoValidPathError came
    from a later seeding step)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)
        world = case.world()
    try:
        shortest_path(world, np.asarray(case.start, float), np.asarray(case.goal, float))
    except NoValidPathError:
        return False
    return True


def free_space_deviation(case: Case) -> float:
    """How far World.free departs from border minus the original obstacles, map units: the
    deepest vertex of its boundary inside an original obstacle, or original obstacle vertex
    inside it (point-in-polygon and distances only, no overlay). Classification only."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)
        world = case.world()
    geoms = oracle_geometry(case)
    free_vertices = shapely.get_coordinates(world.free.boundary)
    deepest = 0.0
    for obstacle in geoms.obstacles:
        inside = shapely.contains_xy(obstacle, free_vertices[:, 0], free_vertices[:, 1])
        if inside.any():
            deepest = max(deepest, float(shapely.distance(obstacle.boundary,
                                                          shapely.points(free_vertices[inside])).max()))
        own = shapely.get_coordinates(obstacle)
        free = shapely.contains_xy(world.free, own[:, 0], own[:, 1])
        if free.any():
            deepest = max(deepest, float(shapely.distance(world.free.boundary,
                                                          shapely.points(own[free])).max()))
    return deepest


def chords_free_disagrees(case: Case, witness) -> bool:
    """Whether World.chords_free calls a segment of the witness blocked that World's own
    segments_free (covers) accepts, every segment being accepted by the latter (the two are
    documented to agree). Classification only: the verdict came from the oracle."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)
        world = case.world()
    a, b = witness[:-1], witness[1:]
    covered = world.segments_free(a, b)
    return bool(covered.all() and not world.chords_free(a, b).all())


# ----------------------------------------------------------------------------- reporting
def reproduction(case: Case) -> str:
    """The case as a few lines of Python (exact coordinates: repr round-trips floats)."""
    where = f"bounds={list(case.bounds)!r}" if case.bounds is not None else f"border={case.border!r}"
    lines = [
        "import warnings",
        "from moea_planner.core import World, PlannerConfig, MapWarning, plan",
        "warnings.simplefilter('ignore', MapWarning)",
        f"world = World.from_coordinates({case.obstacles!r}, {where}, robot_radius={case.robot_radius!r})",
        f"result = plan(world, {tuple(case.start)!r}, {tuple(case.goal)!r}, "
        f"PlannerConfig(**{case.config!r}), rng={case.seed})",
    ]
    return "\n".join(lines)


def core_fingerprint() -> str:
    """Short hash of the planner's source (the core may change between runs)."""
    h = hashlib.sha256()
    for path in sorted((REPO / "moea_planner" / "core").glob("*.py")):
        h.update(path.read_bytes())
    return h.hexdigest()[:12]
