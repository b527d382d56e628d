"""The six refiner operators of paper §4.2–4.7, each vectorised over a batch of parents.

Every operator takes a :class:`~.batch.PathBatch` of parents (the rows the probability mask
selected) and returns a batch of children of the same length and order, built with
:func:`~.batch.splice` so cached segment clearances survive where segments are unchanged.
Start and goal are never moved. Operators that need a rotation point leave a straight path
(no rotation point) unchanged; the caller only passes rows an operator applies to
(see :func:`applicable`).

Where the paper processes items "in turn" and the outcome does not depend on the order, the
batch form does them at once; deviations are noted per operator.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .batch import PathBatch, corridor_kinds, points_differ, splice, split_points
from .corridor import INSIDE as CORRIDOR_INSIDE, PARTIAL as CORRIDOR_PARTIAL, CorridorMeasure
from .indexing import gather, gather_field, nonzero_2d, scatter
from .objectives import _angle_between
from .seeding import sample_free_points
from .world import World

#: Eq. (8) shrink steps of the position update tested in one GEOS call per pending point.
_SHRINK_LOOKAHEAD = 5

#: Offsets of the 8 neighbouring cells of the safety grid (§4.2).
_NEIGHBOURS = np.array([(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy])


class SafetyGrid:
    """The ``cells`` × ``cells`` grid of the safety operator (§4.2) with a lazy cache of the
    clearance of each cell centre (computed once, the first time an operator asks for it).

    The cache is a flat (cells + 2)² array with a border ring of −inf, so the 8 neighbours of
    any cell are 8 fixed offsets and a neighbour outside the grid never wins.
    """

    def __init__(self, world: World, cells: int):
        self.world = world
        self.cells = cells
        self.origin = np.array(world.bounds[:2])
        self.size = world.extent / cells
        stride = cells + 2
        clearance = np.full((stride, stride), -np.inf)
        clearance[1:-1, 1:-1] = np.nan                       # not computed yet
        self._clearance = clearance.ravel()
        self._stride = stride
        self._offsets = _NEIGHBOURS[:, 0] * stride + _NEIGHBOURS[:, 1]
        # Each cell's safest neighbour (its centre and clearance; NaN until first asked): the
        # winner depends on the cell alone, so later calls look it up instead of comparing 8.
        self._best_xy = np.full((stride * stride, 2), np.nan)
        self._best_clear = np.full(stride * stride, np.nan)

    @classmethod
    def of(cls, world: World, cells: int) -> "SafetyGrid":
        """The world's grid of ``cells`` × ``cells`` (one per map: cell-centre clearances never
        change, so later plans on the map reuse them)."""
        return world.cached(("safety_grid", cells), lambda: cls(world, cells))

    def _centres(self, flat: np.ndarray) -> np.ndarray:
        """Centres (N, 2) of cells given by flat index (N,) into the bordered cache."""
        ix, iy = np.divmod(flat, self._stride)
        return self.origin + (np.column_stack([ix, iy]) - 0.5) * self.size

    def best_neighbour(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The centre and clearance of the safest of the 8 cells around the cell of each point.

        points (S, 2) -> centres (S, 2), clearance (S,) (ties: the first in _NEIGHBOURS order).
        """
        index = np.minimum(np.maximum(np.floor((points - self.origin) / self.size), 0),
                           self.cells - 1).astype(np.int64)
        cell = (index[:, 0] + 1) * self._stride + index[:, 1] + 1
        new = np.isnan(self._best_clear[cell])
        if new.any():
            fresh_cells = np.unique(cell[new])
            neighbours = fresh_cells[:, None] + self._offsets[None, :]     # (U, 8) flat indices
            values = self._clearance[neighbours]
            todo = np.isnan(values)
            if todo.any():
                fresh = np.unique(neighbours[todo])
                self._clearance[fresh] = self.world.point_clearance(self._centres(fresh))
                values = self._clearance[neighbours]
            best = neighbours[np.arange(len(fresh_cells)), np.argmax(values, axis=1)]
            self._best_xy[fresh_cells] = self._centres(best)
            self._best_clear[fresh_cells] = self._clearance[best]
        return self._best_xy.take(cell, axis=0), self._best_clear.take(cell)


