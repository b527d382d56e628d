"""Initial population of paper §4.8: random paths plus two Dijkstra seeds.

* :func:`random_paths`: k ∈ [k_min, k_max] uniformly random free rotation points per path
  (the paper does not ask random paths to be feasible; infeasible ones are replaced from the
  repository in the first generation).
* :func:`shortest_path`: the exact Euclidean shortest path, by lazy A* on the visibility
  graph of start, goal and the reflex vertices of the free space (:mod:`.visibility`). This
  replaces the paper's restricted obstacle set Q (which can miss the true optimum) by the
  complete graph; a tangency test prunes the candidate edges, and A* checks with Shapely only
  the candidates that could lie on a path shorter than the optimum.
* :func:`widest_path` (default, beyond the paper): the shortest path among those that keep
  the largest clearance possible, computed on the eroded free space.
* :func:`safest_path` (the paper's): Dijkstra on a 4-connected grid of cell centres weighted by clearance,
  refined (cells per axis doubled) until it yields a feasible path. "Minimum safety" is read
  literally with eq. (3): the path first maximises its smallest clearance (a bottleneck path,
  from the maximum spanning tree of the grid) and, among the cells that keep that clearance,
  minimises Σ step / clearance; the grid path is then shortcut wherever the shortcut keeps
  the path's clearance. Clearance grids are cached on the World too.
"""
from __future__ import annotations

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, dijkstra, minimum_spanning_tree

from .corridor import CorridorMeasure
from .erosion import ErosionTimes
from .errors import InvalidMapError, NoValidPathError
from .route_barriers import barrier_across, separates
from .routes import RouteSignature
from .termination import Checkpoint, no_checkpoint, polled_blocks
from .visibility import VisibilityGraph
from .world import World


#: Rounds of rejection sampling before sample_free_points gives up: the acceptance rate is
#: estimated from the free area, so a few rounds suffice unless the free space has (almost)
#: no area (then no amount of sampling helps).
_MAX_SAMPLING_ROUNDS = 100

#: Bisection steps of clearance_bottleneck, at most: 2^-60 of the start's clearance is far
#: below any tolerance asked for.
_MAX_BISECTIONS = 60

#: Cell centres per clearance query of the paper's grid seed (a few tens of milliseconds).
_CLEARANCE_BLOCK = 16_384


def sample_free_points(world: World, rng: np.random.Generator, size: int, *,
                       checkpoint: Checkpoint = no_checkpoint) -> np.ndarray:
    """``size`` points drawn uniformly from the free space, (size, 2) float64.

    Raises:
        InvalidMapError: no free point found in :data:`_MAX_SAMPLING_ROUNDS` rounds of
            rejection sampling (a free space of almost no area).
    """
    xmin, ymin, xmax, ymax = world.free.bounds
    fraction = max(world.free.area / max((xmax - xmin) * (ymax - ymin), 1e-300), 1e-3)
    out = np.empty((0, 2))
    for _ in range(_MAX_SAMPLING_ROUNDS):
        if len(out) >= size:
            return out[:size]
        checkpoint()
        draw = int((size - len(out)) / fraction * 1.2) + 8
        pts = rng.uniform((xmin, ymin), (xmax, ymax), size=(draw, 2))
        out = np.concatenate([out, pts[world.is_free(pts)]])
    if len(out) >= size:
        return out[:size]
    raise InvalidMapError(f"could not sample {size} free points in {_MAX_SAMPLING_ROUNDS} rounds: "
                          f"the free space (area {world.free.area:.3g}) has almost no area")


def random_paths(world: World, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator,
                 size: int, k_min: int, k_max: int, *,
                 checkpoint: Checkpoint = no_checkpoint) -> list[np.ndarray]:
    """``size`` paths start → k random free points → goal, k uniform in [k_min, k_max]."""
    ks = rng.integers(k_min, k_max + 1, size=size)
    pool = sample_free_points(world, rng, int(ks.sum()), checkpoint=checkpoint)
    splits = np.split(pool, np.cumsum(ks)[:-1]) if size else []
    return [np.vstack([start, middle, goal]) for middle in splits]


