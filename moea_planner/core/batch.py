"""Padded batches of variable-length paths, so operators run over a whole population at once.

A batch of B paths is stored as ``points`` (B, K, 2) float64 where row b holds ``counts[b]``
real points (start first, goal last) followed by copies of the goal. Padding segments have
zero length, so batched length and turning-angle sums need no masks.

Per segment the batch caches what Shapely computed, so a child only pays for what its operator
changed (map units throughout):

* ``seg_clear`` (B, K−1): the segment's clearance, or a lower bound of it;
* ``seg_upper`` (B, K−1): an upper bound of the clearance; equal to ``seg_clear`` when the
  clearance is known exactly. Both are NaN when nothing is known, ``INFEASIBLE`` when the
  segment enters an obstacle or leaves the border, 0 and +inf when it is known to be free but
  its clearance was never measured, +inf for padding;
* ``seg_crit`` (B, K−1, 2): the segment's critical point (§4.2), NaN = not yet computed;
* ``seg_corridor`` (B, K−1, 2), used with the corridor safety measure only
  (:mod:`.corridor`): NaN while the segment's kind is not known, ``WHOLE`` (both) for a
  segment with no point in the endpoint zones (its corridor clearance is its clearance),
  +inf (both) for one wholly inside them, else bounds [lower, upper] of the clearance of its
  part outside them (0 and +inf until measured).

Edits go through :func:`splice`. A segment whose endpoints are unchanged consecutive points
keeps its cache. A segment made by moving an endpoint or inserting a point into an original
segment S gets *bounds* instead of a Shapely query: clearance is 1-Lipschitz, so every point of
the new segment has clearance ≥ clearance(S) − (its distance to S), and that distance is at
most the larger of its two endpoints' distances to S; when that lower bound is positive the new
segment is certainly feasible. :func:`settle_safety` then queries exactly only the segments that
could hold the path's minimum clearance (lower bound below the path's least upper bound), and
only for paths that could still be non-dominated, so the safety objective is exact where it
matters while most moved segments never reach GEOS.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .corridor import INSIDE as INSIDE_KIND, PARTIAL as PARTIAL_KIND, WHOLE as WHOLE_KIND
from .corridor import CorridorMeasure
from .indexing import gather, nonzero_2d, scatter
from .objectives import batch_length_smoothness
from .pareto import dominated_by
from .world import World

#: seg_clear / seg_upper marker of a segment that enters an obstacle or leaves the border.
INFEASIBLE = -1.0

#: seg_corridor marker of a segment with no point in the endpoint zones.
WHOLE = -2.0

#: Layout of the per-segment cache: [clearance or lower bound, upper bound, critical x, y,
#: corridor lower, corridor upper].
FIELDS = 6
_UNKNOWN = np.array([np.nan, np.nan, np.nan, np.nan, np.nan, np.nan])
_PADDING = np.array([np.inf, np.inf, np.nan, np.nan, np.inf, np.inf])
_FREE_UNMEASURED = np.array([0.0, np.inf, np.nan, np.nan, np.nan, np.nan])   # clear in [0, inf)
_BLOCKED = np.array([INFEASIBLE, INFEASIBLE, np.nan, np.nan, np.nan, np.nan])


@dataclass
class PathBatch:
    """B paths padded to K points. See the module docstring for the layout.

    The per-segment caches live in one (B, K-1, FIELDS) array ``segments`` so that editing,
    copying and padding touch one array; ``seg_clear``, ``seg_upper``, ``seg_crit`` and
    ``seg_corridor`` are writable views of it.

    Attributes:
        points: (B, K, 2) float64, map units.
        counts: (B,) int64, real points per row (>= 2).
        segments: (B, K-1, FIELDS) float64 per-segment cache.
        objectives: (B, 3) float64 (length, safety, smoothness); NaN until evaluated.
    """

    points: np.ndarray
    counts: np.ndarray
    segments: np.ndarray
    objectives: np.ndarray

    @property
    def seg_clear(self) -> np.ndarray:
        """(B, K-1) segment clearance, or a lower bound of it (view)."""
        return self.segments[..., 0]

    @property
    def seg_upper(self) -> np.ndarray:
        """(B, K-1) upper bound of the segment clearance (view)."""
        return self.segments[..., 1]

    @property
    def seg_crit(self) -> np.ndarray:
        """(B, K-1, 2) critical point of each segment (view)."""
        return self.segments[..., 2:4]

    @property
    def seg_corridor(self) -> np.ndarray:
        """(B, K-1, 2) corridor clearance bounds or markers of each segment (view)."""
        return self.segments[..., 4:]

    @classmethod
    def from_paths(cls, paths: list[np.ndarray]) -> "PathBatch":
        """Pack a list of (N_b, 2) arrays (N_b >= 2) into a batch with nothing cached."""
        counts = np.array([len(p) for p in paths], dtype=np.int64)
        width = int(counts.max()) if len(paths) else 2
        points = np.empty((len(paths), width, 2))
        for row, path in enumerate(paths):
            points[row, :len(path)] = path
            points[row, len(path):] = path[-1]
        segments = np.tile(_UNKNOWN, (len(paths), width - 1, 1))
        segments[np.arange(width - 1)[None, :] >= counts[:, None] - 1] = _PADDING
        return cls(points, counts, segments, np.full((len(paths), 3), np.nan))

    @classmethod
    def empty(cls, width: int = 2) -> "PathBatch":
        return cls(np.empty((0, width, 2)), np.empty(0, np.int64),
                   np.empty((0, width - 1, FIELDS)), np.empty((0, 3)))

    def __len__(self) -> int:
        return len(self.counts)

    @property
    def width(self) -> int:
        return self.points.shape[1]

    def take(self, rows) -> "PathBatch":
        """Copy of the given rows (index array or boolean mask), as wide as the longest of
        them needs (one copy: the column slice goes with the row selection)."""
        counts = self.counts[rows]
        width = max(int(counts.max()) if len(counts) else 2, 2)
        if width < self.width:
            return PathBatch(self.points[rows, :width], counts, self.segments[rows, :width - 1],
                             self.objectives[rows])
        return PathBatch(self.points[rows], counts, self.segments[rows], self.objectives[rows])

    def put(self, rows: np.ndarray, other: "PathBatch", source: np.ndarray | None = None) -> None:
        """Overwrite ``rows`` with the rows ``source`` of ``other`` (default: all of them, in
        order), widening self only as far as those paths need (one gather per array, no
        take-and-pad copies of the rows)."""
        if len(rows) == 0:
            return
        pick = slice(None) if source is None else source
        counts = other.counts[pick]
        need = max(int(counts.max()), 2)
        if need > self.width:
            wider = self.padded_to(need)
            self.points, self.segments = wider.points, wider.segments
        width = min(self.width, other.width)      # other's columns beyond it are padding
        points = other.points[pick, :width]
        self.points[rows, :width] = points
        self.segments[rows, :width - 1] = other.segments[pick, :width - 1]
        if width < self.width:
            self.points[rows, width:] = points[:, -1:]
            self.segments[rows, width - 1:] = _PADDING
        self.counts[rows] = counts
        self.objectives[rows] = other.objectives[pick]

    def padded_to(self, width: int) -> "PathBatch":
        """The same paths padded to ``width`` points (>= self.width)."""
        extra = width - self.width
        if extra <= 0:
            return self
        last = self.points[:, -1:, :]
        points = np.concatenate([self.points, np.repeat(last, extra, axis=1)], axis=1)
        segments = np.concatenate([self.segments, np.tile(_PADDING, (len(self), extra, 1))], axis=1)
        return PathBatch(points, self.counts, segments, self.objectives)

    def trimmed(self) -> "PathBatch":
        """Drop padding columns that no row needs (copies them, so the arrays stay
        C-contiguous: the flat gathers and scatters of :mod:`.indexing` need that)."""
        width = max(int(self.counts.max()) if len(self) else 2, 2)
        if width == self.width:
            return self
        return PathBatch(np.ascontiguousarray(self.points[:, :width]), self.counts,
                         np.ascontiguousarray(self.segments[:, :width - 1]), self.objectives)

    def path(self, row: int) -> np.ndarray:
        """Row ``row`` as an (N, 2) array without padding."""
        return self.points[row, :self.counts[row]].copy()

    @staticmethod
    def stack(parts: list[tuple["PathBatch", np.ndarray | None]]) -> "PathBatch":
        """The selected rows of several batches, in order, as one new batch only as wide as
        its longest path needs: each part is (batch, row indices), None for all its rows.
        Every row is copied once (no intermediate take)."""
        chosen = [(b, rows, b.counts[slice(None) if rows is None else rows]) for b, rows in parts]
        chosen = [part for part in chosen if len(part[2])]
        if not chosen:
            return PathBatch.empty()
        width = max(max(int(counts.max()) for _, _, counts in chosen), 2)
        total = sum(len(counts) for _, _, counts in chosen)
        points = np.empty((total, width, 2))
        segments = np.empty((total, width - 1, FIELDS))
        objectives = np.empty((total, 3))
        start = 0
        for b, rows, counts in chosen:
            out = slice(start, start + len(counts))
            w = min(width, b.width)                # b's columns beyond it are padding
            if rows is not None and w == width == b.width:
                # Straight into place, no temporary ("raise" would buffer the output; these
                # row indices come from nonzero/selection, so "clip" never clips).
                np.take(b.points, rows, axis=0, out=points[out], mode="clip")
                np.take(b.segments, rows, axis=0, out=segments[out], mode="clip")
                np.take(b.objectives, rows, axis=0, out=objectives[out], mode="clip")
            else:
                pick = slice(None) if rows is None else rows
                points[out, :w], segments[out, :w - 1] = b.points[pick, :w], b.segments[pick, :w - 1]
                objectives[out] = b.objectives[pick]
            if w < width:
                points[out, w:] = points[out, w - 1:w]
                segments[out, w - 1:] = _PADDING
            start += len(counts)
        return PathBatch(points, np.concatenate([counts for _, _, counts in chosen]), segments,
                         objectives)


def splice(batch: PathBatch, *, moved: np.ndarray | None = None, new_xy: np.ndarray | None = None,
           removed: np.ndarray | None = None, insert_after: np.ndarray | None = None,
           insert_xy: np.ndarray | None = None, new_clear: np.ndarray | None = None,
           insert_clear: np.ndarray | None = None, proven_free: bool = False) -> PathBatch:
    """Apply point edits to every row at once and return the edited batch.

    Args:
        batch: the parents, B rows of width K.
        moved: (B, K) bool, points replaced by ``new_xy`` (B, K, 2).
        removed: (B, K) bool, points deleted.
        insert_after: (B, K) bool, a new point ``insert_xy[b, j]`` (B, K, 2) goes right after
            point j (after its move, if any; allowed even when point j is removed), never
            after the goal (ValueError: the goal must stay last).
        new_clear, insert_clear: optional (B, K) exact clearances of the moved / inserted
            points where the caller knows them (NaN elsewhere); they cap the upper bounds of
            the segments those points end.
        proven_free: with moves only or removals only, the caller has proved free every
            segment the edits create (the position update, the shortest operator): one that
            would have nothing cached is cached as free with its clearance in [0, ∞), as
            :func:`evaluate` would after asking Shapely, unless it has zero length.

    Start and goal must be neither moved nor removed. Cached values survive for every output
    segment whose endpoints are unmoved original points j and j + 1; a segment whose
    endpoints are point j (moved or not), the point inserted after j and point j + 1 (moved
    or not) gets clearance bounds from segment j (module docstring); any other segment (one
    that spans a removed point) starts with nothing cached.
    """
    if removed is None and insert_after is None:
        if moved is None:
            return PathBatch(batch.points.copy(), batch.counts.copy(), batch.segments.copy(),
                             batch.objectives.copy())
        return _move(batch, moved, new_xy, new_clear, proven_free)
    if moved is None and insert_after is None:
        return _remove(batch, removed, proven_free)
    if proven_free:
        raise ValueError("proven_free applies to moves only or removals only, not to mixed "
                         "edits or insertions")
    if insert_after is not None:
        last = np.arange(batch.width)[None, :] == (batch.counts - 1)[:, None]
        if (insert_after & last).any():
            rows = np.nonzero((insert_after & last).any(axis=1))[0]
            raise ValueError(f"insert_after marks the goal of rows {rows.tolist()}: a point "
                             "can only be inserted inside a segment")
    if removed is None:
        return _move_and_insert(batch, moved, new_xy, insert_after, insert_xy, new_clear,
                                insert_clear)
    return _splice(batch, moved, new_xy, removed, insert_after, insert_xy, new_clear, insert_clear)


def _move(batch: PathBatch, moved, new_xy, new_clear, proven_free: bool) -> PathBatch:
    """splice with moves only (mutation, position update): no point changes its index, so
    segment j derives from parent segment j whenever one of its ends moved."""
    B, K = batch.points.shape[:2]
    moved = moved & (np.arange(K)[None, :] < batch.counts[:, None])
    points = np.where(moved[..., None], new_xy, batch.points)
    segments = batch.segments.copy()
    b, j = nonzero_2d(moved[:, :-1] | moved[:, 1:])
    if len(b):
        point_clear = None
        if new_clear is not None:
            point_clear = np.where(moved, new_clear, np.nan)
            point_clear = np.fmin(gather(point_clear, b, j), gather(point_clear, b, j + 1))
        p0, p1 = gather(points, b, j), gather(points, b, j + 1)
        derived = _derived_bounds(batch, b, j, p0, p1, np.ones(len(b), bool), point_clear)
        if proven_free:
            derived[np.isnan(derived[:, 0]) & points_differ(p0, p1)] = _FREE_UNMEASURED
        scatter(segments, b, j, derived)
    return PathBatch(points, batch.counts.copy(), segments, np.full((B, 3), np.nan))


def _remove(batch: PathBatch, removed, proven_free: bool) -> PathBatch:
    """splice with removals only (shortest, shortness): kept points close ranks; a segment
    between points that were consecutive keeps its cache, one spanning a removed point has
    nothing cached (with ``proven_free``: is free with unmeasured clearance)."""
    B, K = batch.points.shape[:2]
    keep = (np.arange(K)[None, :] < batch.counts[:, None]) & ~removed
    counts = keep.sum(axis=1)
    width = max(int(counts.max()), 2)
    rank = np.cumsum(keep, axis=1) - 1
    rows, cols = nonzero_2d(keep)
    origin = np.full((B, width), K, np.int64)              # K = padding
    scatter(origin, rows, gather(rank, rows, cols), cols)
    origin = np.where(origin == K, (batch.counts - 1)[:, None], origin)
    row_index = np.arange(B)[:, None]
    points = gather(batch.points, row_index, origin)
    left, right = origin[:, :-1], origin[:, 1:]
    spanning = _UNKNOWN
    if proven_free:
        # A zero-length segment stays unknown: evaluate discards it like a colliding one.
        spanning = np.where(points_differ(points[:, 1:], points[:, :-1])[..., None],
                            _FREE_UNMEASURED, _UNKNOWN)
    segments = np.where((right == left + 1)[..., None],
                        gather(batch.segments, row_index, np.minimum(left, K - 2)), spanning)
    segments[np.arange(width - 1)[None, :] >= counts[:, None] - 1] = _PADDING
    return PathBatch(points, counts, segments, np.full((B, 3), np.nan))


def _move_and_insert(batch: PathBatch, moved, new_xy, insert_after, insert_xy, new_clear,
                     insert_clear) -> PathBatch:
    """splice with moves and insertions but no removals (the safety operator): every output
    segment lies on one parent segment j — (j, j+1) itself, or the two halves (j, inserted)
    and (inserted, j+1) — so its cache follows from j without the general splice's keys."""
    B, K = batch.points.shape[:2]
    real = np.arange(K)[None, :] < batch.counts[:, None]
    insert_after = insert_after & real
    moved = np.zeros((B, K), bool) if moved is None else moved & real
    src_points = np.where(moved[..., None], new_xy, batch.points) if moved.any() else batch.points
    per_j = real.astype(np.int64) + insert_after
    counts = per_j.sum(axis=1)
    width = max(int(counts.max()) if B else 2, 2)
    pos = np.cumsum(per_j, axis=1) - per_j                 # output column of parent point j
    rows, j = nonzero_2d(real)
    out_col = gather(pos, rows, j)
    # Each row starts as copies of its goal (the parents' last column: the goal or its
    # padding copy), so the output's padding needs no pass of its own.
    points = np.repeat(batch.points[:, -1:], width, axis=1)
    scatter(points, rows, out_col, gather(src_points, rows, j))
    starts = np.zeros((B, width), np.int64)                # 1 where a parent point lands
    scatter(starts, rows, out_col, 1)
    ins_rows, ins_j = nonzero_2d(insert_after)
    ins_col = gather(pos, ins_rows, ins_j) + 1
    ins_xy = gather(insert_xy, ins_rows, ins_j)
    scatter(points, ins_rows, ins_col, ins_xy)
    slot = np.arange(width)[None, :]
    # Output segment c lies on parent segment (number of parent points up to c) - 1.
    parent = np.minimum(np.cumsum(starts[:, :-1], axis=1) - 1, K - 2)
    segments = gather(batch.segments, np.arange(B)[:, None], parent)
    segments[slot[:, :-1] >= counts[:, None] - 1] = _PADDING
    # Re-derive the segments of every parent segment that lost an unmoved end or gained a
    # point: whole ones (both ends original, ``ends``) and the two halves of split ones.
    point_clear = (np.full((B, K), np.nan) if new_clear is None
                   else np.where(moved, new_clear, np.nan))
    b, s = nonzero_2d((moved[:, :-1] | moved[:, 1:]) & ~insert_after[:, :-1] & real[:, 1:])
    clear_ins = (np.full(len(ins_rows), np.nan) if insert_clear is None
                 else gather(insert_clear, ins_rows, ins_j))
    cat = np.concatenate
    scatter(segments, cat([b, ins_rows, ins_rows]), cat([gather(pos, b, s), ins_col - 1, ins_col]),
            _derived_bounds(
                batch, cat([b, ins_rows, ins_rows]), cat([s, ins_j, ins_j]),
                cat([gather(src_points, b, s), gather(src_points, ins_rows, ins_j), ins_xy]),
                cat([gather(src_points, b, s + 1), ins_xy, gather(src_points, ins_rows, ins_j + 1)]),
                np.arange(len(b) + 2 * len(ins_rows)) < len(b),
                cat([np.fmin(gather(point_clear, b, s), gather(point_clear, b, s + 1)),
                     np.fmin(gather(point_clear, ins_rows, ins_j), clear_ins),
                     np.fmin(clear_ins, gather(point_clear, ins_rows, ins_j + 1))])))
    return PathBatch(points, counts, segments, np.full((B, 3), np.nan))