def safety(world: World, parents: PathBatch, rng: np.random.Generator, grid: SafetyGrid,
           bottleneck_only: bool = False, measure: CorridorMeasure | None = None
           ) -> tuple[PathBatch, np.ndarray]:
    """§4.2: move each segment's critical point to the safest of its safety-grid neighbours.

    For every segment the critical point (its point closest to an obstacle or the border) is
    compared with the centres of the 8 cells around the grid cell that holds it; the
    candidate with the largest clearance wins (the critical point's own clearance is the
    segment's). A critical point that is a rotation point moves there; one inside the segment
    adds the winner as a new rotation point between the segment's ends; start and goal stay.
    All segments of a path are handled at once from the parent (the paper handles them in
    turn; only a rotation point shared by two segments could see both, and both then propose
    the same move).

    With a corridor ``measure`` (:mod:`.corridor`) segments wholly inside the endpoint zones
    are left alone, and a segment crossing a zone's edge uses the critical point and
    clearance of its part outside the zones.

    Returns the children and the parents' segment cache (B, K−1, F) completed with the
    critical points and exact clearances this call computed (a new array where it learnt
    something, else ``parents.segments`` itself; ``parents`` is never modified), so the caller
    can keep them for the parents' later use.

    ``bottleneck_only`` (an option beyond the paper) refines only the segments whose clearance
    is the path's minimum: the only ones that can change the safety objective. It stops the
    operator from adding a rotation point to every segment of every path it touches.
    """
    B, K = parents.points.shape[:2]
    seg_real = np.arange(K - 1)[None, :] < (parents.counts - 1)[:, None]
    if bottleneck_only:
        path_min = parents.seg_clear.min(axis=1, keepdims=True)
        seg_real &= parents.seg_clear <= path_min
    rows, segs = nonzero_2d(seg_real)
    a = gather(parents.points, rows, segs)
    b = gather(parents.points, rows, segs + 1)
    cache = gather(parents.segments, rows, segs)    # (S, F): clear, upper, critical x, y, ...
    critical = cache[:, 2:4]
    # The move needs each segment's exact clearance: the query that finds the critical point
    # gives it, for segments that only had bounds.
    unknown = np.isnan(critical[:, 0]) | (cache[:, 1] > cache[:, 0])
    segments = parents.segments
    if unknown.any():
        critical[unknown], exact = world.critical_points(a[unknown], b[unknown])
        feasible = cache[:, 0] >= 0
        cache[unknown & feasible, 0] = cache[unknown & feasible, 1] = exact[feasible[unknown]]
        segments = segments.copy()
        scatter(segments, rows[unknown], segs[unknown], cache[unknown])
        # The children derive their segment caches from what was just learnt.
        parents = PathBatch(parents.points, parents.counts, segments, parents.objectives)
    clearance = cache[:, 0]
    refine = np.ones(len(rows), bool)
    if measure is not None:
        critical, clearance = critical.copy(), clearance.copy()
        kinds = corridor_kinds(cache[:, 4], a, b, measure)
        refine = kinds != CORRIDOR_INSIDE
        near = np.minimum(_norms(critical - measure.start), _norms(critical - measure.goal))
        own = np.flatnonzero((kinds == CORRIDOR_PARTIAL) & (near <= measure.zone))
        if len(own):
            clearance[own], critical[own] = measure.clearance(world, a[own], b[own])
    target, target_clear = grid.best_neighbour(critical)
    improved = refine & (target_clear > np.maximum(clearance, 0.0))
    tol = 1e-12 * float(world.extent.max())
    off_a, off_b = np.abs(critical - a), np.abs(critical - b)      # per axis; no length-2 reduce
    at_a = (off_a[:, 0] <= tol) & (off_a[:, 1] <= tol)
    at_b = ~at_a & (off_b[:, 0] <= tol) & (off_b[:, 1] <= tol)
    last = parents.counts[rows] - 1
    moved = np.zeros((B, K), bool)
    new_xy = parents.points.copy()
    insert_after = np.zeros((B, K), bool)
    insert_xy = np.zeros((B, K, 2))
    move_a = improved & at_a & (segs >= 1)
    move_b = improved & at_b & (segs + 1 < last)
    inside = improved & ~at_a & ~at_b
    new_clear = np.full((B, K), np.nan)
    insert_clear = np.full((B, K), np.nan)
    for sel, col, flags, xy, clear in ((move_a, segs, moved, new_xy, new_clear),
                                       (move_b, segs + 1, moved, new_xy, new_clear),
                                       (inside, segs, insert_after, insert_xy, insert_clear)):
        r, c = rows[sel], col[sel]
        scatter(flags, r, c, True)
        scatter(xy, r, c, target[sel])
        scatter(clear, r, c, target_clear[sel])
    return splice(parents, moved=moved, new_xy=new_xy, insert_after=insert_after,
                  insert_xy=insert_xy, new_clear=new_clear, insert_clear=insert_clear), segments


