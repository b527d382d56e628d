"""A raster of the free space that answers most segment queries without GEOS, rigorously.

The exact queries of :class:`~.world.World` (``covers`` for feasibility, nearest points for
clearance) cost microseconds each against a boundary of thousands of vertices (an occupancy
grid's), and the planner asks hundreds of thousands of them. Most segments are nowhere near
the boundary, or deep inside an obstacle; a raster proves that cheaply:

1. The map's bounds are cut into square cells of side ``h``. Every cell whose closed square
   may touch the free-space boundary is *mixed*: the boundary is sampled at spacing h/2 and
   each sample marks its cell and the 8 around it (a boundary point lies within h/4 of a
   sample, so in the sample's cell or a neighbour).
2. The other cells are *pure*: no boundary point in them, so each 8-connected group of pure
   cells lies wholly in the free space or wholly outside it; one point test per group
   (``shapely.contains_xy``) tells which (:mod:`scipy.ndimage` labels the groups).
3. For a free pure cell c, every point x of c is at least ``edt(c) − h√2`` from the boundary,
   where ``edt(c)`` is the distance between c's centre and the nearest centre of a cell that
   is not free-pure (the nearest boundary point lies in such a cell; both points lie within
   h√2/2 of their cells' centres): the Euclidean distance transform gives a clearance lower
   bound for every cell at once. Coarser levels (2 × 2 minima, then 4 × 4 ...) bound larger
   blocks.
4. A segment sampled at spacing s ≤ the cell side of a level has every point within s/2 of a
   sample, and clearance is 1-Lipschitz, so its clearance is at least the smallest bound of
   its samples' cells minus s/2. A positive result proves the segment free (no GEOS query)
   and is a valid lower bound of its clearance. A sample strictly inside a cell that lies
   wholly inside an obstacle proves the segment blocked.

Both answers are proofs; whatever they cannot decide goes to GEOS, so results are exactly
those of the exact queries. Building the raster costs one pass over the boundary samples, one
labelling and one distance transform (a few tens of milliseconds for 10⁶ cells).
"""
from __future__ import annotations

import math

import numpy as np
import shapely
from scipy import ndimage

#: Cells along the longer side of the map, at most; and at most this many cells in all.
MAX_CELLS_PER_SIDE = 1024
MAX_CELLS = 1 << 20

#: Samples per segment on the coarse pass of :meth:`ClearanceRaster.lower_bounds`.
_COARSE_SAMPLES = 16
#: Longest segment (in cells) that gets the fine pass at the raster's own resolution.
_FINE_MAX_CELLS = 256
#: A sample this close (in cells) to a cell edge is not trusted to lie in that cell.
_EDGE_EPS = 1e-9


