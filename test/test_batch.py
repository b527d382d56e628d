"""PathBatch row copies: stack and put keep every path, its cache and objectives, and the padding
invariant (padding points repeat the goal, padding segments are PADDING) at any widths."""
import numpy as np
import pytest

from moea_planner.core.batch import _PADDING, PathBatch


def _batch(rng, lengths, width=None):
    paths = [rng.uniform(0, 10, (n, 2)) for n in lengths]
    batch = PathBatch.from_paths(paths)
    if width is not None:
        batch = batch.padded_to(width)
    real = np.arange(batch.width - 1)[None, :] < (batch.counts - 1)[:, None]
    batch.segments[real] = rng.uniform(0, 5, (real.sum(), batch.segments.shape[-1]))
    batch.objectives = rng.uniform(0, 5, (len(batch), 3))
    return batch


def _rows(batch):
    """Each row as (points, segment cache, objectives) without padding."""
    return [(batch.path(r), batch.segments[r, :batch.counts[r] - 1], batch.objectives[r])
            for r in range(len(batch))]


def _assert_padding(batch):
    for r, n in enumerate(batch.counts):
        assert (batch.points[r, n:] == batch.points[r, n - 1]).all()
        assert np.array_equal(batch.segments[r, n - 1:],
                              np.broadcast_to(_PADDING, batch.segments[r, n - 1:].shape),
                              equal_nan=True)


def _assert_same_rows(got, expected):
    assert len(got) == len(expected)
    for (p, s, o), (q, t, u) in zip(got, expected):
        assert np.array_equal(p, q) and np.array_equal(s, t) and np.array_equal(o, u)


def test_stack_copies_the_selected_rows_only_as_wide_as_needed():
    rng = np.random.default_rng(3)
    a = _batch(rng, [3, 9, 4, 2], width=12)          # wider than its paths need
    b = _batch(rng, [5, 6])
    c = _batch(rng, [2, 3])                          # narrower than the result: padded
    rows = np.array([2, 0, 3])                       # the 9-point path is not selected
    out = PathBatch.stack([(a, rows), (b, None), (a, np.array([], np.int64)), (c, None),
                           (b, np.array([1, 0, 1])), (c, np.array([1]))])
    assert out.width == 6
    _assert_same_rows(_rows(out), [_rows(a)[r] for r in rows] + _rows(b) + _rows(c)
                      + [_rows(b)[r] for r in (1, 0, 1)] + [_rows(c)[1]])
    _assert_padding(out)
    assert len(PathBatch.stack([(a, np.array([], np.int64))])) == 0


@pytest.mark.parametrize("source_lengths", [[3, 4], [8, 2], [11, 3]])
def test_put_overwrites_rows_and_widens_only_as_needed(source_lengths):
    rng = np.random.default_rng(4)
    target = _batch(rng, [4, 6, 3, 5])              # width 6
    source = _batch(rng, source_lengths + [2], width=13)
    before = _rows(target)
    rows, picked = np.array([3, 0]), np.array([1, 0])
    target.put(rows, source, picked)
    expected = list(before)
    for r, s in zip(rows, picked):
        expected[r] = _rows(source)[s]
    _assert_same_rows(_rows(target), expected)
    assert target.width == max(6, max(source_lengths))
    _assert_padding(target)
    whole = _batch(rng, [3, 2])                     # narrower than the 6-point row 1 it replaces
    target.put(np.array([1, 2]), whole)             # all rows of the source, in order
    expected[1:3] = _rows(whole)
    _assert_same_rows(_rows(target), expected)
    _assert_padding(target)
