"""Choosing from a Pareto set: a preference grammar, route alternatives and a representative
subset (beyond the paper, whose only pick is the best compromise of §5).

Preferences (:func:`parse_preference`), the same everywhere (library, CLI ``--select``,
the node's ``selection`` parameter and request fields):

* ``knee`` (default): the best compromise of paper §5, the path nearest the ideal point
  after normalising each objective to [0, 1] over the set;
* ``shortest``, ``safest``, ``smoothest``: the extreme of one objective (ties: the others,
  in the order length, safety, smoothness);
* ``weights:a,b,c``: the smallest a·length + b·safety + c·smoothness with each objective
  normalised to [0, 1] over the set (weights finite, >= 0, not all 0);
* ``min-clearance:X``: the shortest path whose clearance (−safety) is at least X (map units,
  metres in ROS); the safest path if none is;
* ``max-length:X``: the safest path no longer than X; the shortest path if none is.

All objective arrays are (M, 3) float64 rows (length, safety, smoothness), minimised.
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError
from .pareto import best_compromise, nondominated_mask, normalised

#: The grammar, for messages and docs.
PREFERENCE_FORMS = ("knee", "shortest", "safest", "smoothest", "weights:a,b,c",
                    "min-clearance:X", "max-length:X")

_EXTREMES = {"shortest": 0, "safest": 1, "smoothest": 2}


@dataclass(frozen=True)
class Preference:
    """A parsed preference (see the module docstring). ``text`` is how it was written."""

    kind: str
    text: str
    weights: tuple[float, float, float] | None = None
    value: float | None = None

    def select(self, objectives: np.ndarray) -> int:
        """Index of the preferred row of ``objectives`` (M >= 1, 3)."""
        objectives = np.asarray(objectives, dtype=float).reshape(-1, 3)
        if len(objectives) == 0:
            raise ValueError("cannot select from an empty set")
        if self.kind == "knee":
            return best_compromise(objectives)
        if self.kind in _EXTREMES:
            return _extreme(objectives, _EXTREMES[self.kind])
        if self.kind == "weights":
            scores = normalised(objectives) @ np.asarray(self.weights)
            return int(np.lexsort((objectives[:, 2], objectives[:, 1], objectives[:, 0],
                                   scores))[0])
        if self.kind == "min-clearance":
            ok = np.flatnonzero(-objectives[:, 1] >= self.value)
            if len(ok) == 0:
                return _extreme(objectives, 1)
            return int(ok[_extreme(objectives[ok], 0)])
        ok = np.flatnonzero(objectives[:, 0] <= self.value)          # max-length
        if len(ok) == 0:
            return _extreme(objectives, 0)
        return int(ok[_extreme(objectives[ok], 1)])


def parse_preference(text: str, field: str = "preference") -> Preference:
    """Parse a preference string (module docstring); an empty string means ``knee``.

    Raises:
        ConfigError: naming ``field`` and the text, with the grammar.
    """
    if not isinstance(text, str):
        raise ConfigError(field, text, "must be a string: " + " | ".join(PREFERENCE_FORMS))
    spec = text.strip()
    if spec == "":
        return Preference("knee", text)
    head, sep, rest = spec.partition(":")
    head = head.strip().lower()
    if not sep and head in ("knee", *_EXTREMES):
        return Preference(head, text)
    if sep and head == "weights":
        parts = rest.split(",")
        try:
            weights = tuple(float(p) for p in parts)
        except ValueError:
            raise ConfigError(field, text, "weights must be three numbers a,b,c, e.g. "
                                           "weights:1,2,0") from None
        if len(weights) != 3 or not all(math.isfinite(w) and w >= 0 for w in weights) \
                or not any(weights):
            raise ConfigError(field, text, "weights must be three finite numbers >= 0, "
                                           "not all 0, e.g. weights:1,2,0")
        return Preference("weights", text, weights=weights)
    if sep and head in ("min-clearance", "max-length"):
        try:
            value = float(rest)
        except ValueError:
            raise ConfigError(field, text, f"{head} needs a number, e.g. {head}:0.5") from None
        if not math.isfinite(value) or value < 0 or (head == "max-length" and value == 0):
            raise ConfigError(field, text, f"{head} must be a finite number "
                                           f"{'> 0' if head == 'max-length' else '>= 0'}")
        return Preference(head, text, value=value)
    raise ConfigError(field, text, "unknown preference; use one of " + " | ".join(PREFERENCE_FORMS))


def _extreme(objectives: np.ndarray, k: int) -> int:
    """Index of the row best in objective k, ties broken by the others in order."""
    others = [j for j in range(3) if j != k]
    return int(np.lexsort((objectives[:, others[1]], objectives[:, others[0]],
                           objectives[:, k]))[0])


def extremes(objectives: np.ndarray) -> list[int]:
    """The rows best in length, safety and smoothness (in that order; may repeat)."""
    return [_extreme(objectives, k) for k in range(3)]


def route_alternatives(objectives: np.ndarray, routes: np.ndarray, limit: int) -> list[int]:
    """The best compromise of each route (normalised over the whole set, so that routes are
    comparable), best first, at most ``limit``: the alternatives worth offering. routes (M,)
    int."""
    if len(objectives) == 0 or limit <= 0:
        return []
    distance = np.linalg.norm(normalised(np.asarray(objectives, float)), axis=1)
    best = {}
    for index in np.lexsort((np.arange(len(distance)), distance)).tolist():
        best.setdefault(int(routes[index]), index)
    return sorted(best.values(), key=lambda i: (distance[i], i))[:limit]


def representative(objectives: np.ndarray, count: int, first: list[int] = ()) -> list[int]:
    """Up to ``count`` rows that represent the set: ``first`` (e.g. the selected path, the
    extremes, the route alternatives; duplicates dropped), then greedily the row that adds
    most hypervolume to those chosen (objectives normalised over the set, reference point
    1.1 in each, so every row adds some; ties: the lower index). Returns indices in
    ascending order.

    The greedy search is lazy: a row's gain only shrinks as rows are chosen (hypervolume is
    submodular), so a gain computed earlier bounds it from above; only the rows on top of
    the heap of bounds are recomputed, a few at a time, and a row is chosen once its gain,
    fresh for the rows chosen so far, is on top. This picks the same rows as recomputing
    every gain at each step, with a small fraction of the recomputations."""
    objectives = np.asarray(objectives, dtype=float).reshape(-1, 3)
    chosen: list[int] = []
    for index in first:
        if index not in chosen and len(chosen) < count:
            chosen.append(int(index))
    left = [i for i in range(len(objectives)) if i not in chosen]
    if len(chosen) >= count or not left:
        return sorted(chosen)
    z, ref = normalised(objectives), np.full(3, 1.1)
    # Heap entries: (-gain, row, number of chosen rows the gain was computed for).
    heap = [(-gain, index, len(chosen))
            for gain, index in zip(_contributions(z[left], z[chosen], ref).tolist(), left)]
    heapq.heapify(heap)
    while len(chosen) < count and heap:
        if heap[0][2] == len(chosen):
            chosen.append(heapq.heappop(heap)[1])
            continue
        batch = []
        while heap and heap[0][2] != len(chosen) and len(batch) < _LAZY_BATCH:
            batch.append(heapq.heappop(heap)[1])
        for gain, index in zip(_contributions(z[batch], z[chosen], ref).tolist(), batch):
            heapq.heappush(heap, (-gain, index, len(chosen)))
    return sorted(chosen)


#: Rows recomputed together in the lazy greedy search: more wastes work on rows that stay
#: below the top, fewer pays NumPy's per-call overhead more often.
_LAZY_BATCH = 4

#: Above this many chosen rows, a candidate's intersections are reduced to their
#: non-dominated ones before their hypervolume (which costs ~S² per candidate).
_REDUCE_ABOVE = 48


def _contributions(candidates: np.ndarray, chosen: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Hypervolume each candidate (C, 3) adds to the set ``chosen`` (S, 3) (reference point
    ``ref``): its own box minus the hypervolume of its box's intersections with the chosen
    boxes (the points max(candidate, chosen)), vectorised over candidates. (C,)"""
    own = np.prod(ref - candidates, axis=1)
    if len(chosen) == 0:
        return own
    overlap = np.maximum(candidates[:, None, :], chosen[None, :, :])      # (C, S, 3)
    if len(chosen) > _REDUCE_ABOVE:
        # Dominated intersections add no volume, and typically only a candidate's few
        # neighbours remain; pad with ``ref`` (a point there adds none either).
        kept = [points[nondominated_mask(points)] for points in overlap]
        width = max(len(points) for points in kept)
        overlap = np.full((len(kept), width, 3), ref)
        for row, points in enumerate(kept):
            overlap[row, :len(points)] = points
    return own - _hypervolumes(overlap, ref)