def shortest(world: World, parents: PathBatch, rng: np.random.Generator) -> PathBatch:
    """§4.3: from each point i, jump to the farthest later point j (from the goal backwards
    to i + 2) whose shortcut i → j is collision-free, deleting the points in between; then
    continue from j. Never makes a feasible path infeasible.

    All rows advance together: each step tests every candidate j of every row's current i
    in one vectorised call, so the cost is the number of kept points, not all point pairs.
    """
    B, K = parents.points.shape[:2]
    last = parents.counts - 1
    current = np.zeros(B, np.int64)
    keep = np.zeros((B, K), bool)
    keep[:, 0] = True
    columns = np.arange(K)[None, :]
    rows_all = np.arange(B)
    while True:
        active = current < last
        if not active.any():
            break
        cand = active[:, None] & (columns >= current[:, None] + 2) & (columns <= last[:, None])
        r, j = nonzero_2d(cand)
        visible = np.zeros((B, K), bool)
        if len(r):
            free = _shortcut_within_clearance(parents, current, r, j)
            query = np.flatnonzero(~free)
            rq = r[query]
            free[query] = world.chords_free(gather(parents.points, rq, current[rq]),
                                            gather(parents.points, rq, j[query]))
            scatter(visible, r, j, free)
        # Farthest visible j, else the next point.
        far = np.where(visible.any(axis=1), K - 1 - np.argmax(visible[:, ::-1], axis=1), current + 1)
        nxt = np.where(active, far, current)
        scatter(keep, rows_all, nxt, True)      # finished rows re-mark their last kept point
        current = nxt
    real = columns < parents.counts[:, None]
    # Every kept shortcut was proved free above: evaluate need not ask Shapely again.
    return splice(parents, removed=real & ~keep, proven_free=True)


def _shortcut_within_clearance(batch: PathBatch, current: np.ndarray, r: np.ndarray,
                               j: np.ndarray) -> np.ndarray:
    """Exact sufficient test that the shortcut from point current[r] to point j of row r is
    free, without Shapely: (N,) bool for the N pairs (r, j).

    Every point x of the chord p_i → p_j has a point y on the path between p_i and p_j with the
    same projection on the chord (the path runs continuously from one end to the other), and
    |x − y| is at most h, the largest distance of a path vertex from the chord's line. If h is
    below the smallest cached clearance (lower bound) of the segments between p_i and p_j, x
    lies within the clearance disc of y, so in free space.
    """
    points = batch.points
    K = points.shape[1]
    i = current[r]
    a, b = gather(points, r, i), gather(points, r, j)
    dx, dy = (b - a).T
    length = np.sqrt(dx * dx + dy * dy)          # a sufficient test: np.hypot's care not needed
    # Distance of every point of row r to the chord's line, times its length, (N, K); x and
    # y gathered separately so that the broadcasting runs on contiguous rows.
    xs, ys = points[:, :, 0][r], points[:, :, 1][r]
    offset = np.abs(dx[:, None] * (ys - a[:, 1:]) - dy[:, None] * (xs - a[:, :1]))
    column = np.arange(K)[None, :]
    between = (column > i[:, None]) & (column < j[:, None])
    h = np.where(between, offset, 0.0).max(axis=1) / np.where(length > 0, length, np.inf)
    # Least clearance of the segments from each row's current point on: one running minimum
    # per row (B, K-1), not per pair.
    from_current = np.where(column[:, :-1] >= current[:, None], batch.seg_clear, np.inf)
    lowest = gather(np.minimum.accumulate(from_current, axis=1), r, j - 1)
    return (length > 0) & (h < lowest)


