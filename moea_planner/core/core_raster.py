"""A raster of the cells that lie wholly inside the obstacles, to reject blocked segments cheaply.

On an occupancy grid's outlines (a vertex at every cell corner) a segment that crosses an
obstacle meets many short boundary edges, and GEOS's ``covers`` of it costs 10-80 µs against
~1 µs for a free one; a prepared ``intersects`` against the obstacles' *core* (the complement
of the free space eroded by a hair) still 5-10 µs. Most of the planner's long segments (the
shortest operator's shortcuts, the visibility graph's candidate edges, long new segments)
cross an obstacle. This raster answers for most of those with a few array lookups: the
segment is sampled at :data:`SAMPLES` points, and a sample inside a cell that the core
contains wholly proves that the segment enters an obstacle.

Exact, not a heuristic: a certified cell's box lies inside the core, which lies at least a
hair (1e-6 of the map extent) inside the obstacles; a sample is computed within a few ulps of
its segment and may be filed into a neighbouring cell by rounding at a cell edge, both far
below the hair. So a rejected segment is one that ``covers`` rejects as well, and
:class:`~.world.World` answers exactly as without the raster; segments with no sample in a
certified cell go on to the exact predicates.

Only maps with a dense boundary get a raster (:data:`MIN_VERTICES_PER_CELL`): on the paper's
polygon maps ``covers`` and ``intersects`` are cheap, and the raster's build and samples cost
more than they save.
"""
from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

#: Cells along the longer side of the free space's bounds. Finer cells certify more of thin
#: obstacles (a cell must fit inside one) but cost build time: 256 builds in ~20 ms on nav2's
#: depot (0.12 m cells at r = 0.2 m).
CELLS_PER_SIDE = 256

#: Boundary vertices per cell from which a map gets a raster. ``covers`` of a crossing
#: segment costs in proportion to the boundary edges it meets. Measured with callgrind on
#: whole plans: nav2's depot at r = 0.2 m (0.075 vertices per cell) 6-14 % fewer
#: instructions with the raster; tb3_world (0.009) 3.6 % more; the paper's potholes maps
#: (0.003) -3 to +6 % per generation.
MIN_VERTICES_PER_CELL = 0.02

#: Segments at least this many cells long are screened by :meth:`World.segments_free`:
#: shorter ones are mostly free, and their ``covers`` is cheap.
SCREEN_MIN_CELLS = 16

#: Share of the cells with their centre in the core that must be certified for the raster
#: to be used. Obstacles thinner than a cell get none: nav2's depot at robot radius 0 (walls
#: one 0.05 m grid cell thick, raster cells of 0.12 m) certifies 2 of its ~2 600 such cells,
#: so sampling every segment against the raster would reject almost nothing; at 0.2 m the
#: share is 0.73, on 1 000 random obstacles 0.35.
MIN_CERTIFIED_SHARE = 0.05

#: Cells per side of the blocks certified first (see :class:`CoreRaster`).
BLOCK = 4

#: Samples per segment, at the midpoints of equal parts: 16 catch most blocked chords (94 %
#: on depot) at ~0.6 µs per segment.
SAMPLES = 16

#: Where along a segment (0 = a, 1 = b) the samples lie.
_SAMPLE_FRACTIONS = (np.arange(SAMPLES) + 0.5) / SAMPLES


