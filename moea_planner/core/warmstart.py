"""Warm start (beyond the paper): the paths of an earlier plan, mended for a changed map.

When the map changes under a standing goal (a new occupancy grid, an obstacle marker moved)
the last Pareto set is a better start than random paths, except where it now collides.
:func:`repair_paths` re-anchors each path to the new start and goal, drops rotation points
that now lie inside an obstacle, and sends each segment that now crosses an obstacle round
it: along the shorter side of the convex hull of that obstacle (the hole of the free space
the segment enters, grown by the path's previous clearance where there is room) and the
detour's two ends, which is the shortest way round a convex obstacle and a good guess round
any other. The detour starts and ends :data:`DETOUR_REACH` rotation points before and after
the colliding segment where that stays free (the path leaves its old line early, as a new
plan's paths do), else at the segment's own ends, and its corners are cut
(:func:`cut_corners`, :data:`SMOOTHING_ROUNDS` rounds) where that stays free: a hull's corners
turn by tens of degrees, and those turns would make every repaired path far rougher than the
plan it came from. A path that still collides (the detour meets another obstacle, or the
obstacle touches the border, so there is no way round it) is dropped.

Measured on nav2's depot with a 1 m box across the best route (``benchmarks/bench_replan.py``):
hugging detours at the segment's ends left the warm replan's hypervolume below the cold
replan's for all 100 generations on 7 of 10 seeds; with the early, smoothed detours it reaches
the cold replan's final hypervolume within three generations on every seed.
"""
from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from .objectives import path_length
from .termination import Checkpoint, no_checkpoint, polled_blocks
from .world import World

#: Growths tried for a detour, as fractions of the path's previous clearance: its own
#: clearance first, then hugging the obstacle.
_GROWTHS = (1.0, 0.0)

#: Rotation points a detour may skip on each side of the colliding segment, tried in order.
DETOUR_REACH = (3, 0)

#: Corner-cutting rounds applied to each detour (each doubles its corners and halves
#: their turning angles).
SMOOTHING_ROUNDS = 4

#: Most colliding paths repaired (evenly spaced over the earlier set, which comes sorted by
#: length); the paths still free are all kept. A detour costs ~3 ms on depot, and repairing
#: all 300 of a full set took longer than the generations it saved.
MAX_REPAIRED = 128

#: Detours per path at most (a path crossing more new obstacles than this is dropped).
_MAX_DETOURS = 16

#: Segments per freedom query and repairs between two polls of the budget: each about 20 ms
#: on depot (a repair takes ~3 ms), within a budget's allowed overshoot.
_SEGMENTS_PER_QUERY = 2048
_REPAIRS_PER_POLL = 8


def repair_paths(world: World, start: np.ndarray, goal: np.ndarray, paths, clearances=None, *,
                 checkpoint: Checkpoint = no_checkpoint) -> list[np.ndarray]:
    """The feasible repaired versions of ``paths`` ((N_k, 2) arrays) in ``world``, in order:
    every path still free once re-anchored, and of those that now collide at most
    :data:`MAX_REPAIRED`, evenly spaced, each repaired or dropped.

    Args:
        clearances: (K,) the paths' previous clearances (map units; grow the detours by
            them), or None for detours that hug the obstacles.
    """
    if len(paths) == 0:
        return []
    holes = _holes(world)
    anchored = []
    for k, path in enumerate(paths):
        if k % 32 == 0:
            checkpoint()
        path = _anchored(world, np.asarray(path, float).reshape(-1, 2), start, goal)
        if path is not None:
            anchored.append((k, path))
    if not anchored:
        return []
    # The segments of all paths in a few queries (a GEOS call per segment cost ~80 µs each),
    # in chunks so that the budget is polled every few tens of milliseconds.
    a = np.concatenate([path[:-1] for _, path in anchored])
    b = np.concatenate([path[1:] for _, path in anchored])
    free = np.empty(len(a), bool)
    for part in polled_blocks(len(a), _SEGMENTS_PER_QUERY, checkpoint):
        free[part] = world.segments_free(a[part], b[part])
    ends = np.cumsum([len(path) - 1 for _, path in anchored])
    masks = np.split(free, ends[:-1])
    colliding = [i for i, mask in enumerate(masks) if not mask.all()]
    if len(colliding) > MAX_REPAIRED:
        colliding = [colliding[k] for k in
                     np.linspace(0, len(colliding) - 1, MAX_REPAIRED).round().astype(int)]
    repaired = {}
    for n, i in enumerate(colliding):
        if n % _REPAIRS_PER_POLL == 0:
            checkpoint()
        k, path = anchored[i]
        clearance = 0.0 if clearances is None else max(float(clearances[k]), 0.0)
        repaired[i] = _detoured(world, path, masks[i], holes, clearance)   # free where not None
    out = []
    for i, (_, path) in enumerate(anchored):
        if not masks[i].all():
            path = repaired.get(i)          # None: not among those repaired, or no way round
        if path is not None:
            out.append(path)
    return out


def _anchored(world: World, path: np.ndarray, start, goal) -> np.ndarray | None:
    """The path with the new endpoints and without rotation points inside obstacles or
    repeated consecutively; None if nothing is left."""
    middle = path[1:-1]
    if len(middle):
        middle = middle[world.is_free(middle)]
    out = _distinct(np.vstack([start, middle, goal]))
    return out if len(out) >= 2 else None


