"""Gathers and scatters on padded batch arrays (B, K, ...) through one flat index.

NumPy's advanced indexing with two index arrays into an array with a trailing axis
(``points[b, j]`` on (B, K, 2)) goes through its general multi-index iterator, several
times slower than the same rows through one flat index (``np.take`` on the (B·K, 2) view; a
complex128 view makes a point pair one element for scattering). The operators gather and scatter like this dozens of times per generation, so
the hot paths use these helpers. All of them accept index arrays of any (matching) shape.
"""
from __future__ import annotations

import numpy as np


def gather(arr: np.ndarray, b: np.ndarray, j: np.ndarray) -> np.ndarray:
    """``arr[b, j]`` for index arrays ``b``, ``j`` into the first two axes of ``arr``."""
    shape = arr.shape
    return arr.reshape((shape[0] * shape[1],) + shape[2:]).take(b * shape[1] + j, axis=0)


def scatter(arr: np.ndarray, b: np.ndarray, j: np.ndarray, values) -> None:
    """``arr[b, j] = values`` in place (``values`` broadcast to the indexed shape)."""
    if not arr.flags.c_contiguous:           # no flat view of it exists: the general way
        arr[b, j] = values
        return
    B, K = arr.shape[:2]
    index = b * K + j
    tail = arr.shape[2:]
    if len(tail) == 1 and tail[0] % 2 == 0 and arr.dtype == np.float64:
        # Pairs of float64 as one complex128: each column pair is a 1-D scatter.
        values = np.asarray(values, dtype=np.float64)
        if values.shape != np.shape(index) + tail:
            values = np.broadcast_to(values, np.shape(index) + tail)
        values = np.ascontiguousarray(values).view(np.complex128)
        target = arr.reshape(B * K, tail[0]).view(np.complex128)
        for column in range(tail[0] // 2):
            target[:, column][index] = values[..., column]
    else:
        arr.reshape((B * K,) + tail)[index] = values


def gather_field(arr: np.ndarray, b: np.ndarray, j: np.ndarray, field: int) -> np.ndarray:
    """``arr[b, j, field]`` for a C-contiguous (B, K, F) array (one field of a record)."""
    B, K, F = arr.shape
    return arr.reshape(-1)[(b * K + j) * F + field]


def nonzero_2d(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.nonzero`` of a 2-D mask (row and column indices), through the flat indices."""
    return np.divmod(mask.reshape(-1).nonzero()[0], mask.shape[1])
