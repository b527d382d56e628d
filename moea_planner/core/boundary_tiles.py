"""The free-space boundary reordered and pruned per map tile, so that GEOS's nearest-point
search finds the nearest ring early and looks at few others.

GEOS's nearest points between a segment and a MultiLineString (``DistanceOp``) visit the
rings in their stored order, skip a ring whose bounding box lies farther than the best
distance found so far, and compare the edges of every other ring; before that, it walks every
ring of the geometry to collect them, which on potholes E costs about a third of the query.
Two measures cut both costs:

* **Order.** The map is cut into T × T tiles; each tile holds a copy of the boundary whose
  rings are sorted by distance from the tile's centre, so the nearest ring is met early and
  the others mostly skipped by their bounding boxes.
* **Pruning.** A segment whose midpoint lies in tile t and whose half-length is at most λ
  has a point within ``d(t) + h`` of its nearest ring (d(t): the clearance of the tile's
  centre, h: the tile's half-diagonal), and every point of it lies within λ of the tile, so a
  ring farther than ``d(t) + h + λ`` from the whole tile (by a lower bound of that distance,
  :func:`_distance_lower`) is strictly farther from the segment than its nearest ring and can
  never be the answer. So per tile and per half-length class λ_k (:data:`HALF_LENGTH_CLASSES`)
  a pruned copy keeps only the rings within that bound, in the tile's order; longer segments,
  and segments whose midpoint lies outside the map, get the tile's whole copy.

GEOS answers with the first ring in visiting order that reaches the minimum distance, and a
pruned ring cannot reach it, so the answers are those of the tile's whole copy bit for bit
(pruning is bounded with a margin of 1e-9 of the map extent, far above rounding).
Against the plain boundary the distances are always the same and the nearest points too,
except where two rings are exactly equally near: then the tile's order decides which one
wins. Pruning pays because GEOS collects a geometry's rings once per query, so fewer rings
mean less work per query as well as fewer candidates.
"""
from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

#: Segments per piece that long rings are cut into (see :func:`_pieces`).
PIECE_SEGMENTS = 32

#: Tiles per side of the map, at most: finer tiles prune more rings but cost memory and
#: build time per map, coarser ones prune less (16 × 16 counted fewest instructions).
MAX_TILES = 16

#: Upper ends of the segment half-length classes, in tile half-diagonals; a segment longer
#: than the last gets its tile's whole copy.
HALF_LENGTH_CLASSES = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)

#: The whole copies may hold this many coordinates in all (16 bytes each): a boundary too big
#: for 2 × 2 copies (an occupancy grid's) stays as it is.
MAX_COORDINATES = 1_000_000

#: The pruned copies may hold this many coordinates in all (32 MB); over it they are left out.
#: 1000 random obstacles (6 100 vertices, 12 × 12 tiles) need 1.2 million, and their nearest-
#: point queries then meet 42 rings instead of 696: the MOEA's part of the run halves.
MAX_PRUNED_COORDINATES = 2_000_000


#: A guess of the build time per boundary vertex, seconds, on the high side: a planner under
#: a time budget does not start the build (one uninterruptible step) when less time is left.
BUILD_SECONDS_PER_VERTEX = 60e-6


