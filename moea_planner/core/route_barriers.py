"""Barriers across a route's corridor, for the route seeds (:func:`~.seeding.route_seeds`):
where to put one, and whether the barriers put so far leave any way from start to goal.

A barrier is a segment across the free space, from an obstacle on one side of a path to the
obstacle (or border) on the other. An end found by intersecting a ray with the boundary is
rounded, so it reaches :data:`OVERSHOOT` beyond the boundary, into the obstacle: an end left
a rounding error short of a wall let the visibility graph's search slip past it along the
wall (on nav2's depot at robot radius 0 it found such a "route" after 1.2 s of search).

When the barriers cut start off from goal, the lazy A* of :mod:`.visibility` only learns it
by exhausting every vertex it can reach, checking their edges: on a large occupancy grid
that took 0.7-1.8 s (depot at robot radius 0, a first plan). :func:`separates` answers it
from the geometry in milliseconds, so that the search is not started.
"""
from __future__ import annotations

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from shapely.errors import GEOSException

from .world import World

#: How far a barrier's ends reach into the obstacles they end at, as a fraction of the
#: diagonal of the map's bounds: far above the rounding of the ray-boundary intersection,
#: far below any obstacle's thickness.
OVERSHOOT = 1e-9


def barrier_across(world: World, path: np.ndarray) -> np.ndarray | None:
    """A segment (2, 2) that blocks the path's corridor and no other: from the path's bend
    nearest its middle (an obstacle corner the path goes round) away from that obstacle, along
    the outer bisector of the turn, to the nearest boundary point; for a path without bends,
    across the free space through its middle, perpendicular to it. The ends found on the
    boundary by a ray reach :data:`OVERSHOOT` beyond it, into the obstacle; the bend end is
    the path's own point (on a taut path an obstacle corner, exactly). None where no boundary
    lies that way (or the path has no length)."""
    steps = np.diff(path, axis=0)
    lengths = np.hypot(steps[:, 0], steps[:, 1])
    total = float(lengths.sum())
    if total <= 0:
        return None
    reach = 2.0 * float(np.hypot(*world.extent))
    tiny = 1e-9 * reach
    overshoot = 0.5 * OVERSHOOT * reach
    if len(path) > 2:
        at = np.cumsum(lengths)[:-1]                    # arc length of each bend
        k = int(np.argmin(np.abs(at - 0.5 * total))) + 1
        incoming = steps[k - 1] / lengths[k - 1]
        outgoing = steps[k] / lengths[k]
        outward = incoming - outgoing
        norm = float(np.hypot(*outward))
        if norm > 1e-12:
            origin, direction = path[k], outward / norm
            ray = shapely.LineString([origin, origin + reach * direction])
            along = (shapely.get_coordinates(shapely.intersection(ray, world.boundary))
                     - origin) @ direction
            along = along[along > tiny]
            if len(along) == 0:
                return None
            return np.array([origin, origin + (along.min() + overshoot) * direction])
    k = min(int(np.searchsorted(np.cumsum(lengths), 0.5 * total)), len(steps) - 1)
    t = steps[k] / lengths[k]
    middle = path[k] + (0.5 * total - (np.cumsum(lengths)[k] - lengths[k])) * t
    normal = np.array([-t[1], t[0]])
    ray = shapely.LineString([middle - reach * normal, middle + reach * normal])
    along = (shapely.get_coordinates(shapely.intersection(ray, world.boundary)) - middle) @ normal
    below, above = along[along < -tiny], along[along > tiny]
    if len(below) == 0 or len(above) == 0:
        return None
    return np.array([middle + (below.max() - overshoot) * normal,
                     middle + (above.min() + overshoot) * normal])


def separates(world: World, start: np.ndarray, goal: np.ndarray, barriers: np.ndarray) -> bool:
    """Whether every path from ``start`` to ``goal`` in the free space meets a barrier
    (touching counts, as in :meth:`~.visibility.VisibilityGraph.shortest_path`).

    The polygons of the start's region that the barriers cross are cut into faces by them
    (GEOS polygonize of the noded boundary and barriers); faces join where they share a
    point at which the free space touches itself (:attr:`~.world.World.pinches`) that no
    barrier touches. Two faces of the free space meet nowhere else except along a barrier, so
    a path that avoids the barriers stays in the faces joined to the start's.

    Args:
        start, goal: (2,) points of one region of the free space, off the barriers.
        barriers: (Q, 2, 2) segments, each with its ends on the boundary or beyond it.
    """
    cut = shapely.multilinestrings(shapely.linestrings(np.asarray(barriers, float)))
    try:
        faces = _faces(world, start, cut)
    except GEOSException:
        return False         # an overlay GEOS cannot node: say nothing, the search will tell
    pinches = shapely.points(world.pinches)
    pinches = pinches[~shapely.intersects(cut, pinches)]
    # Faces are nodes 0..F-1, pinches F..F+P-1; a pinch links the faces that touch it.
    pinch, face = shapely.STRtree(faces).query(pinches, predicate="intersects")
    size = len(faces) + len(pinches)
    links = coo_matrix((np.ones(len(face)), (face, len(faces) + pinch)), shape=(size, size))
    label = connected_components(links, directed=False)[1][:len(faces)]
    at_start = label[shapely.intersects_xy(faces, *start)]
    at_goal = label[shapely.intersects_xy(faces, *goal)]
    if not (at_start.size and at_goal.size):
        return False         # a face lost to rounding: say nothing, the search will tell
    return not np.intersect1d(at_start, at_goal).size


def _faces(world: World, start: np.ndarray, cut) -> np.ndarray:
    """The polygons of the start's region, those that ``cut`` (a MultiLineString) crosses cut
    into faces: (F,) object array of Polygons."""
    region = world.region_of(np.asarray(start, float)[None])[0]
    faces = []
    for k in np.flatnonzero(world.regions == region).tolist():
        component = world.components[k]
        if not component.intersects(cut):
            faces.append(component)
            continue
        pieces = shapely.get_parts(shapely.polygonize(shapely.get_parts(
            shapely.union(component.boundary, cut))))
        # Polygonize also returns the obstacles inside the polygon as faces: keep the free ones.
        faces.extend(pieces[shapely.contains(component, shapely.point_on_surface(pieces))])
    return np.array(faces, dtype=object)