def warm_seeding(world: World, checkpoint: Checkpoint = no_checkpoint) -> None:
    """Compute what the seeds need of ``world`` alone, so that the first plan on it does not:
    the candidate edges of its visibility graph and, when they are few enough to check in a
    fraction of a second (:data:`_CHECK_ALL_UP_TO`), their visibility."""
    graph = VisibilityGraph.of(world, checkpoint)
    if graph.listed_all and len(graph) <= _CHECK_ALL_UP_TO:
        graph.check_all(checkpoint)


#: Candidate visibility edges that map preprocessing checks all of (each is a GEOS predicate
#: against the whole boundary); beyond, each query's A* checks only the ones it needs.
_CHECK_ALL_UP_TO = 20_000


def shortest_path(world: World, start: np.ndarray, goal: np.ndarray, *,
                  checkpoint: Checkpoint = no_checkpoint) -> np.ndarray:
    """Exact Euclidean shortest collision-free path, (N, 2) float64 (start and goal included),
    by lazy A* over the world's visibility graph (:mod:`.visibility`; the graph's candidate
    edges are listed once per world and each edge is checked at most once per world).

    ``checkpoint`` is called between blocks of work (it may raise to interrupt).

    Raises:
        NoValidPathError: start and goal are not connected in the free space.
    """
    return VisibilityGraph.of(world, checkpoint).shortest_path(start, goal, checkpoint)


def _walk_back(pred: np.ndarray, target: int) -> list[int]:
    order = [target]
    while pred[order[-1]] >= 0:
        order.append(int(pred[order[-1]]))
    return order[::-1]


def route_seeds(world: World, start: np.ndarray, goal: np.ndarray, first: np.ndarray,
                count: int, *, checkpoint: Checkpoint = no_checkpoint,
                signature: RouteSignature | None = None) -> list[np.ndarray]:
    """Up to ``count`` shortest paths of other routes (beyond the paper: the k best routes by
    blocking corridors). After the exact shortest path ``first``, the corridor of the last
    path found is blocked by a barrier across the free space at its middle (perpendicular to
    it at half its length, from the obstacle on one side to the one on the other) and the
    shortest path avoiding every barrier so far is searched again; a path of a route already
    found is not kept. Stops early when no path avoids the barriers (told from the geometry,
    :func:`~.route_barriers.separates`, before searching). ``signature``: the run's
    :class:`~.routes.RouteSignature` for these endpoints, if it has one already.
    """
    if count <= 0:
        return []
    graph = VisibilityGraph.of(world, checkpoint)
    signature = signature or RouteSignature(world, start, goal)
    seen = {signature.of_paths([first])[0].tobytes()}
    found, barriers, last = [], [], first
    for _ in range(2 * count):
        if len(found) >= count:
            break
        barrier = barrier_across(world, last)
        if barrier is None:
            break
        barriers.append(barrier)
        blocking = np.array(barriers)
        checkpoint()
        if separates(world, start, goal, blocking):
            break        # no way round them: the search would only learn it by exhaustion
        try:
            last = graph.shortest_path(start, goal, checkpoint, blocking)
        except NoValidPathError:
            break
        key = signature.of_paths([last])[0].tobytes()
        if key not in seen:
            seen.add(key)
            found.append(last)
    return found


