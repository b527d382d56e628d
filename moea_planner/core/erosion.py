"""Erosions of the free space (``free.buffer(-c)``) and how long they take on one map.

The widest-path seed bisects over erosions (:func:`~.seeding.clearance_bottleneck`). Each is a
GEOS call that cannot be interrupted, and its time grows with c: on an occupancy grid's
staircase outlines a dilation by a metre is many times slower than one by a cell. So that a
time budget holds, the bisection reserves each erosion's expected time before starting it
(:meth:`~.termination.Checkpoint.reserve`); :class:`ErosionTimes` predicts that time from
the erosions already timed on the same world, which map preprocessing starts with one
calibration erosion.

An occupancy grid's obstacles at robot radius 0 are rectilinear staircases, and GEOS dilates
a long staircase slowly (its offset curve crosses itself at every step: on nav2's depot one
obstacle of 1 047 vertices took half of each erosion). They are dilated in pieces of a few
dozen vertices instead (:func:`dilation_pieces`): a union's dilation is the union of its
pieces' dilations, so the eroded free space is the same set.
"""
from __future__ import annotations

import bisect
import time

import numpy as np
import shapely

from .termination import Checkpoint, no_checkpoint
from .world import World, polygon_union

#: Calibration erosion depth, as a fraction of the shorter side of the map's bounds: deep
#: enough to merge the cells of a grid outline (the costly case), shallow enough to take a
#: small share of the preprocessing.
CALIBRATION_DEPTH = 0.02

#: Headroom on every prediction: the same erosion's time varies from run to run on a loaded
#: machine, and a budget must not be overrun by that.
PREDICTION_MARGIN = 1.5

#: Seconds per free-space vertex: the guess for the calibration erosion itself, on the high
#: side (the calibration depth is shallow).
SECONDS_PER_VERTEX = 50e-6


#: Rectilinear obstacles with more vertices than this are dilated in pieces of at most this
#: many (:func:`dilation_pieces`): on nav2's depot at robot radius 0 this cut a first plan's
#: seeding with corridor safety to 0.43-0.64 of its instructions (docs/performance.md,
#: *Decisions*; in a trial larger pieces gained less, smaller ones little more). Rounded
#: outlines (inflated obstacles, polygon maps) gained nothing from pieces in a trial and
#: stay whole.
DILATION_PIECE_VERTICES = 32

#: Halvings of an obstacle's bounding box at most, when cutting it into pieces (so at most
#: 2^12 pieces of one obstacle, whatever its shape).
_MAX_CUT_DEPTH = 12

#: Coordinates of a rectangle's ring: a piece this simple is not cut further.
_RECTANGLE_COORDINATES = 5


def eroded_free_space(world: World, c: float, quad_segs: int = 4):
    """The free space eroded by ``c`` (``world.free.buffer(-c)``), computed as the border
    eroded by c minus the obstacles dilated by c, each on its own (and the long rectilinear
    ones in pieces, :func:`dilation_pieces`): the same geometry, but on occupancy grids'
    staircase outlines several times faster than eroding the whole free space at once (whose
    offset curves intersect everywhere)."""
    pieces = world.cached("dilation pieces", lambda: dilation_pieces(world.obstacles))
    grown = shapely.buffer(pieces, c, quad_segs=quad_segs)
    border = world.border.buffer(-c, quad_segs=quad_segs)
    return border.difference(polygon_union(list(grown))) if len(grown) else border


def dilation_pieces(obstacles, max_vertices: int = DILATION_PIECE_VERTICES) -> np.ndarray:
    """The obstacles as polygons to dilate one by one, (M,) object array: each rectilinear
    obstacle (every edge axis-parallel, as a grid's cells at robot radius 0) with more than
    ``max_vertices`` vertices cut, by halving its bounding box along the longer side, into
    pieces with at most that many (but not below rectangles, and at most
    :data:`_MAX_CUT_DEPTH` halvings deep); the others as they are. The pieces of an obstacle
    are its intersections with boxes that meet only at their edges, so their union is the
    obstacle; an obstacle whose pieces do not add up to its area (never seen) stays whole. A
    grid placed with a yaw has no axis-parallel edges: its obstacles stay whole."""
    out = []
    for polygon in obstacles:
        if shapely.get_num_coordinates(polygon) > max_vertices and _rectilinear(polygon):
            pieces = _cut(polygon, max_vertices, _MAX_CUT_DEPTH)
            area = float(np.sum(shapely.area(np.array(pieces, dtype=object))))
            if abs(area - polygon.area) <= 1e-9 * polygon.area and all(p.is_valid for p in pieces):
                out += pieces
                continue
        out.append(polygon)
    return np.array(out, dtype=object)


