"""Routes: which way round the obstacles a path goes (its homotopy class, told by its
H-signature; Bhattacharya, Likhachev & Kumar 2012).

All paths of a plan join the same start and goal. Put a reference point inside each obstacle
the free space surrounds (each hole of the free space's region that holds start and goal);
the angle a path winds around a reference point, minus the angle the straight line start →
goal winds around it, is a whole number of turns k: the winding number of the closed loop
path + straight line back, counted exactly by signed crossings of a ray from the point
(Sunday's winding-number test; no angles, no rounding). The vector of these k, one per
obstacle, is the path's signature: two paths with different signatures are not homotopic (one cannot
be deformed into the other without crossing an obstacle), and paths with equal signatures
are homologous, which for planning purposes is the same route: they pass every obstacle on
the same side. (Homology is coarser than homotopy only for paths that wind around several
obstacles in a commutator pattern, which shortest-ish paths never do.) Obstacles that touch
the border are not holes: no path goes round them.

Route ids number the distinct signatures of a set in the order of its rows, so in a result
sorted by length route 0 is the shortest path's route.
"""
from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon

from .world import World


class RouteSignature:
    """H-signatures of paths from ``start`` to ``goal`` in ``world`` (module docstring).

    Attributes:
        points: (H, 2) a reference point strictly inside each obstacle the paths can go
            round, map units.
    """

    def __init__(self, world: World, start: np.ndarray, goal: np.ndarray):
        self.start = np.asarray(start, float)
        self.goal = np.asarray(goal, float)
        regions = set(world.region_of(np.array([self.start, self.goal])).tolist())
        holes = [Polygon(ring) for component, region in zip(world.components, world.regions)
                 if region in regions for ring in component.interiors]
        self.points = (shapely.get_coordinates(shapely.point_on_surface(holes))
                       if holes else np.empty((0, 2)))

    def of_batch(self, points: np.ndarray) -> np.ndarray:
        """Signatures of a padded batch of paths (B, K, 2) (padding repeats the goal, adding
        zero-length segments that cross nothing): (B, H) int32."""
        if len(self.points) == 0 or len(points) == 0:
            return np.zeros((len(points), len(self.points)), np.int32)
        back = np.broadcast_to(self.start, (len(points), 1, 2))          # goal -> start
        loop = np.concatenate([points, back], axis=1)
        return _winding_numbers(loop[:, :-1], loop[:, 1:], self.points)

    def of_paths(self, paths: list[np.ndarray]) -> np.ndarray:
        """Signatures of (N_b, 2) paths: (B, H) int32."""
        width = max((len(p) for p in paths), default=2)
        padded = np.array([np.vstack([p, np.repeat(p[-1:], width - len(p), axis=0)])
                           for p in paths]).reshape(len(paths), width, 2)
        return self.of_batch(padded)


def route_ids(signatures: np.ndarray) -> np.ndarray:
    """Number the distinct rows of ``signatures`` (M, H) in order of first appearance, (M,)."""
    if len(signatures) == 0 or signatures.shape[1] == 0:
        return np.zeros(len(signatures), np.int64)
    # Each row as one opaque value: a 1-D unique instead of np.unique's lexsort of rows.
    rows = np.ascontiguousarray(signatures)
    rows = rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    rank = np.empty(len(first), np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[inverse.reshape(-1)]


def _winding_numbers(a: np.ndarray, b: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Winding number of each closed loop of edges a[i, k] → b[i, k] ((B, E, 2) each) around
    each centre (H, 2), by signed crossings of the ray from the centre towards +x: an edge
    going up past the centre's height with the centre on its left counts +1, one going down
    with the centre on its right −1 (half-open in y, so a vertex at that height counts once).
    Only the centres within each edge's y-range are looked at (sorted by y, one
    ``searchsorted`` per edge end). (B, H) int32."""
    B, E = a.shape[:2]
    H = len(centres)
    order = np.argsort(centres[:, 1], kind="stable")
    ys = centres[order, 1]
    ax, ay, bx, by = (v.reshape(-1) for v in (a[..., 0], a[..., 1], b[..., 0], b[..., 1]))
    first = np.searchsorted(ys, np.minimum(ay, by), side="left")
    count = np.searchsorted(ys, np.maximum(ay, by), side="left") - first
    edge = np.repeat(np.arange(B * E), count)
    start = np.cumsum(count) - count
    hole = order[first[edge] + np.arange(len(edge)) - start[edge]]
    cx, cy = centres[hole, 0], centres[hole, 1]
    side = (bx[edge] - ax[edge]) * (cy - ay[edge]) - (cx - ax[edge]) * (by[edge] - ay[edge])
    upward = by[edge] > ay[edge]
    sign = np.where(upward & (side > 0), 1, np.where(~upward & (side < 0), -1, 0))
    out = np.bincount((edge // E) * H + hole, weights=sign, minlength=B * H)
    return np.rint(out).astype(np.int32).reshape(B, H)
