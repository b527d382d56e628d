"""The workspace model of paper §3: a border polygon minus polygon obstacles.

The robot is a point; a positive ``robot_radius`` inflates every obstacle and shrinks the border
(Minkowski sum with a disc, approximated by Shapely's buffer with 4 segments per quarter
circle whose arcs circumscribe the disc, so the approximation is conservative: at most 2 % of
the radius too wide, never too narrow; each inflated outline's distance is checked, see
:func:`_inflated`). The free space ``F`` is ``border − ∪ obstacles`` as one (Multi)Polygon, so overlapping
obstacles merge and a gap of zero width between two obstacles (a shared edge) is not passable.
Where obstacles meet at single points only, ``F``'s polygons touch there and a path may pass
through such a point: it touches both obstacles without entering either.

A path is feasible iff every segment is *covered* by ``F``: it may touch an obstacle (pass
through a vertex, run along an edge) but never enter an obstacle's interior nor leave the
border (§3.1: "it is permissible to touch the boundaries of obstacles ... the boundary of the
workspace [is] an obstacle"). Clearance is the Euclidean distance to the boundary of ``F``,
i.e. to the nearest obstacle or to the border (eq. 3).

All queries are vectorised over arrays of points / segments with Shapely 2 prepared
predicates; there is no per-segment Python loop.
"""
from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Sequence

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from shapely.geometry import MultiPolygon, Polygon, box
from shapely.geometry.base import BaseGeometry

from .boundary_tiles import BUILD_SECONDS_PER_VERTEX, TiledBoundary
from .core_raster import CoreRaster
from .errors import (
    EndpointInvalidError,
    GoalOccupiedError,
    GoalOutsideError,
    InvalidMapError,
    NoValidPathError,
    StartOccupiedError,
    StartOutsideError,
    format_point,
)
from .free_tiles import LEVELS, FreeSpaceTiles
from .termination import Checkpoint, no_checkpoint

#: Nearest-point queries of at most this many segments made before the boundary's tiles
#: exist use the plain boundary (a few milliseconds) rather than build the tiles (one
#: uninterruptible step of 0.1-0.2 s on an occupancy grid): a run stopped by its budget
#: before its population was evaluated still evaluates its seeds within the budget.
UNTILED_QUERY_SEGMENTS = 256

#: Segments per quarter circle used for the robot-radius Minkowski sum. GEOS fills the turn θ
#: at a corner with round(θ / (π / 8)) chords (none below π / 16), so one chord can span up to
#: 1.5 quanta (33.75°) where θ falls between quanta; the buffer distance of each polygon is
#: scaled by 1 / cos(s / 2), s the widest chord its corners get (:func:`_inflation_scales`), so
#: that the polygonal arcs circumscribe the true circle: the inflated obstacles contain the
#: exact Minkowski sum (never optimistic) and exceed it by at most 2 % of the radius at the
#: right-angled corners of occupancy grids, at most 4.5 % anywhere.
_BUFFER_QUAD_SEGS = 4

#: Every inflated outline is checked to keep the robot radius (:func:`_inflated`) to within
#: this fraction of the coordinates' magnitude: 4 ulps, their rounding.
_COORDINATE_RTOL = 2.0 ** -50

#: Corrections of one outline at most before an inflation that does not keep the radius is
#: an error (one was always enough in the fuzzer's worlds and on the nav2 maps).
_INFLATION_ROUNDS = 4

#: A map whose extent is below this fraction of its largest coordinate's magnitude is below
#: float64's resolution for planning (a 1e-6 wide map 1e5 from the origin spans ~70 000 ulps;
#: GEOS's overlay then snaps corners and predicates disagree): rejected with a message.
_MIN_RELATIVE_EXTENT = 1e-9


#: Depth (fraction of the map extent) below which a point of an obstacle counts as its core
#: in :meth:`World.chords_free`: far above rounding error, far below any clearance that matters.
_CORE_HAIR = 1e-6

#: Free spaces with more vertices than this get no obstacle core (see World._obstacle_core).
_CORE_MAX_VERTICES = 50_000

#: Whether GEOS decides prepared predicates with RelateNG (GEOS >= 3.13). There, ``covers`` of a
#: segment that starts or ends at a vertex of a dense boundary is slow (40-100 µs on nav2's
#: depot against 1-3 µs for other segments), and ``relate_pattern`` with
#: :data:`_COVERED_BY_FREE`, the same predicate by definition, takes a third to a half of that
#: (World._covered_dense).
_RELATE_NG = shapely.geos_version >= (3, 13, 0)

#: DE-9IM pattern of ``relate(free, segment)`` for "the segment lies in the free space": no
#: point of its interior or of its end points in the free space's exterior. For a non-empty
#: segment this is ``covers`` (GEOS's covers patterns add only "some point in common").
_COVERED_BY_FREE = "******FF*"

#: Largest coordinate magnitude a World accepts, map units (so its extent is below 2e12).
#: Far beyond any real map (UTM northings stay below 1e7 m, the Earth's circumference is
#: 4e7 m), yet everything derived from the coordinates stays finite and meaningful: areas and
#: squared lengths below 1e25, buffers, grid and tile counts from the extent, and float64
#: still resolves 1e-4 map units there. Beyond it (1e308 bounds, say) extent × factors
#: overflow to inf and Shapely / the seeding grids produce inf and NaN.
COORDINATE_LIMIT = 1e12


