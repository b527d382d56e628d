"""Pareto utilities: non-dominated filtering (moocore) and the paper's best compromise (§5)."""
from __future__ import annotations

import moocore
import numpy as np


def nondominated_mask(objectives: np.ndarray) -> np.ndarray:
    """Rows of objectives (M, 3) (all minimised) that no other row dominates, (M,) bool.

    Duplicated objective vectors keep only their first occurrence.
    """
    if len(objectives) == 0:
        return np.zeros(0, bool)
    return np.asarray(moocore.is_nondominated(objectives, keep_weakly=False), dtype=bool)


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
    # Float comparisons are the cost here (~15 µs per 100 × 300), boolean ops ~1 µs.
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
    objectives = np.asarray(objectives, dtype=float)
    lo = objectives.min(axis=0)
    span = objectives.max(axis=0) - lo
    scaled = np.divide(objectives - lo, span, out=np.zeros_like(objectives), where=span > 0)
    return int(np.argmin(np.linalg.norm(scaled, axis=1)))