class TiledBoundary:
    """Per-tile copies of ``boundary`` (a LineString or MultiLineString) over ``bounds``
    ``(xmin, ymin, xmax, ymax)``, map units, and their pruned versions per tile and segment
    length class. With a single ring, or a boundary too large to copy, :meth:`for_segments`
    returns the boundary itself.

    Attributes:
        tiles: T, tiles per side (0: no copies).
        copies: (T²,) the whole copies, tile (ix, iy) at ix · T + iy (None without tiles).
        scale: (2,) tiles per map unit along x and y (None without tiles).
        table: (T² (C + 1),) the copy each class of segment gets: for tile (ix, iy) from
            (ix · T + iy) · (C + 1) on, one per half-length class, then the whole copy (None
            without tiles).
        half_lengths: (C,) upper ends of the classes, map units (empty without pruning,
            C = 0).
    """

    def __init__(self, boundary: BaseGeometry, bounds: tuple[float, float, float, float]):
        rings = _pieces(np.array(list(getattr(boundary, "geoms", [boundary])), dtype=object))
        vertices = max(int(shapely.get_num_coordinates(boundary)), 1)
        tiles = min(MAX_TILES, math.isqrt(MAX_COORDINATES // vertices))
        xmin, ymin, xmax, ymax = bounds
        self.boundary = boundary
        self.origin = np.array([xmin, ymin])
        self.tiles = tiles if len(rings) > 1 and tiles >= 2 and xmax > xmin and ymax > ymin else 0
        self.copies = self.scale = self.table = None
        self.half_lengths = np.empty(0)
        if self.tiles:
            extent = np.array([xmax - xmin, ymax - ymin])
            self.scale = self.tiles / extent                   # tiles per map unit
            ix, iy = np.divmod(np.arange(self.tiles * self.tiles), self.tiles)
            centres = shapely.points(self.origin + (np.column_stack([ix, iy]) + 0.5) / self.scale)
            # (T², R) distance of each ring to each tile centre; stable, so equal ones keep
            # the boundary's order.
            order = np.argsort(shapely.distance(centres[:, None], rings[None, :]), axis=1,
                               kind="stable")
            self.copies = shapely.multilinestrings(
                rings[order].ravel(), indices=np.repeat(np.arange(len(order)), len(rings)))
            self._build_pruned(rings, order, np.column_stack([ix, iy]), extent)

    def _build_pruned(self, rings: np.ndarray, order: np.ndarray, index: np.ndarray,
                      extent: np.ndarray) -> None:
        """Fill ``table`` and ``half_lengths`` (module docstring); rings (R,), order (T², R)
        each tile's ring indices nearest first, index (T², 2) each tile's (ix, iy), extent (2,)
        map units."""
        T, C = self.tiles, len(HALF_LENGTH_CLASSES)
        size = extent / T
        lo = self.origin + index * size                        # (T², 2) lower-left corners
        half_diagonal = 0.5 * math.hypot(*size)
        # Whole copies as the fallback of every class (the last column).
        table = np.repeat(self.copies[:, None], C + 1, axis=1)
        nearest = shapely.distance(self.boundary, shapely.points(lo + 0.5 * size))   # (T²,)
        lower = np.take_along_axis(_distance_lower(lo, lo + size, rings), order, axis=1)
        # A hair above rounding: a kept ring's bound may be a little loose, a pruned ring is
        # far beyond the minimum.
        margin = 1e-9 * float(extent.max())
        half_lengths = half_diagonal * np.array(HALF_LENGTH_CLASSES)
        limits = nearest[:, None] + half_diagonal + half_lengths[None, :] + margin   # (T², C)
        keep = lower[:, None, :] <= limits[:, :, None]         # (T², C, R), in tile order
        # The classes of a tile are nested (a longer class keeps more rings): consecutive
        # classes keeping as many rings keep the same ones and share a copy.
        kept = keep.sum(axis=2)                                # (T², C)
        fresh = np.ones((T * T, C), bool)
        fresh[:, 1:] = kept[:, 1:] != kept[:, :-1]
        first = np.flatnonzero(fresh)                          # (U,) one (tile, class) per copy
        masks = keep.reshape(T * T * C, -1)[first]             # (U, R) in tile order
        members = order[first // C]                            # (U, R) ring indices
        if int((shapely.get_num_coordinates(rings)[members] * masks).sum()) > MAX_PRUNED_COORDINATES:
            self.table = table[:, -1:].ravel()                 # whole copies only
            return
        copy, position = np.nonzero(masks)
        pruned = shapely.multilinestrings(rings[members[copy, position]], indices=copy)
        table[:, :C] = pruned[(np.cumsum(fresh) - 1).reshape(T * T, C)]
        self.table = table.ravel()
        self.half_lengths = half_lengths

    def for_segments(self, a: np.ndarray, b: np.ndarray):
        """The boundary copy to query for each segment a[i]→b[i] ((N, 2) each): an (N,) object
        array of geometries, or the plain boundary when there are no tiles."""
        if not self.tiles:
            return self.boundary
        T, C = self.tiles, len(self.half_lengths)
        cell = np.floor(((a + b) * 0.5 - self.origin) * self.scale)    # the midpoint's tile
        d = b - a
        half = 0.5 * np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        # Class k holds half-lengths up to half_lengths[k]; beyond the last, and for a midpoint
        # outside the map (clipped to a tile that does not hold it), the whole copy.
        k = np.searchsorted(self.half_lengths, half)
        within = (cell >= 0) & (cell < T)
        k = np.where(within[:, 0] & within[:, 1], k, C)
        tile = np.clip(cell, 0, T - 1).astype(np.int64)
        return self.table.take((tile[:, 0] * T + tile[:, 1]) * (C + 1) + k)


def _distance_lower(lo: np.ndarray, hi: np.ndarray, rings: np.ndarray) -> np.ndarray:
    """A lower bound of the distance from each box [lo[i], hi[i]] ((N, 2) corners) to each
    ring (R,): the distance to the ring's bounding box, or the exact distance where the two
    boxes meet (the border's box holds the whole map). (N, R) map units."""
    env = shapely.bounds(rings)                                # (R, 4): xmin, ymin, xmax, ymax
    gap = [np.maximum(np.maximum(env[None, :, axis] - hi[:, None, axis],
                                 lo[:, None, axis] - env[None, :, axis + 2]), 0) for axis in (0, 1)]
    lower = np.sqrt(gap[0] * gap[0] + gap[1] * gap[1])
    box, ring = np.nonzero(lower == 0)
    boxes = shapely.box(lo[box, 0], lo[box, 1], hi[box, 0], hi[box, 1])
    lower[box, ring] = shapely.distance(boxes, rings[ring])
    return lower


def _pieces(rings: np.ndarray) -> np.ndarray:
    """The rings cut into open pieces of at most :data:`PIECE_SEGMENTS` segments (each
    sharing its end vertices with the next): the same point set, but GEOS can skip a far piece
    of a long ring (a map's outer wall) by its bounding box instead of measuring all of it."""
    counts = shapely.get_num_coordinates(rings) - 1                 # segments per ring
    if counts.max(initial=0) <= PIECE_SEGMENTS:
        return rings
    out = []
    for ring, n in zip(rings.tolist(), counts.tolist()):
        if n <= PIECE_SEGMENTS:
            out.append(ring)
            continue
        coords = shapely.get_coordinates(ring)
        starts = np.arange(0, n, PIECE_SEGMENTS)
        out.extend(shapely.linestrings(coords[k:min(k + PIECE_SEGMENTS, n) + 1])
                   for k in starts.tolist())
    return np.array(out, dtype=object)