def split_points(batch: PathBatch, k: np.ndarray, first: np.ndarray,
                 second: np.ndarray) -> PathBatch:
    """Replace rotation point k[b] of every row b by the two points first[b], second[b]
    (the smoothness operator's edit), exactly as :func:`splice` would with point k moved to
    ``first`` and ``second`` inserted after it, but with one shifted copy instead of
    splice's general gather.

    k (B,) int in [1, counts − 2]; first, second (B, 2) map units. Output row b has
    counts[b] + 1 points; its segments k−1, k, k+1 (ending or starting at a new point) get
    bounds from parent segments k−1, k, k; all others keep the parent's cache.
    """
    B = len(batch)
    width = max(int(batch.counts.max()) + 1, 2) if B else 2
    rows = np.arange(B)[:, None]
    column = np.arange(width)[None, :]
    after = column > k[:, None]            # output points and segments past the edit shift by one
    points = gather(batch.points, rows, np.where(after, column - 1, column))
    segments = gather(batch.segments, rows, np.where(after[:, :-1], column[:, :-1] - 1,
                                                     column[:, :-1]))
    flat = rows[:, 0]
    scatter(points, flat, k, first)
    scatter(points, flat, k + 1, second)
    # Parent padding shifts with the rest, so padding stays padding; the three new segments:
    # p_{k-1} -> first (both original ends), first -> second and second -> p_{k+1}.
    b = np.concatenate([flat, flat, flat])
    parent = np.concatenate([k - 1, k, k])
    p0 = np.concatenate([gather(batch.points, flat, k - 1), first, second])
    p1 = np.concatenate([first, second, gather(batch.points, flat, k + 1)])
    ends = np.arange(3 * B) < B
    scatter(segments, b, np.concatenate([k - 1, k, k + 1]),
            _derived_bounds(batch, b, parent, p0, p1, ends, None))
    return PathBatch(points, batch.counts + 1, segments, np.full((B, 3), np.nan))