def _hypervolumes(points: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Hypervolume of each of C small 3-D point sets (C, S, 3) against ``ref``, by slicing
    along the third objective: between consecutive z values the dominated area is the 2-D
    hypervolume of the points at or below the slice (by x, the running minimum of y), for all
    S slices at once: (C, S, S) temporaries, so callers keep C · S² moderate."""
    c, s, _ = points.shape
    by_z = np.take_along_axis(points, np.argsort(points[:, :, 2], axis=1,
                                                 kind="stable")[:, :, None], axis=1)
    by_x = np.argsort(by_z[:, :, 0], axis=1, kind="stable")      # (C, S): z-ranks in x order
    xs = np.take_along_axis(by_z[:, :, 0], by_x, axis=1)
    widths = np.diff(np.concatenate([xs, np.full((c, 1), ref[0])], axis=1), axis=1)
    ys = np.take_along_axis(by_z[:, :, 1], by_x, axis=1)
    # Slice k holds the points of z-rank <= k; the others count as ref (no area).
    present = by_x[:, None, :] <= np.arange(s)[None, :, None]               # (C, S, S)
    lowest = np.minimum.accumulate(np.where(present, ys[:, None, :], ref[1]), axis=2)
    areas = (widths[:, None, :] * (ref[1] - lowest)).sum(axis=2)           # (C, S)
    heights = np.diff(np.concatenate([by_z[:, :, 2], np.full((c, 1), ref[2])], axis=1), axis=1)
    return (areas * heights).sum(axis=1)


def keep_representative(objectives: np.ndarray, routes: np.ndarray, count: int,
                        selected: int) -> list[int]:
    """The ``count`` rows a client asking for at most ``count`` paths gets (all when there
    are no more than that): the selected row, each objective's extreme, each route's best
    compromise, then the rows adding most hypervolume (:func:`representative`). Ascending."""
    objectives = np.asarray(objectives, dtype=float).reshape(-1, 3)
    if count <= 0 or count >= len(objectives):
        return list(range(len(objectives)))
    first = [selected, *extremes(objectives),
             *route_alternatives(objectives, np.asarray(routes), len(objectives))]
    return representative(objectives, count, first)
