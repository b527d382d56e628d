"""Per-tile copies of the free space that keep only the rings near the tile, so that the exact
"segment in free space" test of a short segment does not pay for the whole map's rings.

GEOS's RelateNG (``relate_pattern``, prepared) decides a segment that touches the free
space's boundary at a vertex in a time that grows with the number of rings: against 1 000
random obstacles (one polygon with ~700 holes) about 75 µs a segment, against the 20 or so
rings near it about 17 µs. Occupancy grids' walls form one long outer ring instead, which no
selection of whole rings shortens, so there the tiles are left out (:data:`MAX_KEPT_FRACTION`).

**Tiles.** At each level the map's bounds are cut into T × T cells of size (sx, sy) (T from
:data:`LEVELS`); tile (i, j) covers its cell widened by half a cell on every side,
[x0 + (i − ½) sx, x0 + (i + 3/2) sx] × (the same in y). A segment belongs to the tile of its
midpoint's cell and is answered there when its bounding box lies inside that tile (every
segment whose extent is at most half a cell along each axis does), at the finest level where
it does and the tile keeps a copy; the others get the whole free space.

**Exactness.** Tile t's copy holds each polygon of the free space whose bounding box meets
the tile, with its exterior ring and those of its holes whose bounding boxes meet the tile.
For a segment s inside the tile: a point of s in a polygon P of the free space lies in the
tile, so P is kept, and P with fewer holes still holds the point; conversely a point of s
in a kept polygon and in none of its kept holes is in no dropped hole either (a dropped
hole's box misses the tile), so it is in the free space. Hence s lies in the free space iff
it lies in the copy. The copy is a valid geometry: a polygon nested in a dropped hole lies
inside that hole's box and is dropped too. Its coordinates are the free space's own, so
GEOS's robust predicates give the same answers (the tests compare them).
"""
from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

#: Tiles per side of the map at each level, finest first: a segment too long for a fine
#: tile may fit a coarser one (whose copies hold more rings, so fewer of them are kept).
LEVELS = (16, 8, 4)

#: A tile keeps its copy only if the copy has at most this fraction of the free space's
#: coordinates; otherwise (a long outer wall in every tile) the copy would gain little and
#: its segments get the whole free space.
MAX_KEPT_FRACTION = 0.25

#: A level whose copies would hold more coordinates than this in all (16 bytes each, 16 MB)
#: is left out: 1 000 random obstacles need 33 000 at the finest level.
MAX_LEVEL_COORDINATES = 1_000_000


