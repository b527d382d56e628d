"""Pareto utilities: non-dominated filtering and the paper's best compromise (§5), on NumPy.

The non-dominated filter works on bitsets: for each objective, sorting once gives, for every
point, the set of points no worse than it in that objective as a prefix of the sorted order,
i.e. one row of a cumulative-OR table of 64-bit words. Intersecting the rows of the three
objectives gives the points that weakly dominate it, in O(M · M/64) word operations after
the sorts instead of O(M²) comparisons (moocore's C filter, which only the benchmarks use,
is faster still).
"""
from __future__ import annotations

import numpy as np

#: Relative tolerance below which the repository counts objective differences as ties
#: (relative to each objective's largest magnitude over the set): a path whose only
#: advantage is at rounding level (4e-16 smoother, 0.3 longer) is not kept beside the other.
TIE_TOLERANCE = 1e-9

_ONE = np.uint64(1)
_ALL = np.uint64(2**64 - 1)


def nondominated_mask(objectives: np.ndarray, rtol: float = 0.0) -> np.ndarray:
    """Rows of objectives (M, k) (all minimised) that no other row dominates, (M,) bool.

    Differences up to ``rtol`` times the largest magnitude of an objective over the set count
    as ties (0: exact comparisons). A row is beaten when another row is no worse in every
    objective (within the tolerance) and either better beyond the tolerance in one of them,
    or tied in all and earlier in the array: of tied rows (duplicates when ``rtol`` is 0) only
    the first is kept. The rows nobody beats are returned, unless that leaves a beaten row
    that no returned row beats: within a tolerance the relation is neither transitive nor
    acyclic (found by the fuzzer: three nearly equal rows each beating the next emptied the
    set). Then the rows are decided by :func:`_kernel`, so the result is never empty for
    M > 0 and always exactly non-dominated.
    """
    if len(objectives) == 0:
        return np.zeros(0, bool)
    cols = np.array(objectives, dtype=float).reshape(len(objectives), -1).T.copy()   # (k, M)
    k, m = cols.shape
    words = (m + 63) >> 6
    # prefix[c, r]: bitset of the r rows smallest in objective c (r = 0 .. M).
    order = np.argsort(cols, axis=1, kind="stable")
    onehot = np.zeros((k, m + 1, words), np.uint64)
    onehot[np.arange(k)[:, None], np.arange(1, m + 1)[None, :], order >> 6] = \
        np.left_shift(_ONE, (order & 63).astype(np.uint64))
    prefix = np.bitwise_or.accumulate(onehot, axis=1).reshape(k * (m + 1), words)
    ranked = np.take_along_axis(cols, order, axis=1)
    # Rows before each row in the array: the tie-break.
    row = np.arange(m)
    earlier = np.where(np.arange(words)[None, :] < (row >> 6)[:, None], _ALL, np.uint64(0))
    earlier[row, row >> 6] = np.left_shift(_ONE, (row & 63).astype(np.uint64)) - _ONE

    def beaten_by(tol: np.ndarray) -> np.ndarray:
        """(M, W) bitsets: bit j of row i set when row j beats row i within ``tol`` (k,)."""
        # Row numbers into ``prefix``: the rows no worse than each row's value (+ tol) in
        # objective c, and those better beyond the tolerance.
        no_worse = np.empty((k, m), np.int64)
        better = np.empty((k, m), np.int64)
        for c in range(k):
            no_worse[c] = ranked[c].searchsorted(cols[c] + tol[c], side="right") + c * (m + 1)
            better[c] = ranked[c].searchsorted(cols[c] - tol[c], side="left") + c * (m + 1)
        weakly = np.bitwise_and.reduce(prefix.take(no_worse, axis=0), axis=0)
        strictly = np.bitwise_or.reduce(prefix.take(better, axis=0), axis=0)
        return weakly & (strictly | earlier)

    beaten = beaten_by(rtol * np.abs(cols).max(axis=1) if rtol else np.zeros(k))
    unbeaten = ~beaten.any(axis=1)
    # Exactly the relation is a strict partial order: every beaten row is beaten by an
    # unbeaten one. Within a tolerance that can fail.
    if not rtol or (unbeaten | (beaten & _bits(unbeaten, words)).any(axis=1)).all():
        return unbeaten
    return _kernel(beaten, beaten_by(np.zeros(k)), words)


