"""Contracts of the six refiner operators (§4.2–4.7) and of splice."""
import numpy as np
import pytest

from moea_planner.core import OPERATOR_NAMES, PlannerConfig, World, plan
from moea_planner.core import operators
from moea_planner.core.batch import PathBatch, evaluate, settle_safety, splice

from core_worlds import independent_path_free, random_world, square_world, u_world


def _population(world, rng, size=30):
    """Feasible paths with several rotation points, built from MOEA output."""
    result = plan(world, (1, 1), (9, 9), PlannerConfig(population_size=20, generations=5), rng=rng)
    paths = result.paths
    batch = PathBatch.from_paths([paths[k % len(paths)] for k in range(size)])
    assert evaluate(world, batch).all()
    return batch


def _endpoints_fixed(parents, children):
    rows = np.arange(len(parents))
    assert np.array_equal(children.points[:, 0], parents.points[:, 0])
    assert np.array_equal(children.points[rows, children.counts - 1],
                          parents.points[rows, parents.counts - 1])


def _operator(name, world):
    """The planner's operator object called ``name``, with the paper's settings."""
    ops = operators.paper_operators(PlannerConfig(), operators.SafetyGrid(world, 400))
    return next(op for op in ops if op.name == name)


def _copy(batch):
    return PathBatch(batch.points.copy(), batch.counts.copy(), batch.segments.copy(),
                     batch.objectives.copy())


def test_paper_operators_come_in_section_4_1_order_with_the_config_probabilities():
    config = PlannerConfig(p_safety=0.1, p_shortest=0.2, p_mutation=0.3, p_smoothness=0.4,
                           p_shortness=0.6, p_position_update=0.7)
    ops = operators.paper_operators(config, operators.SafetyGrid(square_world(), 40))
    assert tuple(op.name for op in ops) == OPERATOR_NAMES
    assert [op.probability for op in ops] == list(config.operator_probabilities())
    assert [op.replaces_parent for op in ops] == [False] * 5 + [True]


@pytest.mark.parametrize("name", OPERATOR_NAMES)
def test_operator_keeps_start_and_goal_and_leaves_its_parents_alone(name):
    world = square_world()
    rng = np.random.default_rng(3)
    op = _operator(name, world)
    parents = _population(world, rng)
    parents = parents.take(np.nonzero(op.applicable(parents))[0])
    before = _copy(parents)
    offspring = op.refine(world, parents, rng)
    children = offspring.children
    assert len(children) == len(parents)
    _endpoints_fixed(parents, children)
    for field in ("points", "counts", "segments", "objectives"):
        assert np.array_equal(getattr(parents, field), getattr(before, field), equal_nan=True)
    if offspring.parent_segments is not None:     # what it learnt: tighter clearance bounds
        learnt, old = offspring.parent_segments, before.segments
        known = ~np.isnan(old[..., 0])
        assert (learnt[..., 0][known] >= old[..., 0][known]).all()
        assert (learnt[..., 1][known] <= old[..., 1][known]).all()
        exact = known & (old[..., 0] == old[..., 1])
        assert np.array_equal(learnt[exact], old[exact], equal_nan=True)
    evaluate(world, children)
    assert (children.counts >= 2).all()


def test_shortest_never_breaks_feasibility_and_never_lengthens():
    rng = np.random.default_rng(0)
    for trial in range(5):
        world = random_world(rng, 8, size=10.0)
        try:
            result = plan(world, (0.2, 0.2), (9.8, 9.8), PlannerConfig(population_size=20, generations=3), rng=rng)
        except Exception:   # start/goal may be occupied in a random world
            continue
        parents = PathBatch.from_paths(result.paths)
        evaluate(world, parents)
        children = operators.shortest(world, parents, rng)
        assert evaluate(world, children).all()
        assert (children.objectives[:, 0] <= parents.objectives[:, 0] + 1e-9).all()
        for k in range(len(children)):
            assert independent_path_free(world, children.path(k))


def test_shortest_removes_every_detour_point_it_can():
    world = square_world()
    detour = np.array([[1, 1], [1, 5], [1, 9], [5, 9], [9, 9]], float)
    children = operators.shortest(world, PathBatch.from_paths([detour]), np.random.default_rng(0))
    assert children.path(0).tolist() == [[1, 1], [9, 9]] or world.path_free(children.path(0))
    straight_blocked = np.array([[2, 5], [3, 8], [8, 8], [8, 5]], float)
    out = operators.shortest(world, PathBatch.from_paths([straight_blocked]), np.random.default_rng(0))
    assert world.path_free(out.path(0)) and len(out.path(0)) <= 4