class MapWarning(UserWarning):
    """An input polygon was skipped or repaired (the message says which one and why)."""


class World:
    """Free space, feasibility and clearance queries for one map.

    Build it with :meth:`from_coordinates` (plain coordinate lists, validated) or directly
    from Shapely polygons (``border`` a Polygon, ``obstacles`` an iterable of Polygons, which
    may have holes). Coordinates are in map units (metres for ROS maps), finite and within
    ±:data:`COORDINATE_LIMIT`; ``robot_radius`` is at most half the border's smaller side.

    Attributes:
        border: the workspace border after shrinking by ``robot_radius``.
        obstacles: tuple of obstacle Polygons after inflation (as given, repaired, not merged).
        free: ``border − ∪ obstacles``, a prepared Polygon or MultiPolygon.
        components: the polygons of ``free``, prepared.
        regions: (len(components),) int, the connected region of each component: components
            that touch at a point (two obstacles meeting at a vertex) share one.
        pinches: (P, 2) the points where the free space touches itself (two components, or
            two rings of one), map units: a path may pass there.
        bounds: ``(xmin, ymin, xmax, ymax)`` of the border as given (before shrinking).
        robot_radius: the inflation radius used.
        simplify: with a robot radius, the largest amount (map units) by which the inflated
            obstacles were allowed to grow (and the shrunk border to shrink) so that their
            outlines need fewer vertices (:func:`simplified_outward`); 0 = exact. Occupancy
            grids use half a cell: a path that clears these obstacles clears the grid's cells
            by the robot radius.
    """

    def __init__(self, border: Polygon, obstacles: Iterable[BaseGeometry] = (),
                 robot_radius: float = 0.0, simplify: float = 0.0):
        robot_radius = _radius(robot_radius)
        if not (math.isfinite(simplify) and simplify >= 0):
            raise InvalidMapError(f"simplify must be a finite distance >= 0, got {simplify!r}")
        obstacles = tuple(obstacles)
        _check_coordinates([border], "the workspace border")
        _check_coordinates(obstacles, "obstacle {}")
        if border.is_empty or border.area <= 0:
            raise InvalidMapError("the workspace border has zero area")
        self.robot_radius = robot_radius
        self.bounds = tuple(float(v) for v in border.bounds)
        half_side = 0.5 * float(self.extent.min())
        if robot_radius > half_side:
            # Shrinking by more than the largest inscribed disc's radius (<= half the smaller
            # side of the bounding box) empties the border; checked before buffering, where a
            # huge radius (1e308) overflows GEOS into NaN.
            raise InvalidMapError(
                f"robot_radius {robot_radius:g} leaves no free space inside the border (it "
                f"exceeds half the border's smaller side, {half_side:g}; bounds {self.bounds})")
        self.original_border = border
        self.original_obstacles = obstacles
        magnitude = float(np.abs(np.asarray(self.bounds)).max())
        if float(self.extent.max()) < _MIN_RELATIVE_EXTENT * magnitude:
            raise InvalidMapError(
                f"the map is {float(self.extent.max()):.3g} map units wide but lies "
                f"{magnitude:.3g} from the origin: below float64's resolution for planning "
                f"(its extent must be at least {_MIN_RELATIVE_EXTENT:g} of its coordinates); "
                "shift its coordinates towards the origin")
        if robot_radius > 0:
            # Rounding allowance of the check that every inflated outline keeps the radius.
            slack = _COORDINATE_RTOL * magnitude
            border = _inflated(np.array([border], dtype=object), -robot_radius, slack)[0]
            geoms = np.array(self.original_obstacles, dtype=object)
            obstacles = list(_inflated(geoms, robot_radius, slack)) if len(geoms) else []
            if simplify > 0:
                obstacles = simplified_outward(obstacles, simplify)
                border = simplified_outward([border], simplify, inward=True)[0]
        else:
            obstacles = list(self.original_obstacles)
        self.simplify = float(simplify) if robot_radius > 0 else 0.0
        if border.is_empty:
            raise InvalidMapError(
                f"robot_radius {robot_radius:g} leaves no free space inside the border")
        self.border = border
        self.obstacles = tuple(obstacles)
        free = _polygonal_part(_free_space(border, obstacles) if obstacles else border)
        if free.is_empty:
            raise InvalidMapError("the obstacles cover the whole workspace: no free space")
        self.free = free
        self.components = tuple(free.geoms) if isinstance(free, MultiPolygon) else (free,)
        self.boundary = free.boundary
        shapely.prepare(self.free)
        shapely.prepare(self.border)
        shapely.prepare(self.boundary)
        for component in self.components:
            shapely.prepare(component)
        self.regions, self.pinches = _touching_regions(self.components)
        self._cache: dict = {}
        self._core = None                # see _obstacle_core

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_coordinates(cls, obstacles: Sequence = (), *, bounds: Sequence[float] | None = None,
                         border: Sequence[Sequence[float]] | None = None,
                         robot_radius: float = 0.0) -> "World":
        """Validate plain coordinates and build a World.

        Args:
            obstacles: a sequence of obstacles; each is either a list of ``[x, y]`` vertices
                (the exterior ring) or a mapping ``{"exterior": [[x, y], ...],
                "holes": [[[x, y], ...], ...]}``.
            bounds: ``[xmin, ymin, xmax, ymax]`` of an axis-aligned workspace, or
            border: the vertices ``[[x, y], ...]`` of the border polygon (exactly one of the two).
            robot_radius: obstacle inflation / border shrink, map units, >= 0 and at most half
                the border's smaller side (a larger one leaves no free space).

        Every coordinate must be finite with magnitude <= :data:`COORDINATE_LIMIT` (1e12 map
        units), so the extent stays below 2e12.

        Raises:
            InvalidMapError: non-finite coordinate or one beyond :data:`COORDINATE_LIMIT`
                (naming the obstacle index and value), a bad border or bounds, a robot_radius
                that leaves no free space. Degenerate obstacles (< 3 distinct vertices or zero
                area) are skipped and self-intersecting ones repaired, each with a
                ``MapWarning``.
        """
        if (bounds is None) == (border is None):
            raise InvalidMapError("give exactly one of 'bounds' or 'border' for the workspace")
        if bounds is not None:
            b = _finite_array(bounds, "bounds")
            if b.shape != (4,):
                raise InvalidMapError(f"bounds must be [xmin, ymin, xmax, ymax], got {list(bounds)!r}")
            if not (b[2] > b[0] and b[3] > b[1]):
                raise InvalidMapError(f"bounds must have xmax > xmin and ymax > ymin, got {b.tolist()}")
            border_poly = box(*b)
        else:
            ring = _ring(border, "border")
            if len(np.unique(ring, axis=0)) < 3 or shapely.make_valid(Polygon(ring)).area == 0:
                raise InvalidMapError("the border needs at least 3 distinct vertices and non-zero area")
            border_poly = _polygon_from_spec(ring, "border")
            if border_poly is None:
                raise InvalidMapError("the border needs at least 3 distinct vertices and non-zero area")
        polys = []
        for index, spec in enumerate(obstacles):
            poly = _polygon_from_spec(spec, f"obstacle {index}")
            if poly is not None:
                polys.append(poly)
        return cls(border_poly, polys, robot_radius=robot_radius)

    def cached(self, key, compute):
        """Memoise ``compute()`` under ``key`` for this world (it never changes once built):
        the seeding step keeps its visibility graph and clearance grids here, the MOEA its
        safety-grid clearances and :meth:`critical_points` its tiled boundary, so later plans
        on the same map skip that work."""
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]

    def is_cached(self, key) -> bool:
        """Whether :meth:`cached` has computed ``key`` for this world."""
        return key in self._cache

    # ------------------------------------------------------------------ queries
    @property
    def extent(self) -> np.ndarray:
        """``(width, height)`` of the bounds, shape (2,)."""
        xmin, ymin, xmax, ymax = self.bounds
        return np.array([xmax - xmin, ymax - ymin])

    def is_free(self, points: np.ndarray) -> np.ndarray:
        """Whether each point lies in the closed free space. points (N, 2) -> (N,) bool."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        return shapely.intersects_xy(self.free, points[:, 0], points[:, 1])

    def segments_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether each segment a[i]→b[i] is covered by the free space. (N, 2), (N, 2) -> (N,) bool.

        On maps with a dense boundary (occupancy grids), where ``covers`` of a segment
        crossing an obstacle is dear, long segments are first screened by the raster of
        :meth:`chords_free` (where it certifies enough of the obstacles,
        :attr:`~.core_raster.CoreRaster.certifies`), and the rest are decided by
        :meth:`_covered_dense`.
        """
        raster = self._core_raster()
        if not raster.dense:
            return shapely.covers(self.free, _segments(a, b))
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        if not raster.certifies:
            return self._covered_dense(a, b)
        long = np.flatnonzero(raster.worth_screening(a, b))
        blocked = long[raster.blocked(a[long], b[long])]
        if len(blocked) == 0:
            return self._covered_dense(a, b)
        free = np.ones(len(a), bool)
        free[blocked] = False
        test = np.flatnonzero(free)
        free[test] = self._covered_dense(a[test], b[test])
        return free

    def chords_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """:meth:`segments_free`, faster when most segments are blocked (long chords across the
        map: shortcuts, visibility-graph edges). (N, 2), (N, 2) -> (N,) bool.

        A segment that meets the obstacles' *core* — everything outside the free space
        eroded by a hair, so strictly inside an obstacle or beyond the border — enters an
        obstacle: on maps with a dense boundary most are rejected by a raster of the cells
        inside the core (:class:`~.core_raster.CoreRaster`), the others by a prepared
        ``intersects``. Only the rest, free ones and ones grazing an obstacle within the
        hair, need the exact ``covers``.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        raster = self._core_raster()
        maybe = np.flatnonzero(~raster.blocked(a, b)) if raster.certifies else None
        ta, tb = (a, b) if maybe is None else (a[maybe], b[maybe])
        lines = _segments(ta, tb)
        free = ~shapely.intersects(self._obstacle_core(), lines)
        if raster.dense:
            free[free] = self._covered_dense(ta[free], tb[free], lines[free])
        else:
            free[free] = shapely.covers(self.free, lines[free])
        if maybe is None:
            return free
        out = np.zeros(len(a), bool)
        out[maybe] = free
        return out

    def _covered_dense(self, a: np.ndarray, b: np.ndarray,
                       lines: np.ndarray | None = None) -> np.ndarray:
        """``covers(free, a[i]→b[i])`` for each segment, exactly, on a dense boundary (a map
        whose :meth:`_core_raster` is built: :attr:`~.core_raster.CoreRaster.dense`).
        (N, 2), (N, 2) -> (N,) bool; ``lines``: the
        segments as LineStrings, if already built.

        Segments with an end point at a boundary vertex (paths through obstacle corners: the
        shortest seed's, visibility-graph edges) are decided by the equivalent
        ``relate_pattern`` where GEOS makes that cheaper (:data:`_RELATE_NG`), against the
        :meth:`free_tiles` copy that holds only the rings near the segment where there is one
        (relate's cost grows with the rings: on 1 000 random obstacles ~100 µs against the
        whole free space, ~20 µs against a copy), the rest by ``covers``. Sparse boundaries
        keep plain ``covers``: there the vertex lookup (~20 µs a call) costs more than it
        saves (with it, generations 2-31 counted 2.9 % more instructions on tb3_world, 0.5 %
        more on potholes E).
        """
        if lines is None:
            lines = _segments(a, b)
        if not _RELATE_NG or len(lines) == 0:
            return shapely.covers(self.free, lines)
        at_vertex = self._boundary_vertices().contains(np.concatenate([a, b])).reshape(2, -1).any(axis=0)
        if not at_vertex.any():
            return shapely.covers(self.free, lines)
        free = np.empty(len(lines), bool)
        free[~at_vertex] = shapely.covers(self.free, lines[~at_vertex])
        # Each against its tile's copy, or the whole free space where no tile has one.
        against = self.free_tiles().for_segments(a[at_vertex], b[at_vertex])
        against[against == None] = self.free          # noqa: E711 (elementwise)
        free[at_vertex] = shapely.relate_pattern(against, lines[at_vertex], _COVERED_BY_FREE)
        return free

    def free_tiles(self) -> FreeSpaceTiles:
        """The free space's per-tile copies (:class:`~.free_tiles.FreeSpaceTiles`, built on
        first use) that decide the segments from boundary vertices in :meth:`_covered_dense`;
        without levels where that does not use them (a sparse boundary, or GEOS without
        RelateNG)."""
        used = _RELATE_NG and self._core_raster().dense
        return self.cached("free tiles", lambda: FreeSpaceTiles(
            self.components, self.free.bounds, levels=LEVELS if used else ()))

    def _boundary_vertices(self) -> "PointSet":
        """The free-space boundary's vertices as a :class:`PointSet` (built on first use)."""
        return self.cached("boundary vertices", lambda: PointSet(shapely.get_coordinates(self.boundary)))

    def _core_raster(self) -> CoreRaster:
        """The raster of the cells inside :meth:`_obstacle_core` (built on first use)."""
        return self.cached("core raster", lambda: CoreRaster(
            self._obstacle_core(), self.free.bounds, shapely.get_num_coordinates(self.boundary)))

    def _obstacle_core(self) -> BaseGeometry:
        """Points at least half a hair (1e-6 of the map extent) inside the complement of the
        free space, prepared (built on first use): the complement eroded by a hair with
        mitred corners, which keep a rectilinear outline's vertex count where round ones
        double it (an occupancy grid's cells at robot radius 0), and a prepared
        ``intersects`` costs with the vertices near the segment (docs/performance.md,
        *Decisions*). A mitred erosion stays a hair away from every edge, which is checked;
        where it comes nearer (never seen), the corners are rounded, with chords that stay
        at least hair · cos(π/8) deep. So the core never reaches the free space."""
        if self._core is None:
            if shapely.get_num_coordinates(self.free) > _CORE_MAX_VERTICES:
                # Eroding a free space this large costs more than the core saves: its chords
                # are few next to the visibility graph's work, and an empty core leaves
                # covers to decide.
                self._core = Polygon()
            else:
                # At least a few ulps of the coordinates, or eroding by it changes nothing.
                hair = max(_CORE_HAIR * float(self.extent.max()),
                           64 * float(np.spacing(np.abs(np.asarray(self.bounds)).max())))
                outside = box(*self.bounds).buffer(10 * hair, join_style="mitre").difference(self.free)
                self._core = outside.buffer(-hair, join_style="mitre")
                shapely.prepare(self._core)            # before the check: it is quick prepared
                if _within(self._core, self.free, 0.5 * hair):
                    self._core = outside.buffer(-hair, quad_segs=2)
            shapely.prepare(self._core)
        return self._core

    def point_clearance(self, points: np.ndarray) -> np.ndarray:
        """Distance of each point to the nearest obstacle or the border; 0 outside free space.

        points (N, 2) -> (N,) float64, map units.
        """
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        d = shapely.distance(self.boundary, shapely.points(points))
        return np.where(self.is_free(points), d, 0.0)

    def segment_clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Minimum distance of each segment a[i]→b[i] to the free-space boundary, (N,) float64.

        Only meaningful for feasible segments (a segment entering an obstacle gets the distance
        to the boundary, which is 0 where it crosses it).
        """
        return shapely.distance(self.boundary, _segments(a, b))

    def critical_points(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The point of each segment a[i]→b[i] closest to the free-space boundary (§4.2), and
        that distance (the segment's clearance). Returns ((N, 2), (N,) float64).

        Each segment is measured against the boundary copy of its map tile, whose rings are
        sorted nearest first and pruned to those that could be nearest to a segment of its
        length (:class:`~.boundary_tiles.TiledBoundary`, built on the first query of more
        than :data:`UNTILED_QUERY_SEGMENTS` segments; smaller queries before that use the plain
        boundary): the plain boundary's answers, except that where two rings are exactly
        equally near the critical point is the one towards the ring that comes first in the
        tile's order."""
        if len(a) <= UNTILED_QUERY_SEGMENTS and not self.is_cached("tiled_boundary"):
            nearest_to = self.boundary
        else:
            nearest_to = self.tiled_boundary().for_segments(a, b)
        lines = shapely.shortest_line(_segments(a, b), nearest_to)
        ends = shapely.get_coordinates(lines).reshape(-1, 2, 2)   # [on the segment, on the boundary]
        gap = ends[:, 1] - ends[:, 0]
        return ends[:, 0], np.sqrt(gap[:, 0] * gap[:, 0] + gap[:, 1] * gap[:, 1])

    def region_of(self, points: np.ndarray) -> np.ndarray:
        """The connected region (:attr:`regions`) of each point, −1 outside the free space;
        a point where regions meet gets one of them. points (N, 2) -> (N,) int64."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.full(len(points), -1, np.int64)
        if len(points):
            tree = self.cached("component_tree", lambda: shapely.STRtree(self.components))
            which, component = tree.query(shapely.points(points), predicate="intersects")
            out[which] = self.regions[component]
        return out

    def tiled_boundary(self, checkpoint: Checkpoint = no_checkpoint) -> TiledBoundary:
        """The boundary's per-tile copies for :meth:`critical_points` (built on first use).
        The build cannot be interrupted: ``checkpoint`` reserves a guess of its time first
        (:data:`~.boundary_tiles.BUILD_SECONDS_PER_VERTEX`)."""
        if not self.is_cached("tiled_boundary"):
            checkpoint.reserve(BUILD_SECONDS_PER_VERTEX
                               * float(shapely.get_num_coordinates(self.boundary)))
        return self.cached("tiled_boundary", lambda: TiledBoundary(self.boundary, self.bounds))

    def check_endpoints(self, start, goal) -> tuple[np.ndarray, np.ndarray]:
        """Validate start and goal; return them as float64 arrays of shape (2,).

        Raises (in this order of checks): ``EndpointInvalidError`` (NaN/inf/shape),
        ``StartOutsideError``/``GoalOutsideError`` (outside the border, after robot-radius
        shrink), ``StartOccupiedError``/``GoalOccupiedError`` (inside an inflated obstacle),
        ``NoValidPathError`` (start and goal lie in different connected regions, :attr:`regions`).
        """
        points = []
        for which, value, outside, occupied in (("start", start, StartOutsideError, StartOccupiedError),
                                                ("goal", goal, GoalOutsideError, GoalOccupiedError)):
            p = np.asarray(value, dtype=float).reshape(-1) if _array_like(value) else None
            if p is None or p.shape != (2,) or not np.all(np.isfinite(p)):
                shown = tuple(np.atleast_1d(np.asarray(value, dtype=float))) if _array_like(value) else (math.nan, math.nan)
                raise EndpointInvalidError(which, (shown + (math.nan, math.nan))[:2],
                                           f"got {value!r}")
            if not shapely.intersects_xy(self.border, p[0], p[1]):
                near_border = (self.robot_radius > 0
                               and shapely.intersects_xy(self.original_border, p[0], p[1]))
                raise outside(p, f"within robot_radius {self.robot_radius:.15g} of the workspace "
                                 f"border (bounds {self.bounds})" if near_border
                              else f"workspace bounds {self.bounds}")
            if not shapely.intersects_xy(self.free, p[0], p[1]):
                raise occupied(p, f"clearance radius {self.robot_radius:g}" if self.robot_radius else "")
            points.append(p)
        s, g = points
        components = np.array(self.components, dtype=object)
        if not np.intersect1d(self.regions[shapely.intersects_xy(components, s[0], s[1])],
                              self.regions[shapely.intersects_xy(components, g[0], g[1])]).size:
            raise NoValidPathError(
                f"no valid path: start {format_point(s)} and goal {format_point(g)} lie in "
                "different connected regions of the free space")
        return s, g

    def path_free(self, points: np.ndarray) -> bool:
        """Whether the whole polyline points (N, 2) is feasible."""
        points = np.asarray(points, dtype=float)
        if len(points) < 2:
            return bool(self.is_free(points).all())
        return bool(self.segments_free(points[:-1], points[1:]).all())


class PointSet:
    """A fixed set of points answering exact membership queries by binary search.

    Args:
        points: (M, 2) float64, map units.
    """

    def __init__(self, points: np.ndarray):
        # Complex numbers sort lexicographically by (x, y): one sorted key per point.
        self._keys = np.unique(_complex_keys(points))

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point is one of the set's, exactly. (N, 2) -> (N,) bool."""
        keys = _complex_keys(points)
        if len(self._keys) == 0:
            return np.zeros(len(keys), bool)
        index = np.searchsorted(self._keys, keys)
        np.minimum(index, len(self._keys) - 1, out=index)
        return self._keys[index] == keys