def _bits(mask: np.ndarray, words: int) -> np.ndarray:
    """A bool mask (M,) as the bitset of its rows, (W,) uint64 (row j: bit j % 64 of word j // 64)."""
    padded = np.zeros(words * 64, bool)
    padded[:len(mask)] = mask
    return np.packbits(padded, bitorder="little").view("<u8").astype(np.uint64)


def _kernel(beaten: np.ndarray, dominated: np.ndarray, words: int) -> np.ndarray:
    """The rows no kept row beats, where ``beaten`` (M, W) (bitsets as in
    :func:`nondominated_mask`) may be cyclic; ``dominated`` (M, W) is the exact relation.
    Rows none of whose remaining beaters is left are kept first (in the first round the
    unbeaten ones); when only rows in cycles are undecided, the earliest of them that no
    undecided row exactly dominates. Each kept row removes the rows it beats or exactly
    dominates, so the result is exactly non-dominated. (M,) bool."""
    m = len(beaten)
    kept = np.zeros(m, bool)
    alive = np.ones(m, bool)                      # neither beaten nor dominated by a kept row
    while True:
        undecided = alive & ~kept
        if not undecided.any():
            return kept
        free = undecided & ~(beaten & _bits(alive, words)).any(axis=1)
        if not free.any():
            maximal = undecided & ~(dominated & _bits(undecided, words)).any(axis=1)
            free = np.zeros(m, bool)
            free[np.flatnonzero(maximal)[0]] = True
        kept |= free
        chosen = _bits(free, words)
        alive &= kept | ~((beaten | dominated) & chosen).any(axis=1)


def dominated_by(points: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Whether some row of ``reference`` (M, k) dominates each row of ``points`` (N, k)
    (all objectives minimised: <= in all, < in at least one), (N,) bool."""
    if len(points) == 0 or len(reference) == 0:
        return np.zeros(len(points), bool)
    # (N, M) comparisons per objective: much cheaper than reducing an (N, M, k) array; on
    # contiguous columns, twice as fast as on the strided columns of (N, k) and (M, k).
    p = np.ascontiguousarray(points.T)[:, :, None]
    r = np.ascontiguousarray(reference.T)[:, None, :]
    no_worse = r[0] <= p[0]
    for k in range(1, points.shape[1]):
        no_worse &= r[k] <= p[k]
    dominated = no_worse.any(axis=1)
    # A reference row no worse than p dominates it unless it equals p, which needs p's first
    # objective among the reference's: only such rows (exact ties, rare) take the strict test.
    # Float comparisons are the cost here; the boolean ops after them are cheap.
    firsts = np.sort(reference[:, 0])
    at = np.minimum(np.searchsorted(firsts, points[:, 0]), len(firsts) - 1)
    tied = np.flatnonzero(dominated & (firsts[at] == points[:, 0]))
    if len(tied):
        better = r[0] < p[0][tied]
        for k in range(1, points.shape[1]):
            better |= r[k] < p[k][tied]
        dominated[tied] = (no_worse[tied] & better).any(axis=1)
    return dominated


def best_compromise(objectives: np.ndarray) -> int:
    """Paper §5: index of the point nearest (Euclidean) to the ideal point after normalising
    each objective to [0, 1] over the set (an objective constant over the set counts 0).

    objectives (M, 3) -> index in [0, M).
    """
    return int(np.argmin(np.linalg.norm(normalised(np.asarray(objectives, dtype=float)), axis=1)))


def normalised(objectives: np.ndarray) -> np.ndarray:
    """Each objective mapped to [0, 1] over the set (a constant objective maps to 0), (M, 3)."""
    lo = objectives.min(axis=0)
    span = objectives.max(axis=0) - lo
    return np.divide(objectives - lo, span, out=np.zeros_like(objectives), where=span > 0)