def test_mutation_and_shortness_change_exactly_one_rotation_point():
    world = square_world()
    path = np.array([[1, 1], [1, 9], [5, 9.5], [9, 9]], float)
    parents = PathBatch.from_paths([path] * 10)
    evaluate(world, parents)
    rng = np.random.default_rng(1)
    mutated = operators.mutation(world, parents, rng)
    changed = (mutated.points != parents.points).any(axis=2).sum(axis=1)
    assert (changed == 1).all() and world.is_free(mutated.points.reshape(-1, 2)).all()
    shorter = operators.shortness(world, parents, rng)
    assert (shorter.counts == 3).all()


def _cross(u, v):
    return u[0] * v[1] - u[1] * v[0]


def test_smoothness_replaces_the_sharpest_turn_by_two_points_on_its_segments():
    world = square_world()
    path = np.array([[1, 1], [2, 1.5], [2, 9], [9, 9]], float)
    parents = PathBatch.from_paths([path])
    child = operators.smoothness(world, parents, np.random.default_rng(2)).path(0)
    assert len(child) == 5
    angles = [np.degrees(np.arctan2(abs(_cross(b - a, c - b)), np.dot(b - a, c - b)))
              for a, b, c in zip(path[:-2], path[1:-1], path[2:])]
    k = int(np.argmax(angles)) + 1
    a, b = child[k], child[k + 1]
    # a lies on segment (k-1, k), b on (k, k+1).
    for p, (u, v) in ((a, (path[k - 1], path[k])), (b, (path[k], path[k + 1]))):
        assert abs(_cross(v - u, p - u)) < 1e-9
        t = np.dot(p - u, v - u) / np.dot(v - u, v - u)
        assert 0 <= t <= 1


def test_position_update_respects_velocity_bound_and_feasibility():
    world = square_world()
    rng = np.random.default_rng(5)
    parents = _population(world, rng, 40)
    parents = parents.take(np.nonzero(parents.counts > 2)[0])
    children = operators.position_update(world, parents, rng, 0.01, 20)
    assert np.array_equal(children.counts, parents.counts)
    step = np.abs(children.points - parents.points)
    assert (step <= 0.01 * 10 + 1e-12).all()
    assert evaluate(world, children).all()


def test_safety_grid_best_neighbour_matches_brute_force_and_its_cache():
    world = square_world()
    grid = operators.SafetyGrid(world, 40)
    rng = np.random.default_rng(5)
    points = np.vstack([rng.uniform(0, 10, (200, 2)), [[0, 0], [10, 10], [0, 9.99], [5, 5]]])
    size = 10 / 40
    cell = np.minimum(np.floor(points / size), 39).astype(int)
    expected_xy, expected_clear = [], []
    for ix, iy in cell:
        best = None
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = ix + dx, iy + dy
                if (dx or dy) and 0 <= nx < 40 and 0 <= ny < 40:
                    centre = np.array([(nx + 0.5) * size, (ny + 0.5) * size])
                    clear = world.point_clearance(centre[None])[0]
                    if best is None or clear > best[1]:     # ties: the first in order
                        best = (centre, clear)
        expected_xy.append(best[0])
        expected_clear.append(best[1])
    for _ in range(2):                     # the second call answers from the per-cell cache
        xy, clear = grid.best_neighbour(points)
        assert np.allclose(xy, expected_xy, rtol=0, atol=1e-12)
        assert np.array_equal(clear, expected_clear)


def test_safety_operator_does_not_reduce_point_clearance_of_moved_points():
    world = square_world()
    path = np.array([[1, 5], [3.9, 7], [9, 5]], float)     # passes close to the obstacle corner
    parents = PathBatch.from_paths([path])
    evaluate(world, parents)
    child = _operator("safety", world).refine(world, parents, np.random.default_rng(0)).children
    evaluate(world, child)
    assert child.counts[0] >= 3
    assert -child.objectives[0, 1] >= -parents.objectives[0, 1] - 1e-12


def test_zero_probabilities_leave_the_population_alone():
    world = square_world()
    zero = dict(p_safety=0.0, p_shortest=0.0, p_mutation=0.0, p_smoothness=0.0, p_shortness=0.0,
                p_position_update=0.0)
    frozen = plan(world, (1, 1), (9, 9), PlannerConfig(generations=10, **zero), rng=4)
    initial = plan(world, (1, 1), (9, 9), PlannerConfig(generations=0 + 1, **zero), rng=4)
    assert frozen.evaluations == initial.evaluations        # nothing beyond the initial population
    assert np.array_equal(frozen.objectives, initial.objectives)