class CoreRaster:
    """Cells of a regular grid over the free space's bounds that the obstacle core contains.

    Attributes:
        origin: (2,) lower-left corner of the grid, map units.
        cell: side of a (square) cell, map units.
        inside: (nx, ny) bool, cell (i, j) spans origin + cell · [i, i+1] × [j, j+1].
        dense: whether the boundary is dense (:data:`MIN_VERTICES_PER_CELL`) and the core not
            empty: only then is the raster built, and :class:`~.world.World` decides segments
            from boundary vertices by ``relate_pattern``.
        certifies: whether the raster is worth using: dense, and at least
            :data:`MIN_CERTIFIED_SHARE` of the cells with their centre in the core are inside
            it (False: every screen answers False at once).
    """

    def __init__(self, core: BaseGeometry, bounds, boundary_vertices: int,
                 cells_per_side: int = CELLS_PER_SIDE):
        """Certify the cells of ``core`` (prepared; a Polygon or MultiPolygon, maybe empty)
        on a grid of ``cells_per_side`` cells along the longer side of ``bounds``
        (xmin, ymin, xmax, ymax: the free space's, since every segment between two free
        points lies within them); ``boundary_vertices``: the free space boundary's vertex
        count."""
        xmin, ymin, xmax, ymax = (float(v) for v in bounds)
        self.origin = np.array([xmin, ymin])
        # A World's free space has a positive area, so a positive extent and cell.
        self.cell = max(xmax - xmin, ymax - ymin) / cells_per_side
        nx = max(1, math.ceil((xmax - xmin) / self.cell))
        ny = max(1, math.ceil((ymax - ymin) / self.cell))
        self.inside = np.zeros((nx, ny), bool)
        self.certifies = False
        self.dense = not core.is_empty and boundary_vertices >= MIN_VERTICES_PER_CELL * self.inside.size
        if not self.dense:
            return
        # Blocks of BLOCK × BLOCK cells first: solid regions (unknown space round a SLAM map)
        # are certified a block at a time, and only the other blocks' cells one by one.
        block_shape = (math.ceil(nx / BLOCK), math.ceil(ny / BLOCK))
        blocks, _ = _boxes_inside(core, self.origin, BLOCK * self.cell, block_shape[1],
                                  np.arange(block_shape[0] * block_shape[1]))
        self.inside[:] = np.repeat(np.repeat(blocks.reshape(block_shape), BLOCK, axis=0),
                                   BLOCK, axis=1)[:nx, :ny]
        in_blocks = int(self.inside.sum())       # their centres are in the core too
        rest = np.flatnonzero(~self.inside)
        self.inside.reshape(-1)[rest], centred = _boxes_inside(core, self.origin, self.cell, ny, rest)
        certified = int(self.inside.sum())
        self.certifies = certified > 0 and certified >= MIN_CERTIFIED_SHARE * (in_blocks + centred)

    def worth_screening(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether each segment a[i]→b[i] spans at least :data:`SCREEN_MIN_CELLS` cells along
        x or y. (N, 2), (N, 2) -> (N,) bool."""
        d = np.abs(b - a)
        return np.maximum(d[:, 0], d[:, 1]) >= SCREEN_MIN_CELLS * self.cell

    def blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether a sample of each segment a[i]→b[i] lies in a certified cell, i.e. the
        segment provably enters an obstacle. (N, 2), (N, 2) -> (N,) bool; False says nothing."""
        if len(a) == 0 or not self.certifies:
            return np.zeros(len(a), bool)
        fractions = _SAMPLE_FRACTIONS
        nx, ny = self.inside.shape
        scale = 1.0 / self.cell
        # Cell indices of the samples, per axis: (N, SAMPLES). Clipped into the grid: a sample
        # a rounding error beyond its edge belongs to the edge cell; one farther out lies
        # outside the free space's bounds, so its segment is blocked whatever the cell says.
        i = np.floor((a[:, :1] + fractions * (b[:, :1] - a[:, :1]) - self.origin[0]) * scale)
        j = np.floor((a[:, 1:] + fractions * (b[:, 1:] - a[:, 1:]) - self.origin[1]) * scale)
        i = np.clip(i, 0, nx - 1).astype(np.intp)
        j = np.clip(j, 0, ny - 1).astype(np.intp)
        return self.inside[i, j].any(axis=1)


def _boxes_inside(core: BaseGeometry, origin: np.ndarray, size: float, columns: int,
                  which: np.ndarray) -> tuple[np.ndarray, int]:
    """Whether ``core`` contains the square boxes of side ``size`` at the flat (row-major)
    indices ``which`` (K,) of a grid of boxes from ``origin`` with ``columns`` boxes along y:
    ((K,) bool, how many of the boxes have their centre in the core)."""
    i, j = np.divmod(which, columns)
    lo_x, lo_y = origin[0] + size * i, origin[1] + size * j
    # Only a box whose centre is in the core can lie inside it: the cheap point test picks
    # the candidates for the exact box test.
    inside = shapely.contains_xy(core, lo_x + size / 2, lo_y + size / 2)
    k = np.flatnonzero(inside)
    inside[k] = shapely.contains(core, shapely.box(lo_x[k], lo_y[k], lo_x[k] + size, lo_y[k] + size))
    return inside, len(k)