def _complex_keys(points: np.ndarray) -> np.ndarray:
    """(N, 2) float64 -> (N,) complex128, x + iy (a view where the points are contiguous)."""
    return np.ascontiguousarray(points, dtype=float).reshape(-1, 2).view(np.complex128).ravel()


def _touching_regions(components: Sequence[Polygon]) -> tuple[np.ndarray, np.ndarray]:
    """Where the free space touches itself, and which of its polygons that connects.

    The free space comes out of GEOS's overlay noded: where two of its polygons touch, or one
    polygon's rings touch each other, the point is a vertex of both rings. So the touching
    points are the ring vertices that occur more than once (closing vertices aside), found by
    one sort, instead of intersecting polygons (pairwise overlays, slow on the thousands of
    polygons of a large occupancy grid).
    Returns the connected region of each polygon (C,) int (polygons sharing a vertex are
    connected) and the touching points (P, 2), map units.
    """
    rings, owner = shapely.get_rings(np.array(components, dtype=object), return_index=True)
    coords, ring = shapely.get_coordinates(rings, return_index=True)
    keep = np.ones(len(ring), bool)
    keep[np.cumsum(shapely.get_num_coordinates(rings)) - 1] = False   # each ring's closing copy
    coords, owner = coords[keep], owner[ring[keep]]
    order = np.lexsort((coords[:, 1], coords[:, 0]))
    coords, owner = coords[order], owner[order]
    same = (coords[1:] == coords[:-1]).all(axis=1)        # (V - 1,) equal to the next vertex
    first = np.flatnonzero(same)
    graph = coo_matrix((np.ones(len(first)), (owner[first], owner[first + 1])),
                       shape=(len(components),) * 2)
    pinches = np.unique(coords[first], axis=0) if len(first) else np.empty((0, 2))
    return connected_components(graph, directed=False)[1], pinches


