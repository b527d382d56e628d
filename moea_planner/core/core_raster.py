"""A raster of the cells that lie wholly inside the obstacles, to reject blocked chords cheaply.

Most of the long segments the planner tests (the shortest operator's shortcuts, the
visibility graph's candidate edges) cross an obstacle. :meth:`World.chords_free` rejects them
with a prepared ``intersects`` against the obstacles' *core* (the complement of the free space
eroded by a hair), which on an occupancy grid's outlines costs 5-10 µs per chord. Before that,
this raster answers for most of them with a few array lookups: each chord is sampled at
:data:`SAMPLES` points, and a sample inside a cell that the core contains wholly proves that
the chord enters an obstacle.

Exact, not a heuristic: a certified cell's box lies inside the core, which lies at least a
hair (1e-6 of the map extent) inside the obstacles; a sample is computed within a few ulps of
its chord and may be filed into a neighbouring cell by rounding at a cell edge, both far below
the hair. So a rejected chord is one that ``intersects(core)`` would reject as well, and
:meth:`World.chords_free` answers exactly as without the raster; chords with no sample in a
certified cell go on to the exact predicates.
"""
from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

#: Cells along the map's longer side. Finer cells certify more of thin obstacles (a cell must
#: fit inside one) but cost build time: 256 builds in ~40 ms on nav2's depot (30 × 15 m,
#: 0.12 m cells) and rejects 94 % of the blocked chords of a plan there.
CELLS_PER_SIDE = 256

#: Samples per chord, at the midpoints of equal parts: 16 catch most blocked chords at a
#: cost (~0.6 µs per chord) far below the ``intersects`` they replace.
SAMPLES = 16


class CoreRaster:
    """Cells of a regular grid over the map's bounds that the obstacle core contains.

    Attributes:
        origin: (2,) lower-left corner of the grid, map units.
        cell: side of a (square) cell, map units.
        inside: (nx, ny) bool, cell (i, j) spans origin + cell · [i, i+1] × [j, j+1].
        certifies: whether any cell is inside (False: every screen answers False at once).
    """

    def __init__(self, core: BaseGeometry, bounds, cells_per_side: int = CELLS_PER_SIDE):
        """Certify the cells of ``core`` (prepared; a Polygon or MultiPolygon, maybe empty)
        on a grid of ``cells_per_side`` cells along the longer side of ``bounds``
        (xmin, ymin, xmax, ymax)."""
        xmin, ymin, xmax, ymax = (float(v) for v in bounds)
        self.origin = np.array([xmin, ymin])
        self.cell = max(xmax - xmin, ymax - ymin) / cells_per_side
        nx = max(1, math.ceil((xmax - xmin) / self.cell))
        ny = max(1, math.ceil((ymax - ymin) / self.cell))
        self.inside = np.zeros((nx, ny), bool)
        self.certifies = False
        if core.is_empty or not self.cell > 0:
            return
        lo_x, lo_y = np.meshgrid(xmin + self.cell * np.arange(nx), ymin + self.cell * np.arange(ny),
                                 indexing="ij")
        lo_x, lo_y = lo_x.ravel(), lo_y.ravel()
        # Only a cell whose centre is in the core can lie inside it: the cheap point test picks
        # the candidates for the exact box test.
        half = self.cell / 2
        candidates = np.flatnonzero(shapely.contains_xy(core, lo_x + half, lo_y + half))
        boxes = shapely.box(lo_x[candidates], lo_y[candidates],
                            lo_x[candidates] + self.cell, lo_y[candidates] + self.cell)
        flat = self.inside.reshape(-1)
        flat[candidates] = shapely.contains(core, boxes)
        self.certifies = bool(flat.any())

    def blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether a sample of each chord a[i]→b[i] lies in a certified cell, i.e. the chord
        provably enters an obstacle. (N, 2), (N, 2) -> (N,) bool; False says nothing."""
        if len(a) == 0 or not self.certifies:
            return np.zeros(len(a), bool)
        fractions = (np.arange(SAMPLES) + 0.5) / SAMPLES
        nx, ny = self.inside.shape
        scale = 1.0 / self.cell
        # Cell indices of the samples, per axis: (N, SAMPLES). Clipped into the grid: a sample
        # on the grid's far edge belongs to the last cell; one beyond the map's bounds (only
        # from a chord that leaves the map, blocked anyway) to the edge cell next to it.
        i = np.floor((a[:, :1] + fractions * (b[:, :1] - a[:, :1]) - self.origin[0]) * scale)
        j = np.floor((a[:, 1:] + fractions * (b[:, 1:] - a[:, 1:]) - self.origin[1]) * scale)
        i = np.clip(i, 0, nx - 1).astype(np.intp)
        j = np.clip(j, 0, ny - 1).astype(np.intp)
        return self.inside[i, j].any(axis=1)
