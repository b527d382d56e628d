"""Initial population of paper §4.8: random paths plus two Dijkstra seeds.

* :func:`random_paths`: k ∈ [k_min, k_max] uniformly random free rotation points per path
  (the paper does not ask random paths to be feasible; infeasible ones are replaced from the
  repository in the first generation).
* :func:`shortest_path`: the exact Euclidean shortest path, by Dijkstra
  (``scipy.sparse.csgraph``) on the visibility graph of start, goal and the reflex vertices of
  the free space. This replaces the paper's restricted obstacle set Q (which can miss the true
  optimum) by the complete graph; a cheap tangency test prunes the candidate edges before the
  exact Shapely visibility check.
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

from collections.abc import Callable

import numpy as np
import shapely
from scipy.sparse import coo_matrix, csr_matrix
from shapely.geometry.polygon import orient
from scipy.sparse.csgraph import breadth_first_order, dijkstra, minimum_spanning_tree

from .errors import InvalidMapError, NoValidPathError, format_point
from .termination import no_checkpoint
from .world import World

Checkpoint = Callable[[], None]

#: Rounds of rejection sampling before sample_free_points gives up: the acceptance rate is
#: estimated from the free area, so a few rounds suffice unless the free space has (almost)
#: no area (then no amount of sampling helps).
_MAX_SAMPLING_ROUNDS = 100

#: Bisection steps of clearance_bottleneck, at most: 2^-60 of the start's clearance is far
#: below any tolerance asked for.
_MAX_BISECTIONS = 60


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


def _reflex_vertices(world: World) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices of the free-space boundary where a shortest path can bend.

    Returns (vertices (V, 2), previous (V, 2), next (V, 2)) with every ring oriented so that
    free space lies on its left; a vertex qualifies when the boundary turns right there.
    The points where the free space touches itself (:attr:`World.pinches`: two of its
    polygons, or two rings of one, meeting at a point) come last, with themselves as both
    neighbours: every edge then passes :func:`_tangent` there, since a path may bend through
    such a point whichever way it crosses.
    """
    verts, prevs, nexts = [], [], []
    for component in world.components:
        oriented = orient(component, sign=1.0)   # exterior CCW, holes CW: free space on the left
        for ring in [oriented.exterior, *oriented.interiors]:
            c = np.asarray(ring.coords)[:-1]
            if len(c) < 3:
                continue
            prev, nxt = np.roll(c, 1, axis=0), np.roll(c, -1, axis=0)
            u, v = c - prev, nxt - c
            cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
            sel = cross < 0
            verts.append(c[sel]), prevs.append(prev[sel]), nexts.append(nxt[sel])
    verts.append(world.pinches), prevs.append(world.pinches), nexts.append(world.pinches)
    return np.concatenate(verts), np.concatenate(prevs), np.concatenate(nexts)


#: Vertex pairs examined per block when building the visibility graph: small enough that
#: the block's temporaries stay in cache (NumPy then runs ~5× faster than on one (V, V) pass).
_PAIRS_PER_BLOCK = 32_768

#: What checking one candidate chord (``World.chords_free``, ~6 µs) costs in Dijkstra's scans
#: of one graph entry (~18 ns), measured on random 300-obstacle maps. The lazy search checks
#: all remaining candidates at once when its rounds have scanned this many entries per
#: unchecked candidate: a map with many blocked candidates then costs at most about twice
#: checking everything up front, instead of one Dijkstra round per few blocked chords.
_CHECK_COST_IN_SCANS = 350