def simplified_outward(polygons: Sequence[BaseGeometry], growth: float, *,
                       inward: bool = False) -> list[BaseGeometry]:
    """Polygons with fewer vertices that contain the given ones and exceed them by at most
    ``growth`` (map units): each is buffered by 0.52 · growth (round joins) and simplified
    with tolerance 0.47 · growth, topology preserved. The simplified boundary lies within the
    tolerance of the buffered one, which lies at least 0.51 · growth from the polygon (the
    buffer's arcs are chords of a circle, at least cos(π/16) of the radius away): so the
    result contains the polygon and lies within 0.99 · growth of it. With ``inward`` it is
    the other way round (a border, which may only shrink). Each result is checked with
    ``covers``; where the check fails (never seen) the polygon is kept as it is.

    Used on inflated obstacles (``World(..., simplify=)``): the arcs of many small buffered
    cells merge into a few long edges."""
    if not polygons:
        return []
    geoms = np.array(polygons, dtype=object)
    sign = -1.0 if inward else 1.0
    grown = shapely.buffer(geoms, sign * 0.52 * growth, quad_segs=_BUFFER_QUAD_SEGS)
    simple = shapely.simplify(grown, 0.47 * growth, preserve_topology=True)
    ok = (shapely.covers(geoms, simple) if inward else shapely.covers(simple, geoms))
    ok &= ~shapely.is_empty(simple) & shapely.is_valid(simple)
    return [s if good else g for s, g, good in zip(simple.tolist(), polygons, ok.tolist())]


