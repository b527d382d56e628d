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


def test_empty_and_single():
    assert nondominated_mask(np.empty((0, 3))).shape == (0,)
    assert nondominated_mask(np.array([[1.0, 2.0, 3.0]])).tolist() == [True]
    assert best_compromise(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.2, 0.2, 0.0]])) == 2