def mutation(world: World, parents: PathBatch, rng: np.random.Generator) -> PathBatch:
    """§4.4: replace one uniformly chosen rotation point by a uniformly random free point."""
    B, K = parents.points.shape[:2]
    k = rng.integers(1, parents.counts - 1)
    moved = np.zeros((B, K), bool)
    moved[np.arange(B), k] = True
    new_xy = parents.points.copy()
    scatter(new_xy, np.arange(B), k, sample_free_points(world, rng, B))
    return splice(parents, moved=moved, new_xy=new_xy)


def smoothness(world: World, parents: PathBatch, rng: np.random.Generator) -> PathBatch:
    """§4.5: replace the rotation point with the sharpest turn by two random points, one on
    each of its two segments."""
    B, K = parents.points.shape[:2]
    steps = np.diff(parents.points, axis=1)
    angles = _angle_between(steps[:, :-1], steps[:, 1:])          # angle at point j+1
    angles[np.arange(K - 2)[None, :] >= (parents.counts - 2)[:, None]] = -1.0
    k = np.argmax(angles, axis=1) + 1
    rows = np.arange(B)
    prev, here, nxt = (gather(parents.points, rows, k - 1), gather(parents.points, rows, k),
                       gather(parents.points, rows, k + 1))
    t = rng.random((B, 2))
    first = prev + t[:, :1] * (here - prev)
    second = here + t[:, 1:] * (nxt - here)
    return split_points(parents, k, first, second)


def shortness(world: World, parents: PathBatch, rng: np.random.Generator) -> PathBatch:
    """§4.6: delete one uniformly chosen rotation point (may make the path infeasible)."""
    B, K = parents.points.shape[:2]
    removed = np.zeros((B, K), bool)
    removed[np.arange(B), rng.integers(1, parents.counts - 1)] = True
    return splice(parents, removed=removed)