def _within(a: BaseGeometry, b: BaseGeometry, distance: float) -> bool:
    """Whether geometries a and b come within ``distance`` of each other (Shapely >= 2.1's
    dwithin, prepared; Shapely 2.0 computes the distance)."""
    dwithin = getattr(shapely, "dwithin", None)
    return bool(dwithin(a, b, distance) if dwithin else shapely.distance(a, b) <= distance)


#: A map farther from the origin than this many times its extent has its free space computed
#: on shifted coordinates (:func:`_free_space`).
_SHIFT_BEYOND_EXTENTS = 4.0


def _free_space(border: BaseGeometry, obstacles: Sequence[BaseGeometry]) -> BaseGeometry:
    """``border − ∪ obstacles``. Far from the origin the overlay runs on coordinates shifted
    by the border's lower-left corner, where that shift is exact for every vertex: GEOS's
    overlay then works at the precision of the map's own size, not of its distance from the
    origin, where its snapping fallback moves corners by ~1e-12 of the coordinates (found by
    the fuzzer: a free space 2.2e-8 deep inside an obstacle, on a map 1.7e-4 wide 7.8e4 from
    the origin). The shift back is exact for the input vertices and rounds the overlay's new
    intersection points to the coordinates' own resolution."""
    xmin, ymin, xmax, ymax = border.bounds
    geoms = np.array([border, *obstacles], dtype=object)
    coords = shapely.get_coordinates(geoms)
    corner = np.array([xmin, ymin])
    extent = max(xmax - xmin, ymax - ymin)
    near_origin = float(np.abs(coords).max()) <= _SHIFT_BEYOND_EXTENTS * extent
    # Near the origin no shift is needed; a shift that rounds a vertex would move the map.
    if near_origin or not np.array_equal((coords - corner) + corner, coords):
        return border.difference(polygon_union(list(obstacles)))
    shifted = shapely.transform(geoms, lambda c: c - corner)
    free = shifted[0].difference(polygon_union(list(shifted[1:])))
    return shapely.transform(free, lambda c: c + corner)


