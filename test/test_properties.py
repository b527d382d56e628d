"""Property tests over random maps (hypothesis) and oracle tests of the seeding step."""
import heapq
import itertools

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings, strategies as st

from moea_planner.core import (NoValidPathError, PlannerConfig, PlannerError, evaluate_path,
                               nondominated_mask, plan, safest_path, shortest_path)
from moea_planner.core import World, visibility
from moea_planner.core.seeding import widest_path

from core_worlds import independent_clearance, independent_path_free, random_world

FAST = PlannerConfig(population_size=16, generations=6, repository_size=40)


def _slow_shortest_length(world, start, goal):
    """Oracle: Dijkstra over every vertex of every obstacle and the border, each edge checked
    against each obstacle separately."""
    nodes = [tuple(start), tuple(goal)]
    for geom in list(world.obstacles) + [world.border]:
        for poly in getattr(geom, "geoms", [geom]):
            for ring in [poly.exterior, *poly.interiors]:
                nodes.extend(map(tuple, np.asarray(ring.coords)[:-1]))
    nodes = list(dict.fromkeys(nodes))
    adj = {k: [] for k in range(len(nodes))}
    for i, j in itertools.combinations(range(len(nodes)), 2):
        seg = np.array([nodes[i], nodes[j]])
        if independent_path_free(world, seg):
            d = float(np.hypot(*(seg[1] - seg[0])))
            adj[i].append((j, d))
            adj[j].append((i, d))
    dist = {0: 0.0}
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if u == 1:
            return d
        if d > dist.get(u, np.inf):
            continue
        for v, w in adj[u]:
            if d + w < dist.get(v, np.inf):
                dist[v] = d + w
                heapq.heappush(heap, (d + w, v))
    return np.inf


@pytest.mark.parametrize("seed", range(6))
def test_shortest_path_matches_brute_force_visibility_graph(seed):
    rng = np.random.default_rng(seed)
    world = random_world(rng, 6, size=10.0)
    start, goal = np.array([0.3, 0.3]), np.array([9.7, 9.7])
    if not world.is_free(np.array([start, goal])).all():
        pytest.skip("random obstacles cover an endpoint")
    expected = _slow_shortest_length(world, start, goal)
    try:
        path = shortest_path(world, start, goal)
    except NoValidPathError:
        assert expected == np.inf
        return
    assert independent_path_free(world, path)
    assert evaluate_path(world, path)[0] == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("batch, listed_up_front", [(1, True), (visibility._CHECK_BATCH, True),
                                                    (visibility._CHECK_BATCH, False)])
@pytest.mark.parametrize("seed", range(8))
def test_lazy_a_star_equals_the_complete_visibility_graph(seed, batch, listed_up_front, monkeypatch):
    """Lazy A* (edges checked when popped, in batches) finds the same path as A* over the
    completely checked graph, on random maps and on their eroded free space, and agrees when
    there is none."""
    monkeypatch.setattr(visibility, "_CHECK_BATCH", batch)
    if not listed_up_front:          # candidates listed per vertex as A* expands it
        monkeypatch.setattr(visibility, "_LIST_ALL_UP_TO", 0)
    rng = np.random.default_rng(200 + seed)
    world = random_world(rng, 10, size=10.0)
    start, goal = np.array([0.3, 0.3]), np.array([9.7, 9.7])
    if not world.is_free(np.array([start, goal])).all():
        pytest.skip("random obstacles cover an endpoint")
    eroded = world.free.buffer(-0.1, quad_segs=4)
    worlds = [world] + [World(part) for part in getattr(eroded, "geoms", [eroded])
                        if part.intersects(shapely.Point(start)) and part.intersects(shapely.Point(goal))]
    for w in worlds:
        complete = visibility.VisibilityGraph(w, list_all=True)
        complete.check_all()
        try:
            full = complete.shortest_path(start, goal)
        except NoValidPathError:
            with pytest.raises(NoValidPathError):
                shortest_path(World(w.free), start, goal)
            continue
        assert np.array_equal(shortest_path(World(w.free), start, goal), full)


def test_lazy_a_star_checks_few_edges_and_remembers_them(monkeypatch):
    world = random_world(np.random.default_rng(213), 10, size=10.0)
    start, goal = np.array([0.3, 0.3]), np.array([9.7, 9.7])
    checked = []
    original = World.chords_free
    monkeypatch.setattr(World, "chords_free", lambda self, a, b: checked.append(len(a)) or original(self, a, b))
    graph = visibility.VisibilityGraph.of(world)
    first = graph.shortest_path(start, goal)
    vertex_edges = int((graph.status != 0).sum())
    assert 0 < vertex_edges < len(graph) / 2            # most candidates never checked
    before = len(checked)
    assert np.array_equal(graph.shortest_path(start, goal), first)
    assert int((graph.status != 0).sum()) == vertex_edges   # the map's edges: known already
    assert sum(checked[before:]) <= sum(checked[:before])