def position_update(world: World, parents: PathBatch, rng: np.random.Generator,
                    velocity_fraction: float, max_shrink_steps: int) -> PathBatch:
    """§4.7, eq. (7)–(8): move every rotation point p_i by
    v = r1 (p_{i−1} − p_i) + r2 (p_{i+1} − p_i), clamped per axis to ±velocity_fraction of
    the workspace extent; while the new point or one of its two new segments is not free,
    shrink it towards p_i by eq. (8) (fresh r3 each step). After ``max_shrink_steps`` failed
    steps the point stays at p_i, so a feasible parent stays feasible. r1, r2, r3 are scalars
    per point.

    The paper moves the points in path order, checking p_{i−1}^new → p_i^new. Here the odd
    rotation points move first (their neighbours fixed), then the even ones against the
    moved odd ones: every segment is still checked against the neighbours' final positions,
    and each half is one vectorised pass instead of one pass per point. A new segment whose
    ends moved less than the old segment's cached clearance is free without a Shapely query.
    """
    B, K = parents.points.shape[:2]
    points = parents.points.copy()
    moved = np.zeros((B, K), bool)
    vmax = velocity_fraction * world.extent
    column = np.arange(K)[None, :]
    rotation = (column >= 1) & (column < (parents.counts - 1)[:, None])
    for parity in (1, 0):
        rows, cols = nonzero_2d(rotation & (column % 2 == parity))
        if len(rows) == 0:
            continue
        here = gather(points, rows, cols)
        before = gather(points, rows, cols - 1)
        after = gather(points, rows, cols + 1)
        r = rng.random((len(rows), 2))
        v = r[:, :1] * (before - here) + r[:, 1:] * (after - here)
        cand = here + np.minimum(np.maximum(v, -vmax), vmax)
        # Exact shortcut: if both ends of a segment move by at most d, every point of the new
        # segment lies within d of the old one, so it is free when the old segment's cached
        # clearance exceeds d (NaN or negative clearances never pass). ``limit``: the largest
        # move of the point itself that both its segments allow (-inf: none).
        clear_before = gather_field(parents.segments, rows, cols - 1, 0)
        clear_after = gather_field(parents.segments, rows, cols, 0)
        moved_before = _norms(before - gather(parents.points, rows, cols - 1))
        moved_after = _norms(after - gather(parents.points, rows, cols + 1))
        limit = np.where((clear_before > moved_before) & (clear_after > moved_after),
                         np.minimum(clear_before, clear_after), -np.inf)
        ok = _move_ok(world, here, cand, before, after, limit)
        pending = np.flatnonzero(~ok)
        tested = 1
        # The shrink steps of the points still pending are tested several at a time: the
        # chain of eq. (8) candidates is drawn ahead (the same chain the step-by-step loop
        # would draw) and each point takes its first feasible one; fewer, larger GEOS calls.
        while len(pending) and tested < max_shrink_steps:
            steps = min(_SHRINK_LOOKAHEAD, max_shrink_steps - tested)
            r3 = rng.random((len(pending), steps, 1))
            chain = np.empty((len(pending), steps, 2))
            previous = cand[pending]
            for k in range(steps):
                previous = r3[:, k] * here[pending] + (1 - r3[:, k]) * previous
                chain[:, k] = previous
            flat = np.repeat(pending, steps)
            ok = _move_ok(world, here[flat], chain.reshape(-1, 2), before[flat], after[flat],
                          limit[flat], point_test=True).reshape(-1, steps)
            found = ok.any(axis=1)
            first = np.argmax(ok, axis=1)
            cand[pending[found]] = chain[np.flatnonzero(found), first[found]]
            cand[pending[~found]] = chain[~found, -1]
            pending = pending[~found]
            tested += steps
        cand[pending] = here[pending]
        changed = points_differ(cand, here)
        scatter(points, rows, cols, cand)
        scatter(moved, rows[changed], cols[changed], True)
    # Every new segment passed the feasibility check above: evaluate need not ask again.
    return splice(parents, moved=moved, new_xy=points, proven_free=True)


def _move_ok(world: World, here: np.ndarray, cand: np.ndarray, before: np.ndarray,
             after: np.ndarray, limit: np.ndarray, point_test: bool = False) -> np.ndarray:
    """Whether each candidate cand[i] and both its segments before[i] → cand[i] → after[i]
    are free, (N,) bool: by the within-clearance shortcut (a move below limit[i]) or Shapely
    (two covered segments also prove their common point free). With ``point_test`` the
    candidate points are tested first and only the free ones' segments go to ``covers``: that
    pays for the shrink steps of points that already failed (a point on an obstacle's edge
    moving into it), not for first moves (few of them land inside an obstacle)."""
    ok = limit > _norms(cand - here)
    exact = np.flatnonzero(~ok)
    if point_test and len(exact):
        exact = exact[world.is_free(cand[exact])]
    if len(exact):
        both = world.segments_free(np.concatenate([before[exact], cand[exact]]),
                                   np.concatenate([cand[exact], after[exact]]))
        ok[exact] = both[:len(exact)] & both[len(exact):]
    return ok


def _norms(v: np.ndarray) -> np.ndarray:
    """Euclidean length of each row of v (N, 2): ``np.linalg.norm(v, axis=1)``, bit for bit,
    without its generic-axis overhead."""
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1])


# ---------------------------------------------------------------------------- operator objects
@dataclass(frozen=True)
class Offspring:
    """What an operator produced for its parents.

    Attributes:
        children: one child per parent, same order.
        parent_segments: (B, K−1, 4) the parents' segment cache as the operator completed it
            (critical points and exact clearances it had to compute), or None if it learnt
            nothing: the planner keeps it in POP so later stages need not ask again.
    """

    children: PathBatch
    parent_segments: np.ndarray | None = None


