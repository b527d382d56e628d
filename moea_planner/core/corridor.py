"""Corridor safety (beyond the paper): clearance measured away from the endpoints.

Paper eq. (3) takes the minimum clearance over the whole path, start and goal included. Robots
start and stop near walls and shelves, so on real maps that minimum is usually the start's or
the goal's own clearance, which every path shares: safety ties and the set collapses to one
corridor. The *corridor* measure takes the minimum clearance over the path's points farther
than the zone radius z from both start and goal; inside the two zones a path only needs to be
collision-free. The zone radius is ``endpoint_zone`` but at most a quarter of the start–goal
distance, so that the zones are disjoint and every path has points outside both.

A segment a → b is then of one of three kinds: *whole* (no point within z of an endpoint:
its corridor clearance is its clearance), *inside* (every point within a zone: it does not
count) or *partial*: its corridor clearance is the clearance of the (at most three) pieces of
it outside the zones, whose ends are where it crosses the zone circles.
"""
from __future__ import annotations

import numpy as np
import shapely

WHOLE, PARTIAL, INSIDE = 0, 1, 2


class CorridorMeasure:
    """The corridor measure of one plan (module docstring).

    Args:
        start, goal: (2,) the plan's endpoints, map units.
        endpoint_zone: the zone radius asked for, map units (>= 0).

    Attributes:
        zone: the radius used: min(endpoint_zone, |goal − start| / 4).
    """

    def __init__(self, start, goal, endpoint_zone: float):
        self.start = np.asarray(start, float)
        self.goal = np.asarray(goal, float)
        self.zone = float(min(endpoint_zone, 0.25 * np.hypot(*(self.goal - self.start))))

    def _inside_interval(self, a: np.ndarray, d: np.ndarray, centre: np.ndarray):
        """Parameter interval [lo, hi] ⊂ [0, 1] of each segment a + t·d within the zone
        around ``centre`` (lo > hi when none). (N,), (N,)."""
        f = a - centre
        A = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
        B = d[:, 0] * f[:, 0] + d[:, 1] * f[:, 1]
        C = f[:, 0] * f[:, 0] + f[:, 1] * f[:, 1] - self.zone * self.zone
        disc = B * B - A * C
        root = np.sqrt(np.maximum(disc, 0.0))
        safe_a = np.where(A > 0, A, 1.0)
        lo = np.where(A > 0, (-B - root) / safe_a, np.where(C <= 0, 0.0, 1.0))
        hi = np.where(A > 0, (-B + root) / safe_a, np.where(C <= 0, 1.0, 0.0))
        empty = (disc < 0) & (A > 0)
        lo, hi = np.maximum(lo, 0.0), np.minimum(hi, 1.0)
        return np.where(empty, 1.0, lo), np.where(empty, 0.0, hi)

    def _zone_cuts(self, a: np.ndarray, d: np.ndarray):
        """Where each segment a + t·d (t in [0, 1]) is inside the zones: (touched (N,) bool:
        it has points inside one; first_lo, first_hi, second_lo, second_hi (N,) each: its two
        inside intervals in parameter order, an empty one as [1, 1], which sorts last and
        cuts nothing)."""
        s_lo, s_hi = self._inside_interval(a, d, self.start)
        g_lo, g_hi = self._inside_interval(a, d, self.goal)
        s_empty, g_empty = s_hi <= s_lo, g_hi <= g_lo
        touched = ~s_empty | ~g_empty
        s_lo, s_hi = np.where(s_empty, 1.0, s_lo), np.where(s_empty, 1.0, s_hi)
        g_lo, g_hi = np.where(g_empty, 1.0, g_lo), np.where(g_empty, 1.0, g_hi)
        # The zones are disjoint, so are the two intervals.
        s_first = s_lo <= g_lo
        return (touched, np.where(s_first, s_lo, g_lo), np.where(s_first, s_hi, g_hi),
                np.where(s_first, g_lo, s_lo), np.where(s_first, g_hi, s_hi))

    def kinds(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """WHOLE, PARTIAL or INSIDE for each segment a[i] → b[i] ((N, 2) each): (N,) int8."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        touched, first_lo, first_hi, second_lo, second_hi = self._zone_cuts(a, b - a)
        # A touched segment is partial when one of the three gaps around its inside
        # intervals, (0, first_lo), (first_hi, second_lo), (second_hi, 1), is not empty.
        gap = (first_lo > 0) | (second_lo > first_hi) | (second_hi < 1)
        kinds = np.full(len(a), WHOLE, np.int8)
        kinds[touched & gap] = PARTIAL
        kinds[touched & ~gap] = INSIDE
        return kinds

    def _pieces(self, a: np.ndarray, b: np.ndarray):
        """Pieces outside the zones of the segments that have some inside: (owner (P,) index
        of the segment, piece starts (P, 2), piece ends (P, 2), partial (N,) bool, inside
        (N,) bool)."""
        d = b - a
        touched, first_lo, first_hi, second_lo, second_hi = self._zone_cuts(a, d)
        cuts = np.column_stack([np.zeros(len(a)), first_lo, first_hi, second_lo, second_hi,
                                np.ones(len(a))])                            # (N, 6)
        t0, t1 = cuts[:, 0::2], cuts[:, 1::2]                                # (N, 3) gaps
        real = (t1 > t0) & touched[:, None]
        owner, which = np.nonzero(real)
        starts = a[owner] + t0[owner, which][:, None] * d[owner]
        ends = a[owner] + t1[owner, which][:, None] * d[owner]
        inside = touched & ~real.any(axis=1)
        partial = touched & ~inside
        return owner, starts, ends, np.flatnonzero(partial), np.flatnonzero(inside)

    def clearance(self, world, a: np.ndarray, b: np.ndarray, plain: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """Corridor clearance of each segment a[i] → b[i] and the point of it that sets it
        (its critical point), exact: ((N,) float64, +inf for inside segments; (N, 2), NaN
        for inside segments). Whole segments take the world's own query.

        ``plain`` (N,) bool, optional: segments to measure whole whatever their kind (their
        clearance and critical point over all of the segment), so that a caller who needs
        those of some segments and the corridor values of others makes one query for both
        (:func:`~.batch.measure_segments`)."""
        a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
        cut = None if plain is None else np.flatnonzero(~plain)
        owner, starts, ends, partial, inside = (self._pieces(a, b) if cut is None
                                                else self._pieces(a[cut], b[cut]))
        if cut is not None:
            owner, partial, inside = cut[owner], cut[partial], cut[inside]
        clear = np.full(len(a), np.inf)
        critical = np.full((len(a), 2), np.nan)
        whole = np.ones(len(a), bool)
        whole[partial] = whole[inside] = False
        n = int(np.count_nonzero(whole))
        if n + len(owner) == 0:
            return clear, critical
        # One query for the whole segments and the pieces: a GEOS call costs more than a few
        # segments in it.
        points, values = world.critical_points(np.concatenate([a[whole], starts]),
                                               np.concatenate([b[whole], ends]))
        critical[whole], clear[whole] = points[:n], values[:n]
        if len(owner):
            points, values = points[n:], values[n:]
            order = np.lexsort((values, owner))                     # per owner, least first
            first = np.r_[True, owner[order][1:] != owner[order][:-1]]
            best = order[first]
            clear[owner[best]] = values[best]
            critical[owner[best]] = points[best]
        return clear, critical

    def path_clearance(self, world, points: np.ndarray) -> float:
        """Corridor clearance of one path (N >= 2, 2), map units."""
        points = np.asarray(points, float)
        return float(self.clearance(world, points[:-1], points[1:])[0].min())