def test_splice_keeps_cache_for_untouched_segments_and_bounds_derived_ones():
    path = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]], float)
    batch = PathBatch.from_paths([path])
    batch.seg_clear[:] = batch.seg_upper[:] = [10, 11, 12, 13]
    moved = np.zeros((1, 5), bool)
    moved[0, 2] = True
    new_xy = batch.points.copy()
    new_xy[0, 2] = [2, 1]
    insert = np.zeros((1, 5), bool)
    insert[0, 3] = True
    ins_xy = np.zeros((1, 5, 2))
    ins_xy[0, 3] = [3.5, 1]
    out = splice(batch, moved=moved, new_xy=new_xy, insert_after=insert, insert_xy=ins_xy)
    assert out.path(0).tolist() == [[0, 0], [1, 0], [2, 1], [3, 0], [3.5, 1], [4, 0]]
    assert out.seg_clear[0, 0] == out.seg_upper[0, 0] == 10          # untouched: exact
    # Derived from original segments 1, 2, 3, 3: old clearance minus the farthest end's
    # distance (1) to the original segment.
    assert out.seg_clear[0, 1:5].tolist() == [10, 11, 12, 12]
    # Moved ends only: old value plus the larger end displacement; an inserted end: unbounded.
    assert out.seg_upper[0, 1:5].tolist() == [12, 13, np.inf, np.inf]
    assert np.isnan(out.seg_crit[0, 1:5]).all()
    insert_clear = np.full((1, 5), np.nan)
    insert_clear[0, 3] = 12.5                     # a known clearance of the inserted point caps both
    out = splice(batch, insert_after=insert, insert_xy=ins_xy, insert_clear=insert_clear)
    assert out.seg_upper[0, 3:5].tolist() == [12.5, 12.5]
    removed = np.zeros((1, 5), bool)
    removed[0, 1] = True
    out = splice(batch, removed=removed)
    assert out.path(0).tolist() == [[0, 0], [2, 0], [3, 0], [4, 0]]
    assert np.isnan(out.seg_clear[0, 0]) and out.seg_clear[0, 1:3].tolist() == [12, 13]
    # A move farther than the old clearance proves nothing: the segment is queried again.
    far = batch.points.copy()
    far[0, 2] = [2, 11.5]
    out = splice(batch, moved=moved, new_xy=far)
    assert np.isnan(out.seg_clear[0, 1]) and np.isnan(out.seg_upper[0, 1])
    assert out.seg_clear[0, 2] == 0.5                 # segment 2 (clearance 12) moved 11.5 away
    # No edit at all: an independent copy.
    out = splice(batch)
    assert np.array_equal(out.points, batch.points) and out.points is not batch.points
    assert np.array_equal(out.segments, batch.segments, equal_nan=True)
    # A zero-length segment is never accepted from bounds.
    onto = batch.points.copy()
    onto[0, 2] = [1, 0]
    out = splice(batch, moved=moved, new_xy=onto)
    assert np.isnan(out.seg_clear[0, 1])
    # Edits the caller proved free: what would have nothing cached is free, clearance in
    # [0, inf); bounds that could be derived stay; a zero-length segment stays unknown.
    out = splice(batch, removed=removed, proven_free=True)
    assert out.segments[0, 0, :2].tolist() == [0, np.inf] and out.seg_clear[0, 1:3].tolist() == [12, 13]
    out = splice(batch, moved=moved, new_xy=far, proven_free=True)
    assert out.segments[0, 1, :2].tolist() == [0, np.inf] and out.seg_clear[0, 2] == 0.5
    out = splice(batch, moved=moved, new_xy=onto, proven_free=True)
    assert np.isnan(out.seg_clear[0, 1])
    with pytest.raises(ValueError, match="moves only or removals only"):
        splice(batch, insert_after=insert, insert_xy=ins_xy, proven_free=True)