def _distinct(points: np.ndarray) -> np.ndarray:
    """points (N, 2) without consecutive repeats (each run kept once)."""
    return points[np.r_[True, (np.diff(points, axis=0) != 0).any(axis=1)]]


def _holes(world: World):
    """The obstacles a path can go round (the free space's holes) and an index of them."""
    polys = [Polygon(ring) for component in world.components for ring in component.interiors]
    return polys, shapely.STRtree(polys) if polys else None


def _detoured(world: World, path: np.ndarray, segment_free: np.ndarray, holes,
              clearance: float) -> np.ndarray | None:
    """The path (N, 2) with every colliding segment (``segment_free`` (N - 1,) False) sent
    round the hole it enters; None if one has no free way round."""
    polys, tree = holes
    if tree is None:
        return None
    for _ in range(_MAX_DETOURS):
        blocked = np.flatnonzero(~segment_free)
        if len(blocked) == 0:
            return path
        i = int(blocked[0])
        hit = tree.query(LineString(path[i:i + 2]), predicate="intersects")
        if len(hit) == 0:
            return None                      # the segment leaves the border: no way round
        found = _free_detour(world, path, i, shapely.union_all([polys[k] for k in hit]),
                             clearance)
        if found is None:
            return None
        first, last, detour = found
        path = np.vstack([path[:first], detour, path[last + 1:]])
        segment_free = np.r_[segment_free[:first], np.ones(len(detour) - 1, bool),
                             segment_free[last:]]
    return None


def _free_detour(world: World, path: np.ndarray, i: int, obstacle, clearance: float):
    """A free replacement for path[first:last + 1] round ``obstacle``, which segment i
    crosses: (first, last, points (M, 2) from path[first] to path[last]), or None. Smoothed
    where that stays free, the corners where the detour leaves and rejoins the path included."""
    # The grown obstacles do not depend on the reach: built once.
    grown = [obstacle.buffer(growth * clearance, quad_segs=2) if growth * clearance > 0
             else obstacle for growth in _GROWTHS]
    for reach in DETOUR_REACH:
        first, last = max(i - reach, 0), min(i + 1 + reach, len(path) - 1)
        if (path[first] == path[last]).all():       # a loop through the colliding segment
            return first, last, path[first:first + 1]
        for around in grown:
            chain = _round(around, path[first], path[last])
            if chain is None:
                continue
            detour = np.vstack([path[first], *chain, path[last]])
            outer_first, outer_last = max(first - 1, 0), min(last + 1, len(path) - 1)
            smooth = np.vstack([path[outer_first:first], detour, path[last + 1:outer_last + 1]])
            for _ in range(SMOOTHING_ROUNDS):
                smooth = cut_corners(smooth)
            smooth = _distinct(smooth)          # a reversing corner's two cuts coincide
            # Both candidates' segments in one query.
            free = world.segments_free(np.vstack([smooth[:-1], detour[:-1]]),
                                       np.vstack([smooth[1:], detour[1:]]))
            if free[:len(smooth) - 1].all():
                return outer_first, outer_last, smooth
            if free[len(smooth) - 1:].all():
                return first, last, detour
    return None


def cut_corners(points: np.ndarray) -> np.ndarray:
    """One round of corner cutting, ends kept: (N, 2) -> (2N - 2, 2). Each interior corner
    becomes two points on its edges, a quarter of the shorter edge away from it, so the turn
    splits into two of about half the angle while the path stays within a fraction of its
    short edges of where it was (Chaikin's cuts at a quarter of *each* edge would cut a
    corner between a long and a short edge by a quarter of the long one). A polyline with a
    zero-length edge has a corner without a direction and is returned as it is."""
    edges = np.diff(points, axis=0)                                   # (N - 1, 2)
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    if not (lengths > 0).all():
        return points
    cut = 0.25 * np.minimum(lengths[:-1], lengths[1:])                # (N - 2,)
    corners = points[1:-1]
    before = corners - edges[:-1] * (cut / lengths[:-1])[:, None]
    after = corners + edges[1:] * (cut / lengths[1:])[:, None]
    cuts = np.stack([before, after], axis=1).reshape(-1, 2)
    return np.vstack([points[0], cuts, points[-1]])


def _round(obstacle, p: np.ndarray, q: np.ndarray) -> list[np.ndarray] | None:
    """The vertices between p and q along the shorter side of the convex hull of the obstacle
    and the two points; None when p or q is not on that hull (inside a pocket of it)."""
    # The hull of a polygon is the hull of its vertices (a multipoint hull, no overlay).
    hull = shapely.convex_hull(shapely.multipoints(
        np.vstack([shapely.get_coordinates(obstacle), p, q])))
    if not isinstance(hull, Polygon):
        return None
    coords = np.asarray(hull.exterior.coords)[:-1]
    at_p = np.flatnonzero((coords == p).all(axis=1))
    at_q = np.flatnonzero((coords == q).all(axis=1))
    if len(at_p) == 0 or len(at_q) == 0:
        return None
    i, j, n = int(at_p[0]), int(at_q[0]), len(coords)
    forward = coords[(i + np.arange(1, (j - i) % n)) % n]
    backward = coords[(i - np.arange(1, (i - j) % n)) % n]
    chain = min((forward, backward), key=lambda c: path_length(np.vstack([p, c, q])))
    return list(chain)