def test_queued_runs_leave_the_queue_in_the_order_of_single_entries():
    """Runs of sorted entries (one per expanded vertex) and single entries, with ties in f and
    g, popped while more are queued: the same order as queuing every entry on its own."""
    import heapq

    rng = np.random.default_rng(11)
    merged, single, popped, expected = [], [], [], []
    for u in range(60):
        k = int(rng.integers(1, 12))
        f = rng.integers(0, 6, k).astype(float)          # many ties
        g = rng.integers(0, 3, k).astype(float)
        v = rng.choice(500, k, replace=False)
        e = u * 100 + np.arange(k)
        order = np.lexsort((e, v, g, f))
        visibility._push_run(merged, u, f[order].tolist(), g[order].tolist(),
                             v[order].tolist(), e[order].tolist())
        for i in order.tolist():
            heapq.heappush(single, (f[i], g[i], int(v[i]), u, 0, int(e[i])))
        goal_entry = (float(rng.integers(0, 6)), 0.0, 500, u, 2, -1)
        heapq.heappush(merged, goal_entry), heapq.heappush(single, goal_entry)
        for _ in range(int(rng.integers(0, 8))):
            if single:
                popped.append(visibility._pop(merged)), expected.append(heapq.heappop(single))
    while single:
        popped.append(visibility._pop(merged)), expected.append(heapq.heappop(single))
    assert not merged and popped == expected


def test_tangent_pairs_in_any_block_size_equal_the_pairwise_test(monkeypatch):
    rng = np.random.default_rng(7)
    world = random_world(rng, 12, size=10.0)
    verts, prevs, nexts, region = visibility.reflex_vertices(world)
    i, j = np.triu_indices(len(verts), 1)
    both = visibility.tangent(verts[i], verts[j], prevs[i], nexts[i]) & \
        visibility.tangent(verts[j], verts[i], prevs[j], nexts[j]) & (region[i] == region[j])
    expected = set(zip(i[both].tolist(), j[both].tolist()))
    assert 0 < len(expected) < len(i)
    for block in (1, 7, 10_000_000):
        monkeypatch.setattr(visibility, "_PAIRS_PER_BLOCK", block)
        pairs = [(a, b) for bi, bj in visibility.tangent_pairs(verts, prevs, nexts, region)
                 for a, b in zip(bi.tolist(), bj.tolist())]
        assert len(pairs) == len(expected) and set(pairs) == expected


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("seeder", [safest_path, widest_path], ids=["grid", "widest"])
def test_safety_seeds_are_feasible_on_random_maps(seeder, seed):
    rng = np.random.default_rng(100 + seed)
    world = random_world(rng, 6, size=10.0)
    start, goal = np.array([0.5, 0.5]), np.array([9.5, 9.5])
    if not world.is_free(np.array([start, goal])).all():
        pytest.skip("random obstacles cover an endpoint")
    try:
        path = seeder(world, start, goal)
    except NoValidPathError:
        return
    if path is None:            # the grid seed gives up beyond its finest grid
        return
    assert independent_path_free(world, path)
    assert path[0].tolist() == start.tolist() and path[-1].tolist() == goal.tolist()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), n_obstacles=st.integers(0, 12),
       robot_radius=st.sampled_from([0.0, 0.0, 0.15]))
def test_every_returned_path_is_feasible_exact_and_nondominated(seed, n_obstacles, robot_radius):
    rng = np.random.default_rng(seed)
    world = random_world(rng, n_obstacles, size=10.0)
    if robot_radius:
        from moea_planner.core import World
        world = World(world.original_border, world.original_obstacles, robot_radius=robot_radius)
    start, goal = rng.uniform(0.5, 9.5, 2), rng.uniform(0.5, 9.5, 2)
    try:
        result = plan(world, start, goal, FAST, rng=seed)
    except PlannerError:
        # Only endpoint and no-path errors are legitimate here; check they are right.
        free = world.is_free(np.array([start, goal]))
        assert not free.all() or not any(
            shapely.intersects_xy(c, *start) and shapely.intersects_xy(c, *goal) for c in world.components)
        return
    assert nondominated_mask(result.objectives).all()
    for path, obj in zip(result.paths, result.objectives):
        assert np.array_equal(path[0], start) and np.array_equal(path[-1], goal)
        assert independent_path_free(world, path)
        assert obj == pytest.approx(evaluate_path(world, path), rel=1e-6, abs=1e-12)
        assert -obj[1] == pytest.approx(independent_clearance(world, path), rel=1e-6, abs=1e-9)


def test_widest_path_keeps_the_gap_half_width():
    from moea_planner.core import World
    from moea_planner.core.seeding import clearance_bottleneck
    walls = [[[4, 0], [6, 0], [6, 4], [4, 4]], [[4, 6], [6, 6], [6, 10], [4, 10]]]
    world = World.from_coordinates(walls, bounds=[0, 0, 10, 10])
    start, goal = np.array([2.0, 5.0]), np.array([8.0, 3.0])
    c, region = clearance_bottleneck(world, start, goal, rel_tol=1e-6, quad_segs=32)
    assert c == pytest.approx(1.0, rel=1e-5)        # half of the 2-wide gap
    path = widest_path(world, start, goal)
    assert independent_path_free(world, path)
    assert 0.975 <= independent_clearance(world, path) <= 1.0 + 1e-9