def _tangent(end: np.ndarray, other: np.ndarray, prev: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """Whether the edge end → other leaves the reflex vertex ``end`` without entering the
    obstacle locally: both boundary neighbours of ``end`` lie on one side of the edge's line.
    All arguments (N, 2) -> (N,) bool."""
    (dx, dy), (px, py), (nx, ny) = (other - end).T, (prev - end).T, (nxt - end).T
    return _tangent_xy(dx, dy, px, py, nx, ny)


def _tangent_xy(dx, dy, px, py, nx, ny) -> np.ndarray:
    """:func:`_tangent` on components: edge direction (dx, dy), offsets (px, py) and (nx, ny)
    of the vertex's two boundary neighbours. Reversing the direction flips both sides, so the
    same test holds at the edge's other end with its own neighbours."""
    return (dx * py - dy * px) * (dx * ny - dy * nx) >= 0


def _tangent_pairs(verts: np.ndarray, prevs: np.ndarray, nexts: np.ndarray):
    """Vertex pairs (i < j) whose segment is tangent at both ends (:func:`_tangent`), the only
    ones a shortest path can use, in blocks of rows: yields (i (P,), j (P,)) int64 arrays.

    verts, prevs, nexts (V, 2): reflex vertices and their boundary neighbours. Per block of
    rows the tangency at i is tested on all columns at once by broadcasting; the tangency at
    j only for the pairs that passed (few: at most half, ~1 % on eroded maps' arcs).
    """
    n = len(verts)
    # Offsets to each vertex's two boundary neighbours as 1-D component arrays.
    px, py = (prevs - verts).T
    nx, ny = (nexts - verts).T
    vx, vy = verts.T
    columns = np.arange(n)
    rows_per_block = max(1, _PAIRS_PER_BLOCK // max(n, 1))
    for first in range(0, n, rows_per_block):
        block = columns[first:first + rows_per_block]
        dx = vx[None, :] - vx[block, None]                 # (rows, V): edge i -> j
        dy = vy[None, :] - vy[block, None]
        at_i = _tangent_xy(dx, dy, px[block, None], py[block, None], nx[block, None],
                           ny[block, None])
        at_i &= columns[None, :] > block[:, None]
        r, j = np.nonzero(at_i)
        at_j = _tangent_xy(dx[r, j], dy[r, j], px[j], py[j], nx[j], ny[j])
        yield block[r[at_j]], j[at_j]


def _vertex_graph(world: World, checkpoint: Checkpoint = no_checkpoint
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Reflex vertices and the visible, tangent vertex–vertex edges; cached per world (not
    when ``checkpoint`` interrupts the computation).

    Returns (vertices (V, 2), previous (V, 2), next (V, 2), edge_i (E,), edge_j (E,)).
    """
    def compute():
        verts, prevs, nexts = _reflex_vertices(world)
        edges_i, edges_j = [], []
        for i, j in _tangent_pairs(verts, prevs, nexts):
            checkpoint()
            visible = world.chords_free(verts[i], verts[j])
            edges_i.append(i[visible])
            edges_j.append(j[visible])
        empty = np.empty(0, np.int64)
        return (verts, prevs, nexts, np.concatenate(edges_i) if edges_i else empty,
                np.concatenate(edges_j) if edges_j else empty)
    return world.cached("visibility_graph", compute)


def warm_seeding(world: World, checkpoint: Checkpoint = no_checkpoint) -> None:
    """Compute what the seeds need of ``world`` alone (its visibility graph), so that the
    first plan on it does not."""
    _vertex_graph(world, checkpoint)


def shortest_path(world: World, start: np.ndarray, goal: np.ndarray, *,
                  lazy: bool = False, checkpoint: Checkpoint = no_checkpoint) -> np.ndarray:
    """Exact Euclidean shortest collision-free path, (N, 2) float64 (start and goal included).

    The vertex–vertex part of the visibility graph is computed once per world; each call adds
    only the edges from start and goal. With ``lazy`` (for a world planned on once, such as
    the widest-path seed's eroded region) no visibility graph is built: the search runs on
    all candidate edges (tangent at their vertex ends) and checks only those of the route it
    finds, dropping blocked ones and searching again until a route is free (lazy PRM, Bohlin &
    Kavraki 2000). Both give the same path: the lazy route is never longer than any free one.

    ``checkpoint`` is called between blocks of work (it may raise to interrupt).

    Raises:
        NoValidPathError: start and goal are not connected in the free space.
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    if world.segments_free(start[None], goal[None])[0]:
        return np.vstack([start, goal])
    if lazy:
        verts, prevs, nexts = _reflex_vertices(world)
        pairs = list(_tangent_pairs(verts, prevs, nexts))
        vi = np.concatenate([i for i, _ in pairs]) if pairs else np.empty(0, np.int64)
        vj = np.concatenate([j for _, j in pairs]) if pairs else np.empty(0, np.int64)
    else:
        verts, prevs, nexts, vi, vj = _vertex_graph(world, checkpoint)
    nodes = np.vstack([start, goal, verts])
    # Edges start/goal -> vertex, tangent at the vertex end.
    ends = np.repeat([0, 1], len(verts))
    k = np.tile(np.arange(len(verts)), 2)
    tangent = _tangent(verts[k], nodes[ends], prevs[k], nexts[k])
    ends, k = ends[tangent], k[tangent]
    if lazy:
        route = _lazy_route(world, nodes, np.concatenate([ends, vi + 2]),
                            np.concatenate([k + 2, vj + 2]), checkpoint)
    else:
        visible = world.chords_free(nodes[ends], verts[k])
        i = np.concatenate([ends[visible], vi + 2])
        j = np.concatenate([k[visible] + 2, vj + 2])
        weights = np.linalg.norm(nodes[i] - nodes[j], axis=1)
        graph = coo_matrix((weights, (i, j)), shape=(len(nodes), len(nodes))).tocsr()
        dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
        route = _walk_back(pred, 1) if np.isfinite(dist[1]) else None
    if route is None:
        raise NoValidPathError(
            f"no valid path from start {format_point(start)} to goal {format_point(goal)}")
    return nodes[route]


def _lazy_route(world: World, nodes: np.ndarray, i: np.ndarray, j: np.ndarray,
                checkpoint: Checkpoint = no_checkpoint) -> list[int] | None:
    """Shortest route from node 0 to node 1 over the free ones of the candidate edges
    i[e] – j[e] (undirected, unchecked), checking edges only when a shortest route uses them;
    node indices, or None when no route of free edges exists. nodes (N, 2)."""
    n, count = len(nodes), len(i)
    # One directed CSR graph holding both directions of every edge, so a blocked edge is
    # dropped in place (weight +inf: never relaxes) instead of rebuilding the graph.
    source, target = np.concatenate([i, j]), np.concatenate([j, i])
    key = source * n + target                            # CSR order: by row, then column
    order = np.argsort(key)
    key = key[order]
    slot = np.empty(2 * count, np.int64)
    slot[order] = np.arange(2 * count)                   # CSR position of each entry
    weights = np.linalg.norm(nodes[i] - nodes[j], axis=1)
    graph = csr_matrix((np.concatenate([weights, weights])[order], target[order],
                        np.searchsorted(key, np.arange(n + 1) * n)), shape=(n, n))
    checked = np.zeros(count, bool)
    n_checked = 0                                        # checked.sum()
    scanned = 0                                          # graph entries Dijkstra has scanned
    # Each round checks at least one edge for good, so there are at most count + 1 rounds.
    for _ in range(count + 1):
        checkpoint()
        dist, pred = dijkstra(graph, directed=True, indices=0, return_predecessors=True)
        scanned += 2 * count
        if not np.isfinite(dist[1]):
            return None
        route = np.array(_walk_back(pred, 1))
        # The route's edges: the CSR positions of its entries (a, b), then their numbers.
        edge = order[np.searchsorted(key, route[:-1] * n + route[1:])] % count
        todo = edge[~checked[edge]]
        if len(todo) == 0:
            return route.tolist()
        if scanned >= _CHECK_COST_IN_SCANS * (count - n_checked):
            todo = np.flatnonzero(~checked)   # more rounds would cost more than checking all now
        checked[todo] = True
        n_checked += len(todo)
        blocked = todo[~world.chords_free(nodes[i[todo]], nodes[j[todo]])]
        graph.data[slot[blocked]] = np.inf
        graph.data[slot[blocked + count]] = np.inf
    return None


def _walk_back(pred: np.ndarray, target: int) -> list[int]:
    order = [target]
    while pred[order[-1]] >= 0:
        order.append(int(pred[order[-1]]))
    return order[::-1]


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
        path = _grid_safest_path(world, start, goal, cells)
        if path is not None and world.path_free(path):
            return _shortcut_keeping_clearance(world, path)
        cells *= 2
    return None


def clearance_bottleneck(world: World, start: np.ndarray, goal: np.ndarray, rel_tol: float = 1e-3,
                         quad_segs: int = 4, *, checkpoint: Checkpoint = no_checkpoint):
    """The largest clearance c any start → goal path can keep, and the region it moves in.

    c is the largest value for which start and goal stay in one connected part of the free
    space eroded by c (``free.buffer(-c)``), found by bisection to ``rel_tol`` relative (at
    most :data:`_MAX_BISECTIONS` steps: when even the slightest erosion separates start and
    goal, c comes out as 0); it never exceeds the clearance of start or goal. Returns
    (c, region) where region is the eroded component holding both at c·(1 − rel_tol), or None
    when c is 0. ``checkpoint`` is called before every erosion.
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    s, g = shapely.Point(start), shapely.Point(goal)

    def component(c: float):
        eroded = world.free.buffer(-c, quad_segs=quad_segs)
        for part in getattr(eroded, "geoms", [eroded]):
            if part.intersects(s) and part.intersects(g):
                return part
        return None

    hi = float(world.point_clearance(np.array([start, goal])).min())
    lo = 0.0
    checkpoint()
    if hi > 0 and component(hi) is not None:
        lo = hi
    else:
        for _ in range(_MAX_BISECTIONS):
            if not hi - lo > rel_tol * hi:
                break
            checkpoint()
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if component(mid) is not None else (lo, mid)
    margin = lo * (1 - rel_tol)
    checkpoint()
    return lo, (component(margin) if margin > 0 else None)


def widest_path(world: World, start: np.ndarray, goal: np.ndarray, *,
                checkpoint: Checkpoint = no_checkpoint) -> np.ndarray:
    """The shortest of the paths that keep the largest possible clearance, (N, 2) float64.

    An alternative to :func:`safest_path` (beyond the paper): the exact shortest path inside
    the region of :func:`clearance_bottleneck`. The buffer's arcs are chords of about π/8, so
    the path may pass about 2 % closer than c to an obstacle corner: its clearance is within
    about 2.5 % of the best possible.

    Raises:
        NoValidPathError: start and goal are not connected.
    """
    _, region = clearance_bottleneck(world, start, goal, checkpoint=checkpoint)
    if region is not None:
        path = shortest_path(World(region), start, goal, lazy=True, checkpoint=checkpoint)
        if world.path_free(path):
            return path
    return shortest_path(world, start, goal, checkpoint=checkpoint)


def _grid_safest_path(world: World, start, goal, cells: int) -> np.ndarray | None:
    xmin, ymin, xmax, ymax = world.bounds
    xs = xmin + (np.arange(cells) + 0.5) * (xmax - xmin) / cells
    ys = ymin + (np.arange(cells) + 0.5) * (ymax - ymin) / cells
    gx, gy = np.meshgrid(xs, ys)
    centres = np.column_stack([gx.ravel(), gy.ravel()])
    clearance = world.cached(("clearance_grid", cells), lambda: world.point_clearance(centres))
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
    mst = minimum_spanning_tree(coo_matrix((top - edge_clear + 1.0, (pairs[:, 0], pairs[:, 1])),
                                           shape=(n, n)).tocsr())
    order, pred = breadth_first_order(mst, s_cell, directed=False, return_predecessors=True)
    if pred[g_cell] < 0 and g_cell != s_cell:
        return None
    tree_path = _walk_back(pred, g_cell)
    bottleneck = c[tree_path[1:-1]].min() if len(tree_path) > 2 else c[[s_cell, g_cell]].max()
    ok = pairs[(edge_clear >= bottleneck) | np.isin(pairs, [s_cell, g_cell]).any(axis=1)]
    step = (xmax - xmin) / cells
    w = step / np.minimum(c[ok[:, 0]], c[ok[:, 1]])
    graph = coo_matrix((w, (ok[:, 0], ok[:, 1])), shape=(n, n)).tocsr()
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
