"""Exact Euclidean shortest paths among polygonal obstacles: a visibility graph whose edges A*
checks only when it needs them.

A shortest collision-free path bends only at reflex vertices of the free space (convex
corners of obstacles, concave corners of the border, points where the free space touches
itself), and each of its edges is *tangent* at both ends: the boundary's two neighbours of
each end lie on one side of the edge's line (Lozano-Pérez & Wesley 1979; the reduced
visibility graph). :class:`VisibilityGraph` lists, once per map, every vertex pair of one
connected region that is tangent at both ends: the candidate edges. Whether a candidate is
collision-free (``World.chords_free``, the expensive part: a GEOS predicate against a
boundary of thousands of vertices) is decided lazily and remembered per map:

* :meth:`VisibilityGraph.shortest_path` runs A* from the start, with the Euclidean distance
  to the goal as heuristic, over the candidates, and checks an edge when A* pops it
  (lazy A*, as in lazy PRM, Bohlin & Kavraki 2000): it checks only edges whose end could lie
  on a path shorter than the optimum. The popped edges are checked in batches (the next
  entries of the queue with them), which costs one GEOS call per batch. A* with a consistent
  heuristic over exactly the free edges returns the exact shortest path. An expanded
  vertex's queue entries enter the queue as one sorted run, one entry at a time, since most
  of them are never popped.
* :meth:`VisibilityGraph.check_all` decides every candidate (map preprocessing, when the
  candidates are few).

Edges from the start and to the goal are per query: candidates towards vertices of the same
region, tangent at the vertex end, checked the same way.
"""
from __future__ import annotations

import heapq

import numpy as np
from shapely.geometry.polygon import orient

from .errors import NoValidPathError, format_point
from .termination import Checkpoint, no_checkpoint, polled_blocks
from .world import World


#: Candidate edges checked per GEOS call: A*'s popped edge and the queue's next ones.
_CHECK_BATCH = 64

#: Vertex pairs examined per block when listing candidates: small enough that a block's
#: temporaries stay in cache.
_PAIRS_PER_BLOCK = 32_768

#: Vertices up to which a graph lists every candidate pair when it is built (vectorised over
#: all pairs, O(V²) time and memory up front); beyond, each vertex's candidates are listed
#: when A* first expands it, O(V) per expanded vertex.
_LIST_ALL_UP_TO = 4000

#: Edge states.
_UNKNOWN, _FREE, _BLOCKED = 0, 1, -1


def reflex_vertices(world: World) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vertices of the free-space boundary where a shortest path can bend.

    Returns (vertices (V, 2), previous (V, 2), next (V, 2), region (V,) int) with every ring
    oriented so that free space lies on its left; a vertex qualifies when the boundary turns
    right there. ``region`` is the connected region (:attr:`World.regions`) of the vertex.
    The points where the free space touches itself (:attr:`World.pinches`: two of its
    polygons, or two rings of one, meeting at a point) come last, with themselves as both
    neighbours: every edge then passes :func:`tangent` there, since a path may bend through
    such a point whichever way it crosses.
    """
    verts, prevs, nexts, regions = [], [], [], []
    for index, component in enumerate(world.components):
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
            regions.append(np.full(int(sel.sum()), world.regions[index]))
    pinches = world.pinches
    verts.append(pinches), prevs.append(pinches), nexts.append(pinches)
    regions.append(world.region_of(pinches))
    return (np.concatenate(verts), np.concatenate(prevs), np.concatenate(nexts),
            np.concatenate(regions).astype(np.int64))


def crosses(a: np.ndarray, b: np.ndarray, barriers: np.ndarray) -> np.ndarray:
    """Whether each segment a[i] → b[i] ((N, 2) each) meets any of the barrier segments
    (Q, 2, 2), touching included: (N,) bool."""
    if len(barriers) == 0 or len(a) == 0:
        return np.zeros(len(a), bool)
    c, d = barriers[None, :, 0], barriers[None, :, 1]                 # (1, Q, 2)
    p, q = a[:, None], b[:, None]                                     # (N, 1, 2)

    def orient(o, x, y):
        return ((x[..., 0] - o[..., 0]) * (y[..., 1] - o[..., 1])
                - (x[..., 1] - o[..., 1]) * (y[..., 0] - o[..., 0]))
    meet = ((orient(p, q, c) * orient(p, q, d) <= 0) & (orient(c, d, p) * orient(c, d, q) <= 0))
    return meet.any(axis=1)


def tangent(end: np.ndarray, other: np.ndarray, prev: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """Whether the edge end → other leaves the reflex vertex ``end`` without entering the
    obstacle locally: both boundary neighbours of ``end`` lie on one side of the edge's line.
    All arguments (N, 2) -> (N,) bool."""
    (dx, dy), (px, py), (nx, ny) = (other - end).T, (prev - end).T, (nxt - end).T
    return _tangent_xy(dx, dy, px, py, nx, ny)


def _tangent_xy(dx, dy, px, py, nx, ny) -> np.ndarray:
    """:func:`tangent` on components: edge direction (dx, dy), offsets (px, py) and (nx, ny)
    of the vertex's two boundary neighbours. Reversing the direction flips both sides, so the
    same test holds at the edge's other end with its own neighbours."""
    return (dx * py - dy * px) * (dx * ny - dy * nx) >= 0