@pytest.mark.parametrize("name", ["shortest", "position_update"])
def test_segments_an_operator_marks_free_are_free(name):
    """shortest and the position update cache the segments they create as free without a
    Shapely query in evaluate: every such segment must pass an independent check."""
    world = u_world()
    parents = _population(world, np.random.default_rng(6), size=40)
    children = _operator(name, world).refine(world, parents, np.random.default_rng(7)).children
    marked = (children.seg_clear == 0) & (children.seg_upper == np.inf)
    rows, cols = np.nonzero(marked)
    assert len(rows) > 0
    a, b = children.points[rows, cols], children.points[rows, cols + 1]
    assert all(independent_path_free(world, np.array([p, q])) for p, q in zip(a, b))


def _bounded_batch(world, path, slack):
    """A one-row batch of ``path`` whose segments hold clearance ± slack instead of values."""
    exact = world.segment_clearance(path[:-1], path[1:])
    batch = PathBatch.from_paths([path])
    batch.seg_clear[0] = exact - slack
    batch.seg_upper[0] = exact + slack
    return batch, exact


def _count_clearance_queries(world, monkeypatch) -> list[int]:
    """Segments passed to the exact clearance query settling uses (it asks for the critical
    point too, which the safety operator then need not query again)."""
    calls = []
    original = world.critical_points

    def counting(a, b):
        calls.append(len(a))
        return original(a, b)
    monkeypatch.setattr(world, "critical_points", counting)
    return calls


def test_evaluate_is_exact_from_bounds_and_queries_only_possible_minima(monkeypatch):
    """evaluate must give the exact minimum clearance when the segments hold only bounds,
    querying only segments whose lower bound lies below the row's least upper bound."""
    world = World.from_coordinates([[[4, 4], [6, 4], [6, 6], [4, 6]]], bounds=[0, 0, 10, 10])
    path = np.array([[1, 1], [2, 8], [8, 8], [9, 2]], float)   # clearances 1, 2, 1
    slack = np.array([0.5, 0.1, 0.5])
    batch, exact = _bounded_batch(world, path, slack)
    calls = _count_clearance_queries(world, monkeypatch)
    assert evaluate(world, batch).all()
    assert batch.objectives[0, 1] == pytest.approx(-exact.min(), rel=1e-12)
    assert sum(calls) == 2           # the middle segment (>= 1.9) can never be the minimum
    assert batch.seg_upper[0, 1] > batch.seg_clear[0, 1]


def test_settle_safety_skips_rows_a_dominator_beats_at_their_best(monkeypatch):
    world = World.from_coordinates([[[4, 4], [6, 4], [6, 6], [4, 6]]], bounds=[0, 0, 10, 10])
    path = np.array([[1, 1], [2, 8], [8, 8], [9, 2]], float)
    slack = np.array([0.5, 0.1, 0.5])
    batch, exact = _bounded_batch(world, path, slack)
    assert evaluate(world, batch, exact_safety=False).all()
    assert batch.objectives[0, 1] == pytest.approx(-(exact - slack).min())  # pessimistic
    length, _, smooth = batch.objectives[0]
    calls = _count_clearance_queries(world, monkeypatch)
    # Shorter and smoother, and safer than this path's best case (-1.5): nothing is queried.
    settle_safety(world, batch, np.array([[length - 1, -1.6, smooth - 1]]))
    assert calls == [] and batch.objectives[0, 1] == pytest.approx(-0.5)
    # A dominator less safe than the exact value (-1) cannot rule the row out: settled exactly.
    settle_safety(world, batch, np.array([[length - 1, -0.9, smooth - 1]]))
    assert sum(calls) >= 1 and batch.objectives[0, 1] == pytest.approx(-exact.min(), rel=1e-12)


