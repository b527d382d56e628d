"""Warm start (beyond the paper): the paths of an earlier plan, mended for a changed map.

When the map changes under a standing goal (a new occupancy grid, an obstacle marker moved)
the last Pareto set is a better start than random paths, except where it now collides.
:func:`repair_paths` re-anchors each path to the new start and goal, drops rotation points
that now lie inside an obstacle, and sends each segment that now crosses an obstacle round
it: along the shorter side of the convex hull of that obstacle (the hole of the free space
the segment enters, grown by the path's previous clearance where there is room) and the
segment's ends, which is the shortest way round a convex obstacle and a good guess round any
other. A path that still collides (the detour meets another obstacle, or the obstacle touches
the border, so there is no way round it) is dropped.
"""
from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from .termination import Checkpoint, no_checkpoint
from .world import World

#: Growths tried for a detour, as fractions of the path's previous clearance: its own
#: clearance first, then hugging the obstacle.
_GROWTHS = (1.0, 0.0)


def repair_paths(world: World, start: np.ndarray, goal: np.ndarray, paths, clearances=None, *,
                 checkpoint: Checkpoint = no_checkpoint) -> list[np.ndarray]:
    """The feasible repaired versions of ``paths`` ((N_k, 2) arrays) in ``world``, in order.

    Args:
        clearances: (K,) the paths' previous clearances (map units; grow the detours by
            them), or None for detours that hug the obstacles.
    """
    if len(paths) == 0:
        return []
    holes = _holes(world)
    out = []
    for k, path in enumerate(paths):
        if k % 32 == 0:
            checkpoint()
        path = _anchored(world, np.asarray(path, float).reshape(-1, 2), start, goal)
        if path is None:
            continue
        if not world.path_free(path):
            clearance = 0.0 if clearances is None else max(float(clearances[k]), 0.0)
            path = _detoured(world, path, holes, clearance)   # free where not None
        if path is not None:
            out.append(path)
    return out


def _anchored(world: World, path: np.ndarray, start, goal) -> np.ndarray | None:
    """The path with the new endpoints and without rotation points inside obstacles or
    repeated consecutively; None if nothing is left."""
    middle = path[1:-1]
    if len(middle):
        middle = middle[world.is_free(middle)]
    out = np.vstack([start, middle, goal])
    out = out[np.r_[True, (np.diff(out, axis=0) != 0).any(axis=1)]]
    return out if len(out) >= 2 else None


def _holes(world: World):
    """The obstacles a path can go round (the free space's holes) and an index of them."""
    polys = [Polygon(ring) for component in world.components for ring in component.interiors]
    return polys, shapely.STRtree(polys) if polys else None


def _detoured(world: World, path: np.ndarray, holes, clearance: float) -> np.ndarray | None:
    """The path with every colliding segment sent round the hole it enters."""
    polys, tree = holes
    if tree is None:
        return None
    points = [path[0]]
    for p, q in zip(path[:-1], path[1:]):
        if world.segments_free(p[None], q[None])[0]:
            points.append(q)
            continue
        hit = tree.query(LineString([p, q]), predicate="intersects")
        if len(hit) == 0:
            return None                      # the segment leaves the border: no way round
        detour = None
        hit_union = shapely.union_all([polys[i] for i in hit])
        for growth in _GROWTHS:
            obstacle = hit_union
            if growth * clearance > 0:
                obstacle = obstacle.buffer(growth * clearance, quad_segs=2)
            detour = _round(obstacle, p, q)
            if detour is not None and world.path_free(np.vstack([p, *detour, q])):
                break
            detour = None
        if detour is None:
            return None
        points.extend(detour)
        points.append(q)
    return np.array(points)


def _round(obstacle, p: np.ndarray, q: np.ndarray) -> list[np.ndarray] | None:
    """The vertices between p and q along the shorter side of the convex hull of the obstacle
    and the two points; None when p or q is not on that hull (inside a pocket of it)."""
    hull = shapely.convex_hull(shapely.union(obstacle, shapely.multipoints([p, q])))
    if not isinstance(hull, Polygon):
        return None
    coords = [tuple(c) for c in np.asarray(hull.exterior.coords)[:-1]]
    try:
        i, j = coords.index(tuple(p)), coords.index(tuple(q))
    except ValueError:
        return None
    n = len(coords)
    forward = [coords[(i + k) % n] for k in range(1, (j - i) % n)]
    backward = [coords[(i - k) % n] for k in range(1, (i - j) % n)]
    chain = min((forward, backward), key=lambda c: LineString([p, *c, q]).length)
    return [np.asarray(c, float) for c in chain]
