"""Repository REP invariants (§4.1 steps 3–4 and 5c)."""
import numpy as np
import pytest

from moea_planner.core.batch import PathBatch
from moea_planner.core.pareto import best_compromise, nondominated_mask
from moea_planner.core.repository import Repository, _members_by_cell


def _fake_batch(objectives):
    n = len(objectives)
    paths = [np.array([[0.0, 0.0], [1.0, float(k)], [2.0, 0.0]]) for k in range(n)]
    batch = PathBatch.from_paths(paths)
    batch.objectives = np.asarray(objectives, float)
    return batch


def _dominates(a, b):
    return (a <= b).all() and (a < b).any()


@pytest.mark.parametrize("seed", range(5))
def test_update_keeps_a_mutually_nondominated_set_within_capacity(seed):
    rng = np.random.default_rng(seed)
    rep = Repository(capacity=40, divisions=12)
    for _ in range(6):
        # Points on and around a front x + y + z = 1 so that many are non-dominated.
        raw = rng.dirichlet([1, 1, 1], size=60) + rng.uniform(0, 0.05, (60, 3))
        rep.update(_fake_batch(raw), rng)
        obj = rep.members.objectives
        assert len(rep) <= 40
        for i in range(len(obj)):
            assert not any(_dominates(obj[j], obj[i]) for j in range(len(obj)) if j != i)
        assert len(np.unique(obj, axis=0)) == len(obj)
        # The grid stored with the members is the grid of their current objective ranges.
        assert np.array_equal(rep.cells, rep._grid_cells(obj))
        assert rep.cells.min() >= 0 and rep.cells.max() < 12 ** 3


def test_dominated_candidates_are_dropped():
    rep = Repository(capacity=10, divisions=4)
    rng = np.random.default_rng(0)
    rep.update(_fake_batch([[1, 1, 1], [2, 2, 2], [0, 3, 1]]), rng)
    assert sorted(map(tuple, rep.members.objectives)) == [(0, 3, 1), (1, 1, 1)]
    rep.update(_fake_batch([[0.5, 0.5, 0.5]]), rng)
    assert sorted(map(tuple, rep.members.objectives)) == [(0, 3, 1), (0.5, 0.5, 0.5)]


def test_truncation_prefers_crowded_cells():
    rng = np.random.default_rng(1)
    # 30 near-identical points in one corner cell plus 10 spread along the front.
    crowd = np.column_stack([np.linspace(0, 0.01, 30), np.linspace(1, 0.99, 30), np.full(30, 0.5)])
    spread = np.column_stack([np.linspace(0.1, 0.9, 10), np.linspace(0.9, 0.1, 10), np.full(10, 0.5)])
    rep = Repository(capacity=20, divisions=12)
    rep.update(_fake_batch(np.vstack([crowd, spread])), rng)
    kept = rep.members.objectives
    assert len(kept) == 20
    assert (kept[:, 0] >= 0.1 - 1e-12).sum() >= 9      # the sparse points survive


def test_selection_prefers_sparse_cells():
    rng = np.random.default_rng(2)
    crowd = np.column_stack([np.linspace(0, 0.01, 30), np.linspace(1, 0.99, 30), np.zeros(30)])
    lone = np.array([[1.0, 0.0, 0.0]])
    rep = Repository(capacity=100, divisions=12)
    rep.update(_fake_batch(np.vstack([crowd, lone])), rng)
    picks = rep.select(rng, 4000)
    lone_index = int(np.nonzero(rep.members.objectives[:, 0] == 1.0)[0][0])
    # The lone cell is chosen about half of the time (two occupied cells, fitness 1 vs 1/30 … ).
    assert (picks == lone_index).mean() > 0.8


def test_nondominated_mask_and_best_compromise():
    obj = np.array([[1, 5, 0], [5, 1, 0], [3, 3, 0], [4, 4, 0], [3, 3, 0]], float)
    assert nondominated_mask(obj).tolist() == [True, True, True, False, False]
    assert best_compromise(obj[:3]) == 2
    assert best_compromise(np.array([[2.0, -1.0, 0.0]])) == 0


def test_dominated_by_matches_the_definition():
    from moea_planner.core.pareto import dominated_by

    rng = np.random.default_rng(3)
    points = rng.integers(0, 4, (60, 3)).astype(float)     # many ties
    reference = rng.integers(0, 4, (40, 3)).astype(float)
    expected = [any((r <= p).all() and (r < p).any() for r in reference) for p in points]
    # Points equal to a reference row take dominated_by's strict path: make sure there are
    # some that are dominated and some that are not.
    tied = [any((r == p).all() for r in reference) for p in points]
    assert {e for e, t in zip(expected, tied) if t} == {True, False}
    assert dominated_by(points, reference).tolist() == expected
    assert dominated_by(points[:0], reference).shape == (0,)
    assert not dominated_by(points, reference[:0]).any()


@pytest.mark.parametrize("seed", range(3))
def test_members_keep_their_own_paths_through_slot_reuse(seed):
    """Each member's path is the one that came with its objectives, whichever slot it was
    written to, and copy_members copies exactly the selected members."""
    rng = np.random.default_rng(seed)
    rep = Repository(capacity=30, divisions=12)
    path_of = {}                                     # objectives -> the tag of its path
    tag = 0
    for _ in range(8):
        raw = rng.dirichlet([1, 1, 1], size=25) + rng.uniform(0, 0.05, (25, 3))
        n_points = rng.integers(2, 7, size=25)          # widths vary, so slots get widened
        paths = []
        for k in range(25):
            path = np.zeros((n_points[k], 2))
            path[:, 0] = np.arange(n_points[k])
            path[:, 1] = tag
            paths.append(path)
            path_of[tuple(raw[k])] = (tag, n_points[k])
            tag += 1
        batch = PathBatch.from_paths(paths)
        batch.objectives = raw
        rep.update(batch, rng)
        assert len(rep.store) == 30 and len(np.unique(rep.slots)) == len(rep)
        members = rep.members
        assert np.array_equal(members.objectives, rep.objectives)
        for k in range(len(rep)):
            want_tag, want_count = path_of[tuple(rep.objectives[k])]
            assert members.counts[k] == want_count
            assert (members.path(k)[:, 1] == want_tag).all()
        picks = rep.select(rng, 5)
        target = PathBatch.from_paths([np.zeros((2, 2))] * 5)
        rep.copy_members(target, np.arange(5), picks)
        for row, member in enumerate(picks):
            assert np.array_equal(target.path(row), members.path(member))
            assert np.array_equal(target.objectives[row], rep.objectives[member])


@pytest.mark.parametrize("size", [0, 1, 7, 300])
def test_members_by_cell_groups_members_in_cell_then_index_order(size):
    rng = np.random.default_rng(size)
    cells = rng.integers(0, 40 if size < 100 else 1728, size)
    order, first, counts = _members_by_cell(cells)
    occupied = np.unique(cells)                               # the obvious version
    assert len(first) == len(counts) == len(occupied) and counts.sum() == size
    for cell, start, count in zip(occupied, first, counts):
        assert order[start:start + count].tolist() == np.flatnonzero(cells == cell).tolist()
