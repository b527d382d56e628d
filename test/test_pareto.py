"""The core's non-dominated filter (bitsets on NumPy) against a slow obvious version."""
import numpy as np
import pytest

from moea_planner.core import best_compromise, nondominated_mask


def _oracle(objectives: np.ndarray, rtol: float = 0.0) -> np.ndarray:
    """Row j is dropped iff some row i != j is no worse within the tolerance everywhere and
    better beyond it somewhere, or tied everywhere and earlier."""
    tol = rtol * np.abs(objectives).max(axis=0)
    keep = np.ones(len(objectives), bool)
    for j, b in enumerate(objectives):
        for i, a in enumerate(objectives):
            if i != j and np.all(a <= b + tol) and (np.any(a < b - tol) or i < j):
                keep[j] = False
                break
    return keep


@pytest.mark.parametrize("seed", range(6))
def test_matches_the_oracle_with_ties_and_duplicates(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        m, k = int(rng.integers(1, 140)), int(rng.integers(1, 4))
        objectives = np.round(rng.random((m, k)) * 5, 1)          # many exact ties
        if k > 1 and seed % 2:       # a front-like set: most rows non-dominated
            objectives[:, -1] = objectives[:, 0].max() - objectives[:, 0] + np.round(rng.random(m), 1)
        assert np.array_equal(nondominated_mask(objectives), _oracle(objectives))


def test_more_than_64_rows_cross_word_boundaries():
    x = np.linspace(0, 1, 200)
    front = np.column_stack([x, 1 - x, np.zeros(200)])
    objectives = np.concatenate([front, front + 0.5, front[:3]])      # dominated, duplicates
    mask = nondominated_mask(objectives)
    assert mask[:200].all() and not mask[200:].any()


def test_relative_tolerance_turns_rounding_level_differences_into_ties():
    objectives = np.array([[10.0, -1.0, 5.0],
                           [10.3, -1.0, np.nextafter(5.0, 0)],   # "better" at rounding level
                           [10.0 + 1e-12, -2.0, 5.0],     # truly safer, as long
                           [12.0, -3.0, 1.0]])
    assert nondominated_mask(objectives).tolist() == [True, True, True, True]
    assert nondominated_mask(objectives, rtol=1e-9).tolist() == [False, False, True, True]
    rng = np.random.default_rng(9)
    base = rng.random((60, 3))
    noisy = np.concatenate([base, base * (1 + rng.uniform(-1e-12, 1e-12, base.shape))])
    assert np.array_equal(nondominated_mask(noisy, rtol=1e-9), _oracle(noisy, 1e-9))
    assert not nondominated_mask(noisy, rtol=1e-9)[60:][nondominated_mask(base)].any()


def _beats(a: np.ndarray, b: np.ndarray, tol: np.ndarray, a_first: bool) -> bool:
    """Whether row a beats row b within tol (the relation of nondominated_mask)."""
    return bool(np.all(a <= b + tol) and (np.any(a < b - tol) or (np.all(np.abs(a - b) <= tol)
                                                                  and a_first)))


def _check_clean_set(objectives: np.ndarray, rtol: float, kept: np.ndarray) -> None:
    """Non-empty, exactly non-dominated, and every dropped row beaten within the tolerance
    or exactly dominated by a kept one."""
    tol = rtol * np.abs(objectives).max(axis=0)
    assert kept.any()
    rows = np.flatnonzero(kept)
    for i in rows:
        for j in rows:
            assert i == j or not _beats(objectives[j], objectives[i], np.zeros(3), j < i)
    for i in np.flatnonzero(~kept):
        assert any(_beats(objectives[j], objectives[i], tol, j < i)
                   or _beats(objectives[j], objectives[i], np.zeros(3), j < i) for j in rows)


def test_a_cycle_of_rows_beating_each_other_within_the_tolerance_keeps_one():
    """Each of a, b, c is no worse than the next within the tolerance (1 here) and better
    beyond it in one objective: every row is beaten, so "unbeaten" alone would be empty. An
    odd cycle has no set whose rows beat all the others and not each other: a (the earliest)
    is kept, b goes (a beats it), then c, whose only beater is gone, is kept too."""
    a, b, c = [0.0, 1.0, 1.5], [1.5, 0.0, 1.0], [1.0, 1.5, 0.0]
    objectives = np.array([a, b, c, [1000.0, 1000.0, 1000.0]])
    kept = nondominated_mask(objectives, rtol=1e-3)
    assert kept.tolist() == [True, False, True, False]
    _check_clean_set(objectives, 1e-3, kept)


def test_nearly_equal_rows_from_the_fuzzer_keep_a_non_empty_exact_front():
    """The repository update that emptied the set (fuzz.py --seed 26, case 2014): rows equal
    up to 1e-15 in length and 1e-9 in smoothness, where the earliest-tie rule and beating
    beyond the tolerance formed a cycle."""
    length, smooth = 6.2101000911627155e-06, 88.66110828898505
    objectives = np.array([[length, -0.0, smooth]] * 4
                          + [[6.210100087613065e-06, -0.0, 88.66110828844224],
                             [length, -0.0, smooth],
                             [6.210100084063414e-06, -0.0, 88.66110828789945],
                             [length, -0.0, smooth], [length, -0.0, smooth], [length, -0.0, smooth],
                             [6.2101000982620154e-06, -0.0, 88.66110829007064]])
    kept = nondominated_mask(objectives, rtol=1e-9)
    assert kept.tolist() == [False] * 6 + [True] + [False] * 4      # the exactly best row
    _check_clean_set(objectives, 1e-9, kept)


@pytest.mark.parametrize("seed", range(8))
def test_near_ties_on_a_coarse_grid_always_give_a_clean_non_empty_set(seed):
    rng = np.random.default_rng(seed)
    objectives = rng.integers(0, 4, (40, 3)) + rng.uniform(-1, 1, (40, 3)) * 2e-3
    kept = nondominated_mask(objectives, rtol=1e-3)
    _check_clean_set(objectives, 1e-3, kept)
    plain = _oracle(objectives, 1e-3)              # the rows nobody beats
    tol = 1e-3 * np.abs(objectives).max(axis=0)
    consistent = all(any(_beats(objectives[j], objectives[i], tol, j < i) for j in np.flatnonzero(plain))
                     for i in np.flatnonzero(~plain))
    assert consistent == (kept == plain).all()


def test_empty_and_single():
    assert nondominated_mask(np.empty((0, 3))).shape == (0,)
    assert nondominated_mask(np.array([[1.0, 2.0, 3.0]])).tolist() == [True]
    assert best_compromise(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.2, 0.2, 0.0]])) == 2