def polygon_union(polygons) -> BaseGeometry:
    """Union of the obstacles. Shapely >= 2.1's disjoint_subset_union_all gives the same union
    and unites only the polygons that overlap, which on grids of many small disjoint polygons
    is most of the work saved; Shapely 2.0 (Ubuntu 24.04) falls back to union_all."""
    union_all = getattr(shapely, "disjoint_subset_union_all", shapely.union_all)
    return union_all(polygons)


def _segments(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    coords = np.empty((len(a), 2, 2))
    coords[:, 0] = a
    coords[:, 1] = np.reshape(b, (-1, 2))
    return shapely.linestrings(coords)


def _array_like(value) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def _finite_array(values, what: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidMapError(f"{what} must hold numbers, got {values!r}") from exc
    bad = ~np.isfinite(arr)
    if bad.any():
        raise InvalidMapError(f"{what} has a non-finite coordinate {arr[bad][0]!r}")
    far = np.abs(arr) > COORDINATE_LIMIT
    if far.any():
        raise InvalidMapError(f"{what} has a coordinate {float(arr[far][0]):g} beyond the "
                              f"limit ±{COORDINATE_LIMIT:g} map units")
    return arr


def _radius(value) -> float:
    """robot_radius as a float, or InvalidMapError unless it is a finite real number >= 0."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidMapError(f"robot_radius must be a finite number >= 0, got {value!r}")
    try:
        radius = float(value)
    except OverflowError:          # a Python int beyond the float range
        raise InvalidMapError("robot_radius must be a finite number >= 0, got an integer "
                              "beyond the float range") from None
    if not math.isfinite(radius) or radius < 0:
        raise InvalidMapError(f"robot_radius must be a finite number >= 0, got {value!r}")
    return radius


def _inflated(polygons: np.ndarray, radius: float, slack: float) -> np.ndarray:
    """``polygons`` (P,) buffered by ``radius`` (< 0: shrunk) with the scales of
    :func:`_inflation_scales`, each checked to keep |radius| from its polygon's outline (to
    within ``slack``, map units) and grown where it does not, (P,).

    GEOS departs from the corner model of the scales in two ways, both found by measuring:
    an edge much shorter than the radius merges the fillets of its two corners into chords
    that span a quantum plus the edge's angle (a sliver 7e-5 thick inflated by 0.9 kept
    0.9 - 6.7e-6), and a buffer GEOS retries at reduced precision rounds its vertices to 12
    significant digits (nav2's depot: 0.2 m - 6.5e-11). A failing outline is grown by twice
    its shortfall with mitred corners (a point beyond it is then farther from the polygon than
    the shortfall plus the old distance; no vertex is added), checked again, at most
    :data:`_INFLATION_ROUNDS` times.

    Raises:
        InvalidMapError: an outline still short of the radius after those rounds.
    """
    shrink = radius < 0
    radius = abs(radius)
    distance = radius * _inflation_scales(polygons)
    out = shapely.buffer(polygons, -distance if shrink else distance, quad_segs=_BUFFER_QUAD_SEGS)
    # Points beyond a buffer's outline are at least this far from its polygon (for a shrunk
    # border: from the border's outline).
    reference = shapely.boundary(polygons) if shrink else polygons
    check = np.arange(len(polygons))
    for corrections in range(_INFLATION_ROUNDS + 1):
        kept = shapely.distance(shapely.boundary(out[check]), reference[check])
        short = kept < radius - slack              # NaN (an empty result) is never short
        if not short.any():
            return out
        check, kept = check[short], kept[short]
        if corrections == _INFLATION_ROUNDS:
            break
        growth = 2 * (radius - kept)
        out[check] = shapely.buffer(out[check], -growth if shrink else growth, join_style="mitre")
    which = "the workspace border" if shrink else f"obstacle {int(check[0])}"
    raise InvalidMapError(
        f"the robot-radius inflation of {which} keeps only {float(kept[0]):.17g} of "
        f"robot_radius {radius:.17g} after {_INFLATION_ROUNDS} corrections of GEOS's buffer; "
        "simplify that outline")


def _inflation_scales(polygons) -> np.ndarray:
    """Buffer distance over robot radius that makes GEOS's round joins at each polygon's
    corners circumscribe the true circle, (P,): 1 / cos(s / 2) with s the widest chord any
    corner of that polygon gets (turn θ filled with round(θ / q) chords, q = π / (2 ·
    quad_segs), a single chord of θ when that rounds to 0). All polygons' corners at once."""
    quantum = math.pi / (2 * _BUFFER_QUAD_SEGS)
    polygons = np.asarray(polygons, dtype=object).reshape(-1)
    widest = np.full(len(polygons), quantum)
    parts, part_owner = shapely.get_parts(polygons, return_index=True)
    rings, ring_part = shapely.get_rings(parts, return_index=True)
    coords, coord_ring = shapely.get_coordinates(rings, return_index=True)
    if len(coords):
        size = np.bincount(coord_ring, minlength=len(rings)) - 1       # without the closing one
        first = np.r_[0, np.cumsum(size + 1)[:-1]]
        position = np.arange(len(coords)) - first[coord_ring]
        corner = (position < size[coord_ring]) & (size[coord_ring] >= 3)
        index = np.flatnonzero(corner)
        ring = coord_ring[index]
        at = position[index]
        previous = np.where(at > 0, index - 1, first[ring] + size[ring] - 1)
        following = np.where(at < size[ring] - 1, index + 1, first[ring])
        c = coords[index]
        u, v = c - coords[previous], coords[following] - c
        turn = np.abs(np.arctan2(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0],
                                 u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1]))
        chords = np.maximum(np.rint(turn / quantum), 1.0)
        np.maximum.at(widest, part_owner[ring_part[ring]], turn / chords)
    return 1.0 / np.cos(0.5 * widest)