class FreeSpaceTiles:
    """The free space ``components`` (its Polygons) per tile of ``bounds`` ``(xmin, ymin,
    xmax, ymax)``, map units, pruned to the rings near the tile, at each of ``levels``
    (tiles per side; module docstring).

    Attributes:
        levels: the :class:`TileGrid` of each level that keeps any copy, finest first.
    """

    def __init__(self, components, bounds: tuple[float, float, float, float],
                 levels: tuple[int, ...] = LEVELS):
        components = np.array(list(components), dtype=object)
        self.levels: list[TileGrid] = []
        if len(components) == 0 or not levels:
            return
        rings, owner = shapely.get_rings(components, return_index=True)
        # get_rings lists each polygon's exterior first, then its holes.
        exterior = np.r_[True, owner[1:] != owner[:-1]]
        limit = MAX_KEPT_FRACTION * int(shapely.get_num_coordinates(components).sum())
        for tiles in levels:
            grid = TileGrid(rings, exterior, limit, bounds, tiles)
            if (grid.copies != None).any():      # noqa: E711 (elementwise)
                self.levels.append(grid)

    def for_segments(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The copy that answers each segment a[i]→b[i] ((N, 2) each) exactly: an (N,) object
        array, None where no level has a copy for the segment."""
        out = np.full(len(a), None, dtype=object)
        todo = np.arange(len(a))
        for grid in self.levels:
            found = grid.for_segments(a[todo], b[todo])
            served = found != None               # noqa: E711
            out[todo[served]] = found[served]
            todo = todo[~served]
            if len(todo) == 0:
                break
        return out


class TileGrid:
    """One level of :class:`FreeSpaceTiles`: T × T tiles of ``bounds``, each with its copy of
    the kept rings (the polygons of ``rings`` (R,) whose exterior and holes meet the tile;
    ``exterior`` (R,) marks the exterior rings), kept if it has at most ``limit`` coordinates
    (and none if they would exceed :data:`MAX_LEVEL_COORDINATES` in all).

    Attributes:
        tiles: T, tiles per side.
        origin: (2,) the bounds' lower-left corner; size: (2,) a cell's (sx, sy), map units.
        copies: (T²,) object array, tile (i, j) at i · T + j: its prepared copy, or None
            where the tile keeps none (no polygon meets it, or the copy would be too large).
    """

    def __init__(self, rings: np.ndarray, exterior: np.ndarray, limit: float,
                 bounds: tuple[float, float, float, float], tiles: int):
        xmin, ymin, xmax, ymax = bounds
        self.tiles = tiles
        self.origin = np.array([xmin, ymin], float)
        self.size = np.array([xmax - xmin, ymax - ymin], float) / tiles
        self.copies = np.full(tiles * tiles, None, dtype=object)
        if not (self.size > 0).all():
            return
        env = shapely.bounds(rings)                                    # (R, 4)
        i, j = np.divmod(np.arange(tiles * tiles), tiles)
        lo = self.origin + (np.column_stack([i, j]) - 0.5) * self.size     # (T², 2)
        hi = lo + 2 * self.size
        # (T², R) whether ring r's box meets tile t; a hole's box lies in its polygon's
        # exterior's, so a kept hole's polygon is kept as well.
        kept = ((env[None, :, 0] <= hi[:, None, 0]) & (env[None, :, 2] >= lo[:, None, 0])
                & (env[None, :, 1] <= hi[:, None, 1]) & (env[None, :, 3] >= lo[:, None, 1]))
        sizes = kept @ shapely.get_num_coordinates(rings)                  # (T²,)
        keep = np.flatnonzero(kept.any(axis=1) & (sizes <= limit))
        if sizes[keep].sum() > MAX_LEVEL_COORDINATES:
            return
        for tile in keep:
            self.copies[tile] = _polygons(rings, exterior, kept[tile])
        shapely.prepare(self.copies[self.copies != None])    # noqa: E711

    def for_segments(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The copy of the tile of each segment's midpoint if the segment lies inside that tile,
        else None: (N, 2), (N, 2) -> (N,) object array."""
        # Clipped: a midpoint on the bounds' upper edge belongs to the last cell. A NaN
        # midpoint (inf + -inf) gets cell 0, and its segment fails the inside test (as
        # infinite ends do).
        with np.errstate(invalid="ignore"):
            cell = np.clip(np.floor(((a + b) * 0.5 - self.origin) / self.size), 0, self.tiles - 1)
        cell[np.isnan(cell)] = 0
        lo = self.origin + (cell - 0.5) * self.size
        hi = lo + 2 * self.size
        inside = ((np.minimum(a, b) >= lo) & (np.maximum(a, b) <= hi)).all(axis=1)
        index = (cell[:, 0] * self.tiles + cell[:, 1]).astype(np.int64)
        return np.where(inside, self.copies.take(index), None)


def _polygons(rings: np.ndarray, exterior: np.ndarray, keep: np.ndarray) -> BaseGeometry:
    """The polygons made of the kept rings (R,), as one Polygon or MultiPolygon: each kept
    exterior ring with the kept holes that follow it. exterior (R,): whether a ring is a
    polygon's exterior (get_rings lists each polygon's exterior, then its holes)."""
    first = np.flatnonzero(exterior)
    end = np.r_[first[1:], len(rings)]
    kept = keep[first]                      # only the kept polygons are visited
    polygons = [shapely.Polygon(rings[shell],
                                holes=list(rings[shell + 1:stop][keep[shell + 1:stop]]))
                for shell, stop in zip(first[kept].tolist(), end[kept].tolist())]
    return polygons[0] if len(polygons) == 1 else shapely.MultiPolygon(polygons)