def _splice(batch: PathBatch, moved, new_xy, removed, insert_after, insert_xy, new_clear,
            insert_clear) -> PathBatch:
    """splice in general (moves, removals and insertions together)."""
    B, K = batch.points.shape[:2]
    real = np.arange(K)[None, :] < batch.counts[:, None]
    moved = np.zeros((B, K), bool) if moved is None else moved & real
    removed = np.zeros((B, K), bool) if removed is None else removed & real
    insert_after = np.zeros((B, K), bool) if insert_after is None else insert_after & real
    src_points = np.where(moved[..., None], new_xy, batch.points) if moved.any() else batch.points
    keep = real & ~removed
    # Output slots: for each original j, [point j if kept] then [inserted point if any].
    per_j = keep.astype(np.int64) + insert_after
    counts = per_j.sum(axis=1)
    width = max(int(counts.max()) if B else 2, 2)
    end = np.cumsum(per_j, axis=1)
    pos_point = end - per_j                                   # slot of point j (if kept)
    pos_insert = end - 1                                      # slot of its inserted point
    points = np.empty((B, width, 2))
    # key: 2j for (moved or not) point j, 2j + 1 for the point inserted after j, -1 = padding.
    key = np.full((B, width), -1, np.int64)
    fixed = np.zeros((B, width), bool)                        # an unmoved original point
    point_clear = np.full((B, width), np.nan)                 # known clearance of the point
    # Flat indices: ``source`` into the parents' (B, K), ``target`` into the output (B, width).
    source = keep.reshape(-1).nonzero()[0]
    row, j = np.divmod(source, K)
    out_col = pos_point.reshape(-1)[source]
    target = row * width + out_col
    scatter(points, row, out_col, src_points.reshape(-1, 2).take(source, axis=0))
    key.reshape(-1)[target] = 2 * j
    fixed.reshape(-1)[target] = ~moved.reshape(-1)[source]
    if new_clear is not None:
        point_clear.reshape(-1)[target] = np.where(moved, new_clear, np.nan).reshape(-1)[source]
    if insert_after.any():
        source = insert_after.reshape(-1).nonzero()[0]
        row, j = np.divmod(source, K)
        out_col = pos_insert.reshape(-1)[source]
        target = row * width + out_col
        scatter(points, row, out_col, insert_xy.reshape(-1, 2).take(source, axis=0))
        key.reshape(-1)[target] = 2 * j + 1
        if insert_clear is not None:
            point_clear.reshape(-1)[target] = insert_clear.reshape(-1)[source]
    # Pad with each row's last point.
    slot = np.arange(width)[None, :]
    pad = slot >= counts[:, None]
    last = gather(points, np.arange(B), counts - 1)
    points = np.where(pad[..., None], last[:, None, :], points)
    key[pad] = -1
    segments = _derive_segment_caches(batch, points, key, fixed, point_clear)
    segments[slot[:, :-1] >= counts[:, None] - 1] = _PADDING
    return PathBatch(points, counts, segments, np.full((B, 3), np.nan))