def _check_coordinates(geometries: Sequence[BaseGeometry], what: str) -> None:
    """Every vertex of the geometries finite and within ±COORDINATE_LIMIT (one vectorised pass);
    ``what.format(index)`` names the first offending geometry."""
    if not geometries:
        return
    coords, owner = shapely.get_coordinates(np.array(geometries, dtype=object), return_index=True)
    bad = ~np.isfinite(coords) | (np.abs(coords) > COORDINATE_LIMIT)
    if bad.any():
        row = int(np.flatnonzero(bad.any(axis=1))[0])
        value = float(coords[row][bad[row]][0])
        name = what.format(int(owner[row]))
        if not math.isfinite(value):
            raise InvalidMapError(f"{name} has a non-finite coordinate {value!r}")
        raise InvalidMapError(f"{name} has a coordinate {value:g} beyond the limit "
                              f"±{COORDINATE_LIMIT:g} map units")


def _ring(coords, what: str) -> np.ndarray:
    arr = _finite_array(coords, what)
    if arr.size == 0:               # no vertices: degenerate, for the caller to skip or reject
        return np.empty((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidMapError(f"{what} must be a list of [x, y] vertices, got shape {arr.shape}")
    return arr


def _polygon_from_spec(spec, what: str) -> Polygon | None:
    """Turn one obstacle spec into a valid Polygon; None (with a warning) when degenerate."""
    if isinstance(spec, BaseGeometry):
        poly = spec
    else:
        if isinstance(spec, dict):
            if "exterior" not in spec:
                raise InvalidMapError(f"{what} must have an 'exterior' list of vertices")
            exterior = _ring(spec["exterior"], what)
            holes = [_ring(h, f"{what} hole {k}") for k, h in enumerate(spec.get("holes") or [])]
        else:
            exterior, holes = _ring(spec, what), []
        if len(np.unique(exterior, axis=0)) < 3:
            warnings.warn(f"{what} skipped: fewer than 3 distinct vertices", MapWarning, stacklevel=3)
            return None
        for k, hole in enumerate(holes):
            if len(np.unique(hole, axis=0)) < 3:
                warnings.warn(f"{what} hole {k} skipped: fewer than 3 distinct vertices",
                              MapWarning, stacklevel=3)
        poly = Polygon(exterior, [h for h in holes if len(np.unique(h, axis=0)) >= 3])
    if not poly.is_valid:
        reason = shapely.is_valid_reason(poly)
        poly = _polygonal_part(shapely.make_valid(poly))
        if not poly.is_empty and poly.area > 0:
            warnings.warn(f"{what} repaired with shapely.make_valid ({reason})", MapWarning,
                          stacklevel=3)
    if poly.is_empty or poly.area <= 0:
        warnings.warn(f"{what} skipped: zero area", MapWarning, stacklevel=3)
        return None
    return poly


def _polygonal_part(geom: BaseGeometry) -> Polygon | MultiPolygon:
    """Keep only the areal part of a geometry (make_valid/difference may add lines or points)."""
    if isinstance(geom, (Polygon, MultiPolygon)):
        return geom
    polys = [g for g in getattr(geom, "geoms", []) if isinstance(g, (Polygon, MultiPolygon))]
    parts = []
    for g in polys:
        parts.extend(g.geoms if isinstance(g, MultiPolygon) else [g])
    if not parts:
        return Polygon()
    return parts[0] if len(parts) == 1 else MultiPolygon(parts)