def _rectilinear(polygon) -> bool:
    """Whether every edge of the polygon's rings is axis-parallel."""
    for ring in shapely.get_rings(shapely.get_parts(polygon)):
        step = np.diff(shapely.get_coordinates(ring), axis=0)
        if not np.all((step[:, 0] == 0) | (step[:, 1] == 0)):
            return False
    return True


def _cut(polygon, max_vertices: int, depth: int) -> list:
    """The polygon's pieces of at most ``max_vertices`` vertices (list of Polygons)."""
    if shapely.get_num_coordinates(polygon) <= max(max_vertices, _RECTANGLE_COORDINATES) or depth == 0:
        return [polygon]
    x0, y0, x1, y1 = polygon.bounds
    if x1 - x0 >= y1 - y0:
        middle = 0.5 * (x0 + x1)
        halves = [(x0, y0, middle, y1), (middle, y0, x1, y1)]
    else:
        middle = 0.5 * (y0 + y1)
        halves = [(x0, y0, x1, middle), (x0, middle, x1, y1)]
    pieces = []
    for half in halves:
        part = shapely.intersection(polygon, shapely.box(*half))
        # Lines and points where the polygon only touches the cut have no area: the other
        # half's piece holds them.
        for piece in getattr(part, "geoms", [part]):
            if piece.geom_type == "Polygon" and not piece.is_empty:
                pieces += _cut(piece, max_vertices, depth - 1)
    return pieces


class ErosionTimes:
    """The erosions timed on one world (at one ``quad_segs``) and the time of the next one.

    The time of an erosion by c is predicted from the deepest timed erosion no deeper than c,
    scaled by the ratio of the depths (on the nav2 maps the time grows with the depth, about
    linearly up to the obstacles' spacing and more slowly beyond), capped by the time of the
    shallowest timed erosion deeper than c; times :data:`PREDICTION_MARGIN`.

    Get the one of a world with :meth:`of` (it lives in the world's cache, so every plan on
    the map learns from the ones before).
    """

    def __init__(self, world: World, quad_segs: int):
        self.world, self.quad_segs = world, quad_segs
        self._depths: list[float] = []      # sorted
        self._seconds: list[float] = []     # the longest time seen at each depth

    @classmethod
    def of(cls, world: World, quad_segs: int = 4) -> ErosionTimes:
        return world.cached(("erosion_times", quad_segs), lambda: cls(world, quad_segs))

    def __len__(self) -> int:
        return len(self._depths)

    def predict(self, c: float) -> float:
        """Expected seconds of an erosion by ``c`` (map units); needs one timed erosion."""
        if not self._depths:
            raise RuntimeError("no erosion timed yet: calibrate() first")
        k = bisect.bisect_right(self._depths, c)
        below = self._seconds[k - 1] * c / self._depths[k - 1] if k > 0 else np.inf
        above = self._seconds[k] if k < len(self._depths) else np.inf
        return PREDICTION_MARGIN * float(min(below, above))

    def erode(self, c: float, checkpoint: Checkpoint = no_checkpoint):
        """:func:`eroded_free_space` by ``c``, after reserving its predicted time with
        ``checkpoint`` (calibrating first if nothing is timed yet); the time is recorded."""
        if not self._depths:
            self.calibrate(checkpoint)
        checkpoint.reserve(self.predict(c))
        return self._timed(c)

    def calibrate(self, checkpoint: Checkpoint = no_checkpoint) -> None:
        """Time one erosion by :data:`CALIBRATION_DEPTH` of the map's shorter side, reserving
        a guess from the free space's vertex count first."""
        checkpoint.reserve(SECONDS_PER_VERTEX * float(shapely.get_num_coordinates(self.world.free)))
        self._timed(CALIBRATION_DEPTH * float(self.world.extent.min()))

    def _timed(self, c: float):
        t0 = time.perf_counter()
        eroded = eroded_free_space(self.world, c, self.quad_segs)
        seconds = time.perf_counter() - t0
        k = bisect.bisect_left(self._depths, c)
        if k < len(self._depths) and self._depths[k] == c:
            self._seconds[k] = max(self._seconds[k], seconds)
        else:
            self._depths.insert(k, c)
            self._seconds.insert(k, seconds)
        return eroded
