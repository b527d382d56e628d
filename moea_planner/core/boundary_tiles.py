"""The free-space boundary with its rings reordered per map tile, nearest first, so that
GEOS's nearest-point search finds the nearest ring early and skips most of the others.

GEOS's nearest points between a segment and a MultiLineString (``DistanceOp``) visit the
rings in their stored order, skip a ring whose bounding box lies farther than the best
distance found so far, and compare the edges of every other ring. In the boundary's own order
the first rings are seldom the nearest, so most rings get their edges compared. Here the map
is cut into T × T tiles, and each tile holds a copy of the boundary whose rings are sorted by
their distance from the tile's centre; a segment is queried against the copy of the tile that
holds its midpoint. Every copy has every ring, so the nearest distance and, barring ties, the
nearest points are those of the plain boundary, bit for bit (the same pair of edges is
compared in both). Where two rings are exactly equally near, GEOS keeps the first it meets,
which is now the first in the tile's order: the clearance is the same, the critical point may
be the other of the two. On potholes E (24 rings) this cuts the nearest-point queries' CPU
instructions by ~16 % (docs/performance.md).
"""
from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

#: Tiles per side of the map, at most. 16 × 16 won over 8 × 8 and 32 × 32 on the potholes
#: scenarios (callgrind, docs/performance.md).
MAX_TILES = 16

#: The copies may hold this many coordinates in all (16 bytes each); a boundary too big for
#: 2 × 2 copies (an occupancy grid's) stays as it is.
MAX_COORDINATES = 1_000_000


class TiledBoundary:
    """Per-tile copies of ``boundary`` (a LineString or MultiLineString) over ``bounds``
    ``(xmin, ymin, xmax, ymax)``, map units. With a single ring, or a boundary too large to
    copy, :meth:`for_segments` returns the boundary itself."""

    def __init__(self, boundary: BaseGeometry, bounds: tuple[float, float, float, float]):
        rings = np.array(list(getattr(boundary, "geoms", [boundary])), dtype=object)
        vertices = max(int(shapely.get_num_coordinates(boundary)), 1)
        tiles = min(MAX_TILES, math.isqrt(MAX_COORDINATES // vertices))
        xmin, ymin, xmax, ymax = bounds
        self.boundary = boundary
        self.origin = np.array([xmin, ymin])
        self.tiles = tiles if len(rings) > 1 and tiles >= 2 and xmax > xmin and ymax > ymin else 0
        self.copies = self.scale = None
        if self.tiles:
            self.scale = self.tiles / np.array([xmax - xmin, ymax - ymin])   # tiles per map unit
            ix, iy = np.divmod(np.arange(self.tiles * self.tiles), self.tiles)
            centres = shapely.points(self.origin + (np.column_stack([ix, iy]) + 0.5) / self.scale)
            # (T², R) distance of each ring to each tile centre; stable, so equal ones keep
            # the boundary's order.
            order = np.argsort(shapely.distance(centres[:, None], rings[None, :]), axis=1,
                               kind="stable")
            self.copies = shapely.multilinestrings(
                rings[order].ravel(), indices=np.repeat(np.arange(len(order)), len(rings)))

    def for_segments(self, a: np.ndarray, b: np.ndarray):
        """The boundary copy to query for each segment a[i]→b[i] ((N, 2) each): an (N,) object
        array of geometries, or the plain boundary when there are no tiles."""
        if not self.tiles:
            return self.boundary
        tile = np.clip(((a + b) * 0.5 - self.origin) * self.scale, 0, self.tiles - 1).astype(np.int64)
        return self.copies.take(tile[:, 0] * self.tiles + tile[:, 1])
