"""The flat-index gathers and scatters equal NumPy's advanced indexing they replace."""
import numpy as np
import pytest

from moea_planner.core.indexing import gather, gather_field, nonzero_2d, scatter


@pytest.mark.parametrize("tail", [(), (2,), (4,), (3,)])
def test_gather_and_scatter_equal_advanced_indexing(tail):
    rng = np.random.default_rng(0)
    arr = rng.random((7, 9) + tail)
    b = rng.integers(0, 7, (5, 4))                  # any index shape, not only 1-D
    j = rng.integers(0, 9, (5, 4))
    assert np.array_equal(gather(arr, b, j), arr[b, j])
    rows, cols = np.divmod(rng.choice(63, 20, replace=False), 9)   # distinct targets
    values = rng.random((20,) + tail)
    expected = arr.copy()
    expected[rows, cols] = values
    scatter(arr, rows, cols, values)
    assert np.array_equal(arr, expected)
    scatter(arr, rows[:3], cols[:3], 0.5)            # broadcast scalar
    expected[rows[:3], cols[:3]] = 0.5
    assert np.array_equal(arr, expected)


def test_scatter_into_a_non_contiguous_view_still_writes_through():
    base = np.zeros((6, 10, 2))
    view = base[:, :7]                              # no flat view of it exists
    scatter(view, np.array([0, 5]), np.array([6, 1]), np.array([[1.0, 2.0], [3.0, 4.0]]))
    assert base[0, 6].tolist() == [1.0, 2.0] and base[5, 1].tolist() == [3.0, 4.0]
    assert np.count_nonzero(base) == 4


def test_field_gather_and_nonzero_2d():
    rng = np.random.default_rng(1)
    arr = rng.random((4, 5, 4))
    b, j = np.array([0, 3, 2]), np.array([4, 0, 2])
    assert np.array_equal(gather_field(arr, b, j, 1), arr[b, j, 1])
    mask = rng.random((4, 5)) < 0.5
    for ours, numpy_s in zip(nonzero_2d(mask), np.nonzero(mask)):
        assert np.array_equal(ours, numpy_s)