def tangent_pairs(verts: np.ndarray, prevs: np.ndarray, nexts: np.ndarray,
                  region: np.ndarray | None = None, checkpoint: Checkpoint = no_checkpoint):
    """Vertex pairs (i < j) of one region whose segment is tangent at both ends
    (:func:`tangent`), the only ones a shortest path can use, in blocks of rows: yields
    (i (P,), j (P,)) int64 arrays.

    verts, prevs, nexts (V, 2): reflex vertices and their boundary neighbours; region (V,)
    their regions (None: one region). Per block of rows the tangency at i is tested on all
    columns at once by broadcasting; the tangency at j only for the pairs that passed.
    """
    n = len(verts)
    px, py = (prevs - verts).T
    nx, ny = (nexts - verts).T
    vx, vy = verts.T
    columns = np.arange(n)
    rows_per_block = max(1, _PAIRS_PER_BLOCK // max(n, 1))
    for first in range(0, n, rows_per_block):
        checkpoint()
        block = columns[first:first + rows_per_block]
        dx = vx[None, :] - vx[block, None]                 # (rows, V): edge i -> j
        dy = vy[None, :] - vy[block, None]
        at_i = _tangent_xy(dx, dy, px[block, None], py[block, None], nx[block, None],
                           ny[block, None])
        at_i &= columns[None, :] > block[:, None]
        if region is not None:
            at_i &= region[None, :] == region[block, None]
        r, j = np.nonzero(at_i)
        at_j = _tangent_xy(dx[r, j], dy[r, j], px[j], py[j], nx[j], ny[j])
        yield block[r[at_j]], j[at_j]


class VisibilityGraph:
    """The candidate edges of a world's reduced visibility graph, checked lazily (module
    docstring). Build it with :meth:`of` (cached per world).

    Attributes:
        vertices, prevs, nexts: (V, 2) reflex vertices and their boundary neighbours.
        region: (V,) int, each vertex's connected region.
        edge_i, edge_j: (E,) int, the candidate edges listed so far (i < j when all are
            listed up front; else u → v in the order listed).
        status: (E,) int8, 0 not checked yet, 1 free, −1 blocked.
        listed_all: whether every candidate was listed when the graph was built (at most
            :data:`_LIST_ALL_UP_TO` vertices; ``list_all`` overrides); else a vertex's
            candidates are listed when it is first expanded (:meth:`candidates`).
    """

    def __init__(self, world: World, checkpoint: Checkpoint = no_checkpoint,
                 list_all: bool | None = None):
        self.world = world
        self.vertices, self.prevs, self.nexts, self.region = reflex_vertices(world)
        n = len(self.vertices)
        #: Whether every candidate was listed up front (else per vertex, when A* expands it).
        self.listed_all = n <= _LIST_ALL_UP_TO if list_all is None else list_all
        if self.listed_all:
            blocks = list(tangent_pairs(self.vertices, self.prevs, self.nexts, self.region,
                                        checkpoint))
            empty = np.empty(0, np.int64)
            self.edge_i = np.concatenate([i for i, _ in blocks]) if blocks else empty
            self.edge_j = np.concatenate([j for _, j in blocks]) if blocks else empty
            self.status = np.zeros(len(self.edge_i), np.int8)
            d = self.vertices[self.edge_j] - self.vertices[self.edge_i]
            self.length = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
            # Both directions of every edge, grouped by their first vertex.
            source = np.concatenate([self.edge_i, self.edge_j])
            order = np.argsort(source, kind="stable")
            self.neighbour = np.concatenate([self.edge_j, self.edge_i])[order]
            self.edge_of = np.concatenate([np.arange(len(self.edge_i))] * 2)[order]
            self.indptr = np.searchsorted(source[order], np.arange(n + 1))
        else:
            self.edge_i = self.edge_j = np.empty(0, np.int64)
            self.status = np.zeros(0, np.int8)
            self.length = np.zeros(0)
            self._count = 0
            # Per region: its vertices and their coordinates and neighbour offsets, as
            # separate contiguous arrays (listing a vertex's candidates scans its region).
            offsets_p, offsets_n = self.prevs - self.vertices, self.nexts - self.vertices
            self._members = {}
            for r in np.unique(self.region).tolist():
                m = np.flatnonzero(self.region == r)
                self._members[r] = (m, tuple(np.ascontiguousarray(a) for a in (
                    self.vertices[m, 0], self.vertices[m, 1], offsets_p[m, 0], offsets_p[m, 1],
                    offsets_n[m, 0], offsets_n[m, 1])))
            self._listed: list[tuple[np.ndarray, np.ndarray] | None] = [None] * n

    def candidates(self, u: int) -> tuple[np.ndarray, np.ndarray]:
        """The candidate edges of vertex u: (neighbour vertices (k,), edge ids (k,))."""
        if self.listed_all:
            lo, hi = self.indptr[u], self.indptr[u + 1]
            return self.neighbour[lo:hi], self.edge_of[lo:hi]
        if self._listed[u] is None:
            self._listed[u] = self._list(u)
        return self._listed[u]

    def _list(self, u: int) -> tuple[np.ndarray, np.ndarray]:
        """List u's candidates (tangent at both ends, same region) as new edges u → v. An
        edge is only ever checked from the vertex A* expands first, so the reverse edge,
        listed later with the other vertex, needs no link to it."""
        members, (vx, vy, px, py, nx, ny) = self._members[int(self.region[u])]
        k = int(np.searchsorted(members, u))
        x, y = vx[k], vy[k]
        dx, dy = vx - x, vy - y
        ok = _tangent_xy(dx, dy, px[k], py[k], nx[k], ny[k])
        ok[k] = False
        ok[ok] = _tangent_xy(-dx[ok], -dy[ok], px[ok], py[ok], nx[ok], ny[ok])
        v = members[ok]
        first, count = self._count, len(v)
        if first + count > len(self.status):               # grow by doubling
            size = max(2 * len(self.status), first + count, 1024)
            for name, dtype in (("edge_i", np.int64), ("edge_j", np.int64),
                                ("status", np.int8), ("length", float)):
                grown = np.zeros(size, dtype)
                grown[:first] = getattr(self, name)[:first]
                setattr(self, name, grown)
        ids = np.arange(first, first + count)
        d = self.vertices[v] - self.vertices[u]
        self.edge_i[ids], self.edge_j[ids] = u, v
        self.length[ids] = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        self._count += count
        return v, ids

    @classmethod
    def of(cls, world: World, checkpoint: Checkpoint = no_checkpoint) -> "VisibilityGraph":
        """The world's graph (built on first use, then kept in its cache)."""
        return world.cached("visibility_graph", lambda: cls(world, checkpoint))

    def __len__(self) -> int:
        return len(self.edge_i) if self.listed_all else self._count

    def check(self, edges: np.ndarray, checkpoint: Checkpoint = no_checkpoint) -> None:
        """Decide the given candidate edges that are not decided yet (in place)."""
        edges = edges[self.status[edges] == _UNKNOWN]
        for part in polled_blocks(len(edges), 4096, checkpoint):
            block = edges[part]
            free = self.world.chords_free(self.vertices[self.edge_i[block]],
                                          self.vertices[self.edge_j[block]])
            self.status[block] = np.where(free, _FREE, _BLOCKED)

    def check_all(self, checkpoint: Checkpoint = no_checkpoint) -> None:
        """Decide every candidate edge listed so far (with ``listed_all``: the complete
        visibility graph)."""
        self.check(np.arange(len(self)), checkpoint)

    def shortest_path(self, start: np.ndarray, goal: np.ndarray,
                      checkpoint: Checkpoint = no_checkpoint,
                      barriers: np.ndarray | None = None) -> np.ndarray:
        """Exact Euclidean shortest collision-free path, (N, 2) float64, start and goal
        included. ``barriers`` (Q, 2, 2): segments the path must not touch (per query: the
        map's edge states stay valid without them); exact only for barriers whose both ends
        lie on the free space's boundary or just beyond it (as
        :func:`~.route_barriers.barrier_across` builds them), since the graph bends at the
        boundary's corners only, never round a barrier's end.

        Raises:
            NoValidPathError: no free route joins start and goal.
        """
        world = self.world
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        barriers = np.empty((0, 2, 2)) if barriers is None else np.asarray(barriers, float)
        if (not crosses(start[None], goal[None], barriers)[0]
                and world.segments_free(start[None], goal[None])[0]):
            return np.vstack([start, goal])
        search = _Search(self, start, goal, checkpoint, barriers)
        route = search.run()
        if route is None:
            raise NoValidPathError(
                f"no valid path from start {format_point(start)} to goal {format_point(goal)}")
        return np.vstack([start, self.vertices[route], goal])


def _push_run(queue: list, u: int, f: list, g: list, v: list, e: list) -> None:
    """Queue vertex u's edge entries (f[i], g[i], v[i], u, 0, e[i]), given in queue order, as
    one run: only its first entry is in the queue, carrying the run and its position, and
    :func:`_pop` queues the next one when it pops it (a k-way merge). Entries leave the queue
    in the order they would if all had been queued at once; most are never popped before the
    search ends. Entries are unique, so the carried run is never compared."""
    heapq.heappush(queue, (f[0], g[0], v[0], u, 0, e[0], (f, g, v, e), 0))


def _pop(queue: list) -> tuple:
    """Pop the queue's first entry as (f, g, vertex, parent, kind, edge), queuing its run's
    next entry (:func:`_push_run`) first."""
    entry = heapq.heappop(queue)
    if len(entry) == 6:
        return entry
    f, g, v, u, kind, e, run, i = entry
    i += 1
    if i < len(run[0]):
        heapq.heappush(queue, (run[0][i], run[1][i], run[2][i], u, 0, run[3][i], run, i))
    return f, g, v, u, kind, e


class _Search:
    """One lazy A* query of a :class:`VisibilityGraph` (its state lives here, not in the
    graph, which only accumulates edge states)."""

    def __init__(self, graph: VisibilityGraph, start: np.ndarray, goal: np.ndarray,
                 checkpoint: Checkpoint, barriers: np.ndarray):
        self.graph = graph
        self.checkpoint = checkpoint
        self.start, self.goal = start, goal
        self.barriers = barriers
        world, verts = graph.world, graph.vertices
        regions = set(world.region_of(np.array([start, goal])).tolist())
        near = np.flatnonzero(np.isin(graph.region, list(regions)))
        # Candidate edges from the start and to the goal: tangent at the vertex end.
        self.from_start = near[tangent(verts[near], np.broadcast_to(start, (len(near), 2)),
                                       graph.prevs[near], graph.nexts[near])]
        to_goal = near[tangent(verts[near], np.broadcast_to(goal, (len(near), 2)),
                               graph.prevs[near], graph.nexts[near])]
        if len(barriers):
            self.from_start = self.from_start[~crosses(
                np.broadcast_to(start, (len(self.from_start), 2)), verts[self.from_start], barriers)]
            to_goal = to_goal[~crosses(verts[to_goal], np.broadcast_to(goal, (len(to_goal), 2)),
                                       barriers)]
        # Which vertices see the goal: decided lazily too, per query.
        self.goal_state = np.zeros(len(verts), np.int8)          # 0: not a candidate
        self.goal_state[to_goal] = 2                             # 2: candidate, unchecked
        self.start_state = np.zeros(len(verts), np.int8)
        self.start_state[self.from_start] = 2
        d = verts - goal
        self.heuristic = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])

    def run(self) -> list[int] | None:
        graph, verts = self.graph, self.graph.vertices
        n = len(verts)
        # The best g of each vertex (n: the goal) over the queue's entries whose edge is known
        # to be free: an entry that cannot beat it is not queued. Entries through unchecked
        # edges cannot prune each other (the better one may turn out blocked).
        best = np.full(n + 1, np.inf)
        parent = np.full(n + 1, -2, np.int64)  # -1: the start
        closed = np.zeros(n + 1, bool)
        # Queue entries: (f, g, vertex or n (goal), parent (-1 start), kind, edge id):
        # kind 0 vertex edge, 1 start edge, 2 goal edge.
        queue: list[tuple] = []
        d = verts[self.from_start] - self.start
        g0 = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        queue = [(g + h, g, v, -1, 1, -1) for v, g, h in
                 zip(self.from_start.tolist(), g0.tolist(), self.heuristic[self.from_start].tolist())]
        heapq.heapify(queue)
        while queue:
            entry = _pop(queue)
            f, g, v, u, kind, edge = entry
            if closed[v]:
                continue
            if not self._free(entry, queue, closed, best):
                continue
            closed[v] = True
            parent[v] = u
            if v == n:
                return self._route(parent, n)
            self.checkpoint()
            self._expand(v, g, best, closed, queue)
        return None

    def _free(self, entry, queue, closed, best) -> bool:
        """Whether the popped entry's edge is free, checking it (with the queue's next
        unchecked entries, in one batch) if it has not been decided yet."""
        if self._state(entry) != _UNKNOWN:
            return self._state(entry) == _FREE
        batch = [entry]
        held = []
        while queue and len(batch) < _CHECK_BATCH and len(held) < 2 * _CHECK_BATCH:
            other = _pop(queue)
            held.append(other)
            if not closed[other[2]] and self._state(other) == _UNKNOWN:
                batch.append(other)
        self._decide(batch)
        for other in held:
            if self._state(other) == _FREE:         # a real path of cost g to its vertex
                best[other[2]] = min(best[other[2]], other[1])
            if self._state(other) != _BLOCKED:
                heapq.heappush(queue, other)
        return self._state(entry) == _FREE

    def _state(self, entry) -> int:
        _, _, v, u, kind, edge = entry
        if kind == 0:
            return int(self.graph.status[edge])
        table, vertex = (self.start_state, v) if kind == 1 else (self.goal_state, u)
        value = table[vertex]
        return _UNKNOWN if value == 2 else int(value)

    def _decide(self, batch) -> None:
        graph, verts = self.graph, self.graph.vertices
        a, b, where = [], [], []
        for _, _, v, u, kind, edge in batch:
            if kind == 0:
                a.append(verts[u]), b.append(verts[v])
            elif kind == 1:
                a.append(self.start), b.append(verts[v])
            else:
                a.append(verts[u]), b.append(self.goal)
            where.append((kind, edge, v, u))
        free = graph.world.chords_free(np.array(a), np.array(b))
        for (kind, edge, v, u), ok in zip(where, free.tolist()):
            state = _FREE if ok else _BLOCKED
            if kind == 0:
                graph.status[edge] = state
            elif kind == 1:
                self.start_state[v] = state
            else:
                self.goal_state[u] = state

    def _expand(self, u: int, g: float, best: np.ndarray, closed: np.ndarray, queue) -> None:
        graph = self.graph
        n = len(graph.vertices)
        neighbours, edges = graph.candidates(u)
        state = graph.status[edges]
        keep = (state != _BLOCKED) & ~closed[neighbours]
        if len(self.barriers):
            keep &= ~crosses(np.broadcast_to(graph.vertices[u], (len(edges), 2)),
                             graph.vertices[neighbours], self.barriers)
        edges, neighbours, state = edges[keep], neighbours[keep], state[keep]
        g_new = g + graph.length[edges]
        keep = g_new < best[neighbours]
        edges, neighbours, g_new = edges[keep], neighbours[keep], g_new[keep]
        known = state[keep] == _FREE               # a real path of cost g_new to its vertex
        best[neighbours[known]] = g_new[known]     # (each neighbour once)
        if len(edges):
            # The entries (f, g, v, u, 0, e) of u, in queue order, enter the queue one at a
            # time (_pop): most are never popped before the search ends.
            f = g_new + self.heuristic[neighbours]
            order = np.lexsort((edges, neighbours, g_new, f))
            _push_run(queue, u, f[order].tolist(), g_new[order].tolist(),
                      neighbours[order].tolist(), edges[order].tolist())
        if self.goal_state[u] not in (0, _BLOCKED):
            d = graph.vertices[u] - self.goal
            gg = g + float(np.sqrt(d[0] * d[0] + d[1] * d[1]))
            if gg < best[n]:
                if self.goal_state[u] == _FREE:
                    best[n] = gg
                heapq.heappush(queue, (gg, gg, n, u, 2, -1))

    @staticmethod
    def _route(parent: np.ndarray, goal: int) -> list[int]:
        """The vertices between start and goal, in order."""
        route = []
        v = int(parent[goal])
        while v >= 0:
            route.append(v)
            v = int(parent[v])
        return route[::-1]