def safest_path(world: World, start: np.ndarray, goal: np.ndarray, cells: int = 20,
                max_cells: int = 640, *, checkpoint: Checkpoint = no_checkpoint
                ) -> np.ndarray | None:
    """A path that keeps (nearly) the largest possible clearance, (N, 2), or None.

    Args:
        cells: cells per axis of the first clearance grid (paper: 400 cells, i.e. 20 × 20).
        max_cells: stop refining beyond this many cells per axis (returns None then).
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    while cells <= max_cells:
        checkpoint()
        path = _grid_safest_path(world, start, goal, cells, checkpoint)
        if path is not None and world.path_free(path):
            return _shortcut_keeping_clearance(world, path)
        cells *= 2
    return None


def clearance_bottleneck(world: World, start: np.ndarray, goal: np.ndarray, rel_tol: float = 1e-3,
                         quad_segs: int = 4, *, checkpoint: Checkpoint = no_checkpoint,
                         measure: CorridorMeasure | None = None):
    """The largest clearance c any start → goal path can keep, and the region it moves in.

    c is the largest value for which start and goal stay in one connected part of the free
    space eroded by c (``free.buffer(-c)``), found by bisection to ``rel_tol`` relative (at
    most :data:`_MAX_BISECTIONS` steps: when even the slightest erosion separates start and
    goal, c comes out as 0); it never exceeds the clearance of start or goal. Returns
    (c, region) where region is the eroded component holding both at c·(1 − rel_tol), or None
    when c is 0. Every erosion's time is reserved with ``checkpoint`` first (a
    :class:`~.termination.Checkpoint` or :data:`~.termination.no_checkpoint`).

    With a corridor ``measure`` the clearance only counts outside the endpoint zones: c is the
    largest value for which start and goal connect in the eroded free space joined with the
    free space inside the two zones, and may exceed the endpoints' own clearance. Its upper
    bound for the bisection is then the largest clearance on either zone's circle (every path
    crosses both circles), from 256 samples plus the Lipschitz margin between them.
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    s, g = shapely.Point(start), shapely.Point(goal)

    # Each erosion is a GEOS call that cannot be interrupted: ErosionTimes reserves its
    # predicted time first, so that a time budget is not overrun by one.
    erosions = ErosionTimes.of(world, quad_segs)

    zones = None
    if measure is not None and measure.zone > 0:
        discs = shapely.buffer(shapely.points(np.array([start, goal])), measure.zone, quad_segs=16)
        zones = shapely.intersection(world.free, shapely.union_all(discs))

    def component(c: float):
        eroded = erosions.erode(c, checkpoint)
        if zones is not None:
            eroded = eroded.union(zones)
        for part in getattr(eroded, "geoms", [eroded]):
            if part.intersects(s) and part.intersects(g):
                return part
        return None

    if zones is None:
        hi = float(world.point_clearance(np.array([start, goal])).min())
    else:
        angle = np.linspace(0.0, 2 * np.pi, 256, endpoint=False)
        ring = np.column_stack([np.cos(angle), np.sin(angle)]) * measure.zone
        margin = measure.zone * np.pi / 256          # half the spacing of the samples
        hi = min(float(world.point_clearance(centre + ring).max()) + margin
                 for centre in (start, goal))
    lo = 0.0
    if hi > 0 and component(hi) is not None:
        lo = hi
    else:
        for _ in range(_MAX_BISECTIONS):
            if not hi - lo > rel_tol * hi:
                break
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if component(mid) is not None else (lo, mid)
    margin = lo * (1 - rel_tol)
    return lo, (component(margin) if margin > 0 else None)


def widest_path(world: World, start: np.ndarray, goal: np.ndarray, *,
                checkpoint: Checkpoint = no_checkpoint,
                measure: CorridorMeasure | None = None) -> np.ndarray:
    """The shortest of the paths that keep the largest possible clearance, (N, 2) float64.

    An alternative to :func:`safest_path` (beyond the paper): the exact shortest path inside
    the region of :func:`clearance_bottleneck`. The buffer's arcs are chords of about π/8, so
    the path may pass about 2 % closer than c to an obstacle corner: its clearance is within
    about 2.5 % of the best possible. With a corridor ``measure`` it is the corridor
    bottleneck path (clearance counted outside the endpoint zones only).

    Raises:
        NoValidPathError: start and goal are not connected.
    """
    _, region = clearance_bottleneck(world, start, goal, checkpoint=checkpoint, measure=measure)
    if region is not None:
        try:
            path = shortest_path(World(region), start, goal, checkpoint=checkpoint)
        except (InvalidMapError, NoValidPathError):
            # The eroded region is below float resolution for its place, or its polygon
            # lost a passage of a few ulps: plan this seed on the map itself.
            path = None
        if path is not None and world.path_free(path):
            return path
    return shortest_path(world, start, goal, checkpoint=checkpoint)