def _derive_segment_caches(batch: PathBatch, points: np.ndarray, key: np.ndarray,
                           fixed: np.ndarray, point_clear: np.ndarray) -> np.ndarray:
    """The (B, W-1, FIELDS) segment cache of spliced ``points`` (B, W, 2) from the parents'
    caches.

    key (B, W): 2j / 2j + 1 / -1 as in :func:`splice`; fixed (B, W): unmoved original point;
    point_clear (B, W): known clearance of new points (NaN = unknown).
    """
    K = batch.width
    left, right = key[:, :-1], key[:, 1:]
    source = np.minimum(np.maximum(left // 2, 0), K - 2)      # the original segment j
    unchanged = (left >= 0) & (left % 2 == 0) & (right == left + 2) & fixed[:, :-1] & fixed[:, 1:]
    derived = ((left >= 0) & (right > left) & (right <= 2 * source + 2) & ~unchanged
               & (left // 2 < (batch.counts - 1)[:, None]))
    old = gather(batch.segments, np.arange(len(source))[:, None], source)   # (B, W-1, F)
    segments = np.where(unchanged[..., None], old, _UNKNOWN)
    if derived.any():
        W = key.shape[1]
        flat = derived.reshape(-1).nonzero()[0]                 # into (B, W-1)
        b, j = np.divmod(flat, W - 1)
        at = b * W + j                                 # its first point, into (B, W)
        key_left, key_right = key.reshape(-1)[at], key.reshape(-1)[at + 1]
        # Both ends are original points (at least one moved), no insertion between them.
        ends = (key_left % 2 == 0) & (key_right == key_left + 2)
        xy = points.reshape(-1, 2)
        clear = point_clear.reshape(-1)
        scatter(segments, b, j, _derived_bounds(
            batch, b, source.reshape(-1)[flat], xy.take(at, axis=0),
            xy.take(at + 1, axis=0), ends, np.fmin(clear[at], clear[at + 1])))
    return segments


def _derived_bounds(batch: PathBatch, b: np.ndarray, s: np.ndarray, p0: np.ndarray,
                    p1: np.ndarray, ends: np.ndarray, point_clear: np.ndarray | None) -> np.ndarray:
    """Cache entries (N, FIELDS) of new segments p0[i]→p1[i] (N, 2) derived from parent segment
    s[i] of row b[i] (module docstring): lower bound = its clearance minus the farther end's
    distance to it; upper bound = its upper bound plus the larger end displacement where both
    ends are its own (moved) ends (``ends``), else +inf, capped by ``point_clear`` (known
    clearance of either end, NaN = unknown). UNKNOWN where the lower bound is not positive
    (feasibility unproved) or the segment has zero length."""
    a0, a1 = gather(batch.points, b, s), gather(batch.points, b, s + 1)   # the parent segment
    old = gather(batch.segments, b, s)
    abx, aby = a1[:, 0] - a0[:, 0], a1[:, 1] - a0[:, 1]
    denom = abx * abx + aby * aby
    denom = np.where(denom > 0, denom, 1.0)
    away = np.sqrt(np.maximum(_squared_distance_to_segment(p0, a0, abx, aby, denom),
                              _squared_distance_to_segment(p1, a0, abx, aby, denom)))
    lower = old[:, 0] - away
    d0, d1 = p0 - a0, p1 - a1
    # sqrt of the sum of squares rather than np.hypot, which is ~3x slower; a bound needs no
    # more than its rounding (the objectives keep hypot).
    shift = np.sqrt(np.maximum(d0[:, 0] * d0[:, 0] + d0[:, 1] * d0[:, 1],
                               d1[:, 0] * d1[:, 0] + d1[:, 1] * d1[:, 1]))
    upper = np.where(ends, old[:, 1] + shift, np.inf)
    if point_clear is not None:
        upper = np.fmin(upper, point_clear)
    out = np.empty((len(b), FIELDS))
    ok = (lower > 0) & points_differ(p0, p1)
    out[:, 0] = np.where(ok, lower, np.nan)
    out[:, 1] = np.where(ok, np.maximum(upper, lower), np.nan)
    out[:, 2:] = np.nan                   # no critical point, corridor kind unknown
    return out


def points_differ(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Whether points p[..., :] and q[..., :] (..., 2) differ, (...) bool: ``(p != q).any(-1)``
    without its reduction over a length-2 axis (NumPy's reduction machinery costs far more
    than the two comparisons it combines)."""
    differ = p != q
    return differ[..., 0] | differ[..., 1]


def _squared_distance_to_segment(p: np.ndarray, a: np.ndarray, abx: np.ndarray,
                                 aby: np.ndarray, denom: np.ndarray) -> np.ndarray:
    """Squared distance of each point p[i] (N, 2) to the segment from a[i] (N, 2) along
    (abx, aby)[i], where denom[i] is the squared segment length (1 for a zero-length one), (N,)."""
    apx, apy = p[:, 0] - a[:, 0], p[:, 1] - a[:, 1]
    t = np.minimum(np.maximum((apx * abx + apy * aby) / denom, 0.0), 1.0)
    dx, dy = apx - t * abx, apy - t * aby
    return dx * dx + dy * dy


def evaluate(world: World, batch: PathBatch, *, exact_safety: bool = True,
             measure: CorridorMeasure | None = None) -> np.ndarray:
    """Fill the clearance caches and objectives of every row; return feasibility (B,) bool.

    Segments with nothing cached get one vectorised feasibility query (``covers``); a free
    one is then known only to have clearance in [0, ∞) until :func:`settle_safety` needs its
    value (most children are dominated, and it is never measured); segments holding bounds
    with a positive lower bound are already known to be free. Length and smoothness are
    exact. With ``exact_safety`` the safety objective is made exact by
    :func:`settle_safety`; without, rows whose minimum clearance is not yet pinned down get
    the pessimistic safety −min(lower bounds) until ``settle_safety`` runs. Infeasible rows
    get NaN objectives. With a corridor ``measure`` the safety objective is the corridor
    clearance (segments wholly inside the endpoint zones do not count).
    """
    b, j = nonzero_2d(np.isnan(batch.seg_clear))          # segments with nothing cached
    if len(b):
        a_pts, b_pts = gather(batch.points, b, j), gather(batch.points, b, j + 1)
        # A zero-length segment has no heading; such a child is discarded like a colliding one.
        free = world.segments_free(a_pts, b_pts)
        free &= points_differ(a_pts, b_pts)
        cache = np.where(free[:, None], _FREE_UNMEASURED, _BLOCKED)
        scatter(batch.segments, b, j, cache)
    # Every segment is now blocked (INFEASIBLE < 0), free (>= 0) or padding (+inf): the
    # row minimum says both feasibility and the pessimistic clearance.
    least = batch.seg_clear.min(axis=1)
    feasible = ~(least < 0)
    length, smooth = batch_length_smoothness(batch.points, batch.counts)
    objectives = np.empty((len(batch), 3))
    objectives[:, 0], objectives[:, 2] = length, smooth
    if measure is None:
        np.negative(least, out=objectives[:, 1])
    else:     # segments of a kind not known yet count with their clearance (a lower bound)
        np.negative(_corridor_lower(batch.segments).min(axis=1), out=objectives[:, 1])
    if not feasible.all():                  # boolean assignment costs more than the test
        objectives[~feasible] = np.nan
    batch.objectives = objectives
    if exact_safety:
        settle_safety(world, batch, measure=measure)
    return feasible


def classify_corridor(batch: PathBatch, rows: np.ndarray, measure: CorridorMeasure) -> None:
    """Fill in the corridor kind (``seg_corridor``) of the given rows' segments that have
    none yet, in place."""
    r, j = np.nonzero(np.isnan(batch.segments[rows, :, 4]))
    if len(r) == 0:
        return
    b = rows[r]
    kinds = measure.kinds(gather(batch.points, b, j), gather(batch.points, b, j + 1))
    values = np.select([kinds == WHOLE_KIND, kinds == INSIDE_KIND], [WHOLE, np.inf], 0.0)
    upper = np.where(kinds == PARTIAL_KIND, np.inf, values)
    batch.segments[b, j, 4] = values
    batch.segments[b, j, 5] = upper


def corridor_kinds(marks: np.ndarray, a: np.ndarray, b: np.ndarray,
                   measure: CorridorMeasure) -> np.ndarray:
    """The corridor kind (:mod:`.corridor` WHOLE, PARTIAL, INSIDE) of segments a[i] → b[i]
    from their cached marks (``seg_corridor``'s first field, (N,)); only the segments with
    none are classified. (N,) int8."""
    kinds = np.where(marks == WHOLE, WHOLE_KIND,
                     np.where(marks == np.inf, INSIDE_KIND, PARTIAL_KIND)).astype(np.int8)
    unknown = np.isnan(marks)
    if unknown.any():
        kinds[unknown] = measure.kinds(a[unknown], b[unknown])
    return kinds


def _corridor_lower(seg: np.ndarray) -> np.ndarray:
    """Lower bound of the corridor clearance of segments ``seg`` (..., F): a whole segment's
    clearance bound, a partial one's corridor bound (its clearance bounds the corridor
    clearance from below too), +inf for one inside the zones; a segment of unknown kind
    counts with its clearance."""
    kind = seg[..., 4]
    return np.where(kind == WHOLE, seg[..., 0], np.fmax(seg[..., 0], kind))


def _corridor_bounds(batch: PathBatch, rows: np.ndarray, measure: CorridorMeasure):
    """Lower and upper bounds of the corridor clearance of the given rows' segments, (n, K-1)
    each (:func:`_corridor_lower`; the upper: a whole segment's clearance bound, a partial
    one's corridor bound, +inf inside the zones), their kinds classified first."""
    classify_corridor(batch, rows, measure)
    seg = batch.segments[rows]
    upper = np.where(seg[..., 4] == WHOLE, seg[..., 1], seg[..., 5])
    return _corridor_lower(seg), upper


def settle_safety(world: World, batch: PathBatch, dominators: np.ndarray | None = None,
                  rounds: int = 1, measure: CorridorMeasure | None = None) -> None:
    """Make the safety objective of the evaluated feasible rows exact, in place.

    A row's minimum clearance lies between the least lower bound and the least upper bound
    ``ceiling`` of its segments, and only segments whose lower bound is below ``ceiling`` can
    hold it ("loose" segments). Rows that some row of ``dominators`` (M, 3) objectives
    dominates even with the best safety they could have (−ceiling) are dropped: they cannot
    enter a Pareto set that contains their dominator, whatever their exact clearance, and keep
    the pessimistic safety −min(lower bounds) and their bounds. For the others, each of the
    first ``rounds`` rounds queries only the loose segment with the lowest lower bound of each
    row (the likeliest minimum: its exact value lowers the ceiling, so the dominance test gets
    sharper and fewer segments stay loose); then all remaining loose segments are queried.
    Potholes E, seed 1, one run: with 0 rounds settling queries 91 000 segments and the safety
    operator 19 000 more (the query also caches each critical point); with 1 round 44 000 +
    49 000; with 3 rounds 31 000 + 56 000. One round costs the fewest instructions
    (callgrind, 30 generations: 1 947 M / 1 897 M / 1 946 M): every round is another pass over
    the open rows. With a corridor ``measure`` the same holds for the corridor clearance
    (a partial segment's exact value is the clearance of its part outside the zones).
    """
    # Rows still open (feasible, with segments that may hold the minimum, not yet beaten):
    # a row leaves for good once it has no loose segment, since only querying its own
    # segments changes its bounds.
    def bounds(rows):
        if measure is None:
            return batch.seg_clear[rows], batch.seg_upper[rows]
        return _corridor_bounds(batch, rows, measure)

    open_rows = np.nonzero(~np.isnan(batch.objectives).any(axis=1))[0]
    lower, upper = bounds(open_rows)
    for round_ in range(rounds + 1):
        ceiling = upper.min(axis=1)
        loose = (upper > lower) & (lower < ceiling[:, None])
        still = loose.any(axis=1)
        if dominators is not None and len(dominators) and still.any():
            best_case = batch.objectives[open_rows[still]]
            best_case[:, 1] = -ceiling[still]
            still[still] = ~dominated_by(best_case, dominators)    # beaten: settled enough
        open_rows, loose, lower = open_rows[still], loose[still], lower[still]
        if len(open_rows) == 0:
            return
        if round_ < rounds:
            b, j = open_rows, np.where(loose, lower, np.inf).argmin(axis=1)
        else:
            b, j = nonzero_2d(loose)
            b = open_rows[b]
        measure_segments(world, batch, b, j, measure)
        lower, upper = bounds(open_rows)       # the next round starts from these
        batch.objectives[open_rows, 1] = -lower.min(axis=1)


def measure_segments(world: World, batch: PathBatch, b: np.ndarray, j: np.ndarray,
                     measure: CorridorMeasure | None = None) -> None:
    """Exact clearance and critical point of segments (b, j) (with a corridor measure:
    partial segments get their exact corridor clearance instead), in place. The critical
    point comes with the exact clearance for little more: the safety operator will not have
    to ask for it again."""
    a_pts, b_pts = gather(batch.points, b, j), gather(batch.points, b, j + 1)
    full = None
    if measure is not None:
        kind = batch.segments[b, j, 4]
        full = ~((kind != WHOLE) & (kind < np.inf))
    if full is not None and not full.all():
        # The partial segments' corridor values and the others' plain ones in one query.
        clear, crit = measure.clearance(world, a_pts, b_pts, plain=full)
        partial = ~full
        batch.segments[b[partial], j[partial], 4] = clear[partial]
        batch.segments[b[partial], j[partial], 5] = clear[partial]
        b, j, crit, clear = b[full], j[full], crit[full], clear[full]
    elif len(b):
        crit, clear = world.critical_points(a_pts, b_pts)
    if len(b):
        exact = gather(batch.segments, b, j)
        exact[:, 0] = exact[:, 1] = clear
        exact[:, 2:4] = crit
        scatter(batch.segments, b, j, exact)