class Operator(ABC):
    """A refiner operator of §4.1: its name, the probability of refining an individual each
    generation, and what its child replaces.

    ``replaces_parent`` False: a feasible child joins NEWPOP (operators 1–5 of §4.1);
    True: a feasible child replaces its parent in POP (the position update, step (iv)). In
    both cases an infeasible child makes the planner replace the parent by a repository
    member REP[h] before the next operator sees it.

    Subclasses define :meth:`refine` (around the vectorised kernel) and may narrow
    :meth:`applicable`. Neither modifies the parents.
    """

    name = ""
    replaces_parent = False

    def __init__(self, probability: float):
        self.probability = probability

    def __repr__(self) -> str:
        return f"{type(self).__name__}(probability={self.probability})"

    def applicable(self, batch: PathBatch) -> np.ndarray:
        """(B,) bool: the rows this operator can change (by default: paths with a rotation
        point)."""
        return batch.counts > 2

    @abstractmethod
    def refine(self, world: World, parents: PathBatch, rng: np.random.Generator) -> Offspring:
        """One child per parent (of the rows :meth:`applicable` allows)."""


class SafetyOperator(Operator):
    """§4.2 on a :class:`SafetyGrid` (see :func:`safety`)."""

    name = "safety"

    def __init__(self, probability: float, grid: SafetyGrid, bottleneck_only: bool = False,
                 measure: CorridorMeasure | None = None):
        super().__init__(probability)
        self.grid = grid
        self.bottleneck_only = bottleneck_only
        self.measure = measure

    def applicable(self, batch: PathBatch) -> np.ndarray:
        return np.ones(len(batch), bool)          # a straight path has a critical point too

    def refine(self, world: World, parents: PathBatch, rng: np.random.Generator) -> Offspring:
        children, segments = safety(world, parents, rng, self.grid, self.bottleneck_only,
                                    self.measure)
        return Offspring(children, None if segments is parents.segments else segments)


class ShortestOperator(Operator):
    """§4.3 (see :func:`shortest`)."""

    name = "shortest"

    def refine(self, world, parents, rng):
        return Offspring(shortest(world, parents, rng))


class MutationOperator(Operator):
    """§4.4 (see :func:`mutation`)."""

    name = "mutation"

    def refine(self, world, parents, rng):
        return Offspring(mutation(world, parents, rng))


class SmoothnessOperator(Operator):
    """§4.5 (see :func:`smoothness`)."""

    name = "smoothness"

    def refine(self, world, parents, rng):
        return Offspring(smoothness(world, parents, rng))


class ShortnessOperator(Operator):
    """§4.6 (see :func:`shortness`)."""

    name = "shortness"

    def refine(self, world, parents, rng):
        return Offspring(shortness(world, parents, rng))


class PositionUpdateOperator(Operator):
    """§4.7, eq. (7)–(8) (see :func:`position_update`); its feasible child replaces its
    parent."""

    name = "position_update"
    replaces_parent = True

    def __init__(self, probability: float, velocity_fraction: float, max_shrink_steps: int):
        super().__init__(probability)
        self.velocity_fraction = velocity_fraction
        self.max_shrink_steps = max_shrink_steps

    def refine(self, world, parents, rng):
        return Offspring(position_update(world, parents, rng, self.velocity_fraction,
                                         self.max_shrink_steps))


def paper_operators(config, grid: SafetyGrid,
                    measure: CorridorMeasure | None = None) -> tuple[Operator, ...]:
    """The six operators of §4.1 in the order they are applied, with ``config``'s
    probabilities (a :class:`~.config.PlannerConfig`); the safety operator refines the
    clearance ``measure`` (None: the paper's)."""
    return (SafetyOperator(config.p_safety, grid, config.safety_bottleneck_only, measure),
            ShortestOperator(config.p_shortest),
            MutationOperator(config.p_mutation),
            SmoothnessOperator(config.p_smoothness),
            ShortnessOperator(config.p_shortness),
            PositionUpdateOperator(config.p_position_update, config.velocity_fraction,
                                   config.max_shrink_steps))