class ClearanceRaster:
    """Rigorous cell-wise clearance bounds of a world's free space (module docstring).

    Args:
        boundary: the free space's boundary (Multi)LineString.
        free: the free space (prepared Polygon or MultiPolygon) for the side of each pure
            group.
        bounds: ``(xmin, ymin, xmax, ymax)`` of the map, map units.
        cell: side of a cell, map units (default: the longer side over
            :data:`MAX_CELLS_PER_SIDE`, enlarged to keep at most :data:`MAX_CELLS` cells).

    Attributes:
        cell: h, map units. origin: (2,) lower-left corner. shape: (ny, nx).
        levels: list of (ny_k, nx_k) float64 arrays, level k's cells of side 2^k h: a lower
            bound of the clearance of every point in the cell, −inf where none is known
            (a mixed cell, or one outside the free space).
        inside: (ny, nx) bool, cells that lie wholly inside an obstacle or beyond the border.
    """

    def __init__(self, boundary, free, bounds: tuple[float, float, float, float],
                 cell: float | None = None):
        xmin, ymin, xmax, ymax = bounds
        width, height = xmax - xmin, ymax - ymin
        if cell is None:
            cell = max(width, height) / MAX_CELLS_PER_SIDE
        cell = max(cell, math.sqrt(width * height / MAX_CELLS))
        nx, ny = max(int(math.ceil(width / cell)), 1), max(int(math.ceil(height / cell)), 1)
        self.cell = float(cell)
        self.origin = np.array([xmin, ymin], dtype=float)
        self.shape = (ny, nx)
        mixed = np.zeros((ny, nx), bool)
        samples = shapely.get_coordinates(shapely.segmentize(boundary, 0.5 * cell))
        ix, iy = self._cells(samples, nx, ny)
        mixed[iy, ix] = True
        mixed = ndimage.binary_dilation(mixed, structure=np.ones((3, 3), bool))
        groups, count = ndimage.label(~mixed, structure=np.ones((3, 3), bool))
        is_free = np.zeros(count + 1, bool)
        if count:
            labels, first = np.unique(groups.ravel(), return_index=True)   # a cell of each
            first = first[labels > 0]
            rows, cols = np.divmod(first, nx)
            centre = self.origin + (np.column_stack([cols, rows]) + 0.5) * cell
            is_free[1:] = shapely.contains_xy(free, centre[:, 0], centre[:, 1])
        free_pure = is_free[groups]
        self.inside = ~mixed & ~free_pure
        # Distance (cell centres) to the nearest cell that is not free-pure; the map's
        # outside counts as such (a zero ring around the raster).
        padded = np.pad(free_pure, 1)
        distance = ndimage.distance_transform_edt(padded)[1:-1, 1:-1] * cell
        lower = np.where(free_pure, distance - math.sqrt(2.0) * cell, -np.inf)
        self.levels = [lower]
        while max(self.levels[-1].shape) > 1:
            self.levels.append(_min_pool(self.levels[-1]))

    def _cells(self, points: np.ndarray, nx: int, ny: int, level: int = 0):
        size = self.cell * (1 << level)
        index = np.floor((points - self.origin) / size).astype(np.int64)
        return (np.clip(index[:, 0], 0, nx - 1), np.clip(index[:, 1], 0, ny - 1))

    # ------------------------------------------------------------------ queries
    def lower_bounds(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """A lower bound of the clearance of each segment a[i]→b[i] ((N, 2) each, map units),
        (N,) float64; −inf where the raster knows none. A positive bound proves the segment
        free. A coarse pass (about 16 samples a segment, on the level whose cells match the
        spacing) decides most segments; segments it leaves at or below 0 and no longer than
        256 cells get a second pass at the raster's own resolution."""
        a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
        d = b - a
        length = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        in_cells = length / self.cell
        # Coarse level: cells about length / 16 wide.
        level = np.clip(np.ceil(np.log2(np.maximum(in_cells / (_COARSE_SAMPLES - 1), 1.0))),
                        0, len(self.levels) - 1).astype(np.int64)
        out = self._sampled(a, d, length, level)
        again = (out <= 0) & (level > 0) & (in_cells <= _FINE_MAX_CELLS)
        if again.any():
            out[again] = np.maximum(out[again], self._sampled(
                a[again], d[again], length[again], np.zeros(int(again.sum()), np.int64)))
        return out

    def _sampled(self, a, d, length, level) -> np.ndarray:
        """Segments sampled at spacing <= their level's cell side: min bound − spacing / 2."""
        size = self.cell * np.exp2(level)
        n = np.ceil(length / size).astype(np.int64) + 1                 # samples per segment
        total = int(n.sum())
        owner = np.repeat(np.arange(len(n)), n)
        first = np.cumsum(n) - n
        t = (np.arange(total) - first[owner]) / np.maximum(n[owner] - 1, 1)
        points = a[owner] + t[:, None] * d[owner]
        values = np.empty(total)
        for k in np.unique(level):
            pick = level[owner] == k
            grid = self.levels[k]
            ix, iy = self._cells(points[pick], grid.shape[1], grid.shape[0], int(k))
            values[pick] = grid[iy, ix]
        least = np.minimum.reduceat(values, first)
        spacing = length / np.maximum(n - 1, 1)
        # The tiny term covers a sample that rounding put in the neighbouring cell.
        return least - 0.5 * spacing - 1e-9 * self.cell

    def crosses_inside(self, a: np.ndarray, b: np.ndarray,
                       max_samples: int = 4096) -> np.ndarray:
        """Whether each segment a[i]→b[i] certainly enters an obstacle (or leaves the border):
        one of its samples (spacing <= h/2, at most ``max_samples``) lies strictly inside a
        cell that lies wholly outside the free space. (N,) bool; False means "not proved"."""
        a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
        d = b - a
        length = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        n = np.minimum(np.ceil(2.0 * length / self.cell).astype(np.int64) + 1, max_samples)
        owner = np.repeat(np.arange(len(n)), n)
        first = np.cumsum(n) - n
        t = (np.arange(int(n.sum())) - first[owner]) / np.maximum(n[owner] - 1, 1)
        f = (a[owner] + t[:, None] * d[owner] - self.origin) / self.cell
        cell = np.floor(f)
        frac = f - cell
        ny, nx = self.shape
        ok = ((frac > _EDGE_EPS) & (frac < 1 - _EDGE_EPS)).all(axis=1)
        ok &= (cell[:, 0] >= 0) & (cell[:, 0] < nx) & (cell[:, 1] >= 0) & (cell[:, 1] < ny)
        hit = np.zeros(len(owner), bool)
        c = cell[ok].astype(np.int64)
        hit[ok] = self.inside[c[:, 1], c[:, 0]]
        return np.logical_or.reduceat(hit, first) if len(hit) else np.zeros(len(a), bool)


def _min_pool(values: np.ndarray) -> np.ndarray:
    """2 × 2 minima of a 2-D array (odd edges padded with −inf)."""
    ny, nx = values.shape
    padded = np.full((ny + ny % 2, nx + nx % 2), -np.inf)
    padded[:ny, :nx] = values
    return padded.reshape(padded.shape[0] // 2, 2, padded.shape[1] // 2, 2).min(axis=(1, 3))