def _grid_safest_path(world: World, start, goal, cells: int,
                      checkpoint: Checkpoint = no_checkpoint) -> np.ndarray | None:
    xmin, ymin, xmax, ymax = world.bounds
    xs = xmin + (np.arange(cells) + 0.5) * (xmax - xmin) / cells
    ys = ymin + (np.arange(cells) + 0.5) * (ymax - ymin) / cells
    gx, gy = np.meshgrid(xs, ys)
    centres = np.column_stack([gx.ravel(), gy.ravel()])
    def clearances():          # in blocks, so that a budget or cancel is heard in between
        out = np.empty(len(centres))
        for part in polled_blocks(len(centres), _CLEARANCE_BLOCK, checkpoint):
            out[part] = world.point_clearance(centres[part])
        return out

    clearance = world.cached(("clearance_grid", cells), clearances)
    cell_of = lambda p: (min(int((p[1] - ymin) / (ymax - ymin) * cells), cells - 1) * cells
                         + min(int((p[0] - xmin) / (xmax - xmin) * cells), cells - 1))
    s_cell, g_cell = cell_of(start), cell_of(goal)
    free = clearance > 0
    free[[s_cell, g_cell]] = True  # endpoints' own cells, joined by the feasibility check later
    index = np.arange(cells * cells).reshape(cells, cells)
    pairs = np.concatenate([np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()]),
                            np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])])
    pairs = pairs[free[pairs[:, 0]] & free[pairs[:, 1]]]
    if len(pairs) == 0:
        return None
    c = np.maximum(clearance, 1e-9 * (xmax - xmin))
    edge_clear = np.minimum(c[pairs[:, 0]], c[pairs[:, 1]])
    n = cells * cells
    # Bottleneck value: the widest s-g route runs along the maximum spanning tree.
    top = edge_clear.max()
    checkpoint()
    mst = minimum_spanning_tree(coo_matrix((top - edge_clear + 1.0, (pairs[:, 0], pairs[:, 1])),
                                           shape=(n, n)).tocsr())
    checkpoint()
    order, pred = breadth_first_order(mst, s_cell, directed=False, return_predecessors=True)
    if pred[g_cell] < 0 and g_cell != s_cell:
        return None
    tree_path = _walk_back(pred, g_cell)
    bottleneck = c[tree_path[1:-1]].min() if len(tree_path) > 2 else c[[s_cell, g_cell]].max()
    ok = pairs[(edge_clear >= bottleneck) | np.isin(pairs, [s_cell, g_cell]).any(axis=1)]
    step = (xmax - xmin) / cells
    w = step / np.minimum(c[ok[:, 0]], c[ok[:, 1]])
    graph = coo_matrix((w, (ok[:, 0], ok[:, 1])), shape=(n, n)).tocsr()
    checkpoint()
    dist, pred = dijkstra(graph, directed=False, indices=s_cell, return_predecessors=True)
    if not np.isfinite(dist[g_cell]):
        return None
    route = centres[_walk_back(pred, g_cell)]
    return np.vstack([start, route, goal])


def _shortcut_keeping_clearance(world: World, path: np.ndarray) -> np.ndarray:
    """Greedy shortcuts (farthest point first) that keep the path's minimum clearance."""
    target = world.segment_clearance(path[:-1], path[1:]).min()
    out = [0]
    i, last = 0, len(path) - 1
    while i < last:
        js = np.arange(last, i, -1)
        a = np.repeat(path[i][None], len(js), axis=0)
        ok = world.chords_free(a, path[js])
        ok[ok] = world.segment_clearance(a[ok], path[js][ok]) >= target
        ok[-1] = True  # the original segment i -> i+1
        i = int(js[np.argmax(ok)])
        out.append(i)
    return path[out]