@pytest.mark.parametrize("edit", ["move", "remove", "move_insert", "split"])
def test_splice_fast_paths_equal_the_general_splice(edit):
    """splice's move-only, remove-only and move-and-insert paths, and split_points, must give
    exactly what the general splice gives."""
    from moea_planner.core.batch import _splice, split_points

    rng = np.random.default_rng(11)
    paths = [rng.uniform(0, 10, (n, 2)) for n in rng.integers(2, 9, 30)]
    batch = PathBatch.from_paths(paths)
    real = np.arange(batch.width - 1)[None, :] < (batch.counts - 1)[:, None]
    values = rng.uniform(0.5, 3.0, batch.seg_clear.shape)
    batch.seg_clear[real] = values[real]
    batch.seg_upper[real] = values[real] + rng.uniform(0, 1, values.shape)[real]
    batch.seg_crit[real] = rng.uniform(0, 10, batch.seg_crit.shape)[real]
    interior = ((np.arange(batch.width)[None, :] >= 1)
                & (np.arange(batch.width)[None, :] < (batch.counts - 1)[:, None]))
    mask = interior & (rng.random(interior.shape) < 0.4)
    if edit == "move":
        new_xy = batch.points + rng.normal(0, 1.0, batch.points.shape)   # some bounds fail
        new_clear = np.where(rng.random(mask.shape) < 0.5, rng.uniform(0, 4, mask.shape), np.nan)
        fast = splice(batch, moved=mask, new_xy=new_xy, new_clear=new_clear)
        general = _splice(batch, mask, new_xy, None, None, None, new_clear, None)
    elif edit == "move_insert":
        new_xy = batch.points + rng.normal(0, 1.0, batch.points.shape)   # some bounds fail
        new_clear = np.where(rng.random(mask.shape) < 0.5, rng.uniform(0, 4, mask.shape), np.nan)
        has_segment = np.arange(batch.width)[None, :] < (batch.counts - 1)[:, None]
        insert = has_segment & (rng.random(mask.shape) < 0.5)
        insert_xy = batch.points + rng.normal(0, 1.0, batch.points.shape)
        insert_clear = np.where(rng.random(mask.shape) < 0.5, rng.uniform(0, 4, mask.shape), np.nan)
        fast = splice(batch, moved=mask, new_xy=new_xy, insert_after=insert, insert_xy=insert_xy,
                      new_clear=new_clear, insert_clear=insert_clear)
        general = _splice(batch, mask, new_xy, None, insert, insert_xy, new_clear, insert_clear)
        # insertions only, without clearances; an insertion after a goal is refused
        assert np.array_equal(
            splice(batch, insert_after=insert, insert_xy=insert_xy).segments,
            _splice(batch, None, None, None, insert, insert_xy, None, None).segments,
            equal_nan=True)
        with pytest.raises(ValueError, match="marks the goal of rows"):
            splice(batch, insert_after=insert | ~has_segment, insert_xy=insert_xy)
    elif edit == "remove":
        fast = splice(batch, removed=mask)
        general = _splice(batch, None, None, mask, None, None, None, None)
    else:
        batch = batch.take(np.nonzero(batch.counts > 2)[0])
        rows = np.arange(len(batch))
        k = rng.integers(1, batch.counts - 1)
        prev, here = batch.points[rows, k - 1], batch.points[rows, k]
        first = prev + rng.uniform(0, 1, (len(k), 1)) * (here - prev)
        second = here + rng.normal(0, 1.0, (len(k), 2))               # on or off segment k
        moved = np.zeros(batch.counts.shape + (batch.width,), bool)
        moved[rows, k] = True
        new_xy, insert_xy = batch.points.copy(), np.zeros_like(batch.points)
        new_xy[rows, k], insert_xy[rows, k] = first, second
        fast = split_points(batch, k, first, second)
        general = _splice(batch, moved, new_xy, None, moved, insert_xy, None, None)
    assert np.array_equal(fast.counts, general.counts)
    assert np.array_equal(fast.points, general.points)
    assert np.array_equal(fast.segments, general.segments, equal_nan=True)
    assert (~np.isnan(fast.seg_clear)).sum() > 0 and np.isnan(fast.seg_clear).sum() > 0


def test_clearance_shortcut_test_never_accepts_a_blocked_shortcut():
    """The Shapely-free sufficient test of the shortest operator must be sound: every chord it
    accepts is free by the independent oracle; and it must accept some."""
    rng = np.random.default_rng(5)
    accepted = 0
    for trial in range(6):
        world = random_world(rng, 6)
        free_points = operators.sample_free_points(world, rng, 400).reshape(40, 10, 2)
        paths = []
        for row in free_points:       # feasible wiggly paths: jitter around a free chain
            path = [row[0]]
            for p in row[1:]:
                if world.path_free(np.array([path[-1], p])):
                    path.append(p)
            if len(path) >= 4:
                paths.append(np.array(path))
        batch = PathBatch.from_paths(paths)
        assert evaluate(world, batch).all()
        current = np.zeros(len(batch), np.int64)
        r, j = np.nonzero((np.arange(batch.width)[None, :] >= 2)
                          & (np.arange(batch.width)[None, :] < batch.counts[:, None]))
        ok = operators._shortcut_within_clearance(batch, current, r, j)
        for row, col in zip(r[ok], j[ok]):
            assert independent_path_free(world, batch.points[row, [0, col]])
        accepted += ok.sum()
    assert accepted > 0
