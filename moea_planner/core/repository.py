"""The repository REP of paper §4.1: non-dominated paths on an adaptive objective-space grid.

After every update the objective ranges of the members define a grid of ``divisions`` equal
cells per objective (steps (4) and (5c)). Two roulette wheels run over the occupied cells:

* selecting a replacement ``REP[h]`` favours sparse cells: cell fitness 1 / n_c, then a uniform
  member of the cell, so a member of a cell with n_c members is drawn with probability ∝ 1/n_c²;
* truncating to capacity favours crowded cells: cell fitness n_c², then a uniform member,
  one removal at a time with the counts updated. (Fitness n_c would make every member equally
  likely — the crowding preference the paper asks for would cancel out.) After truncation the
  grid is rebuilt on the survivors' ranges, so selection always sees the current grid.
"""
from __future__ import annotations

from bisect import bisect_right
from itertools import accumulate

import numpy as np

from .batch import PathBatch
from .pareto import nondominated_mask


class Repository:
    """Bounded archive of mutually non-dominated feasible paths.

    The members live in ``capacity`` fixed slots of one batch: an update writes the paths that
    join into the slots of those that left and copies nothing else (re-stacking the ~300
    members every generation cost ~0.27 ms). Member k (k = 0 .. M-1, in the order of the
    updates: survivors keep their order, newcomers follow in candidate order) sits in slot
    ``slots[k]``.

    Attributes:
        objectives: (M, 3) float64 objectives of the members, in member order.
        cells: (M,) int64 grid cell id of each member.
        slots: (M,) int64 slot of each member in ``store``.
        store: PathBatch of ``capacity`` rows; rows not in ``slots`` hold nothing of use.
    """

    def __init__(self, capacity: int, divisions: int):
        self.capacity = capacity
        self.divisions = divisions
        self.store = PathBatch.from_paths([np.zeros((2, 2))] * capacity)   # all slots free
        self.slots = np.empty(0, np.int64)
        self.objectives = np.empty((0, 3))
        self.cells = np.empty(0, np.int64)
        self._roulette: _SparseRoulette | None = None    # built on first select after an update

    def __len__(self) -> int:
        return len(self.slots)

    @property
    def members(self) -> PathBatch:
        """A copy of the members as one batch, in member order."""
        return self.store.take(self.slots)

    def update(self, candidates: PathBatch, rng: np.random.Generator) -> None:
        """REP = non-dominated(REP ∪ candidates), re-grid, truncate to capacity (§4.1 5c).

        candidates must be feasible and evaluated.
        """
        # Decide on the objective vectors first and copy paths once, for the newcomers only.
        objectives = np.concatenate([self.objectives, candidates.objectives])
        survivors = np.nonzero(nondominated_mask(objectives))[0]
        cells = self._grid_cells(objectives[survivors])
        excess = len(survivors) - self.capacity
        if excess > 0:
            alive = np.ones(len(survivors), bool)
            alive[self._crowded_removals(cells, excess, rng)] = False
            survivors = survivors[alive]
            cells = self._grid_cells(objectives[survivors])   # the ranges may have shrunk
        old = survivors < len(self)                  # survivors are sorted: old members first
        kept = self.slots[survivors[old]]
        newcomers = survivors[~old] - len(self)
        taken = np.zeros(self.capacity, bool)
        taken[kept] = True
        free = np.flatnonzero(~taken)[:len(newcomers)]
        self.store.put(free, candidates, newcomers)
        self.slots = np.concatenate([kept, free])
        self.objectives = objectives[survivors]
        self.cells = cells
        self._roulette = None

    def select(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """Indices of ``size`` members drawn by the sparse-favouring roulette (REP[h])."""
        if self._roulette is None:
            self._roulette = _SparseRoulette(self.cells)
        return self._roulette.draw(rng, size)

    def copy_members(self, batch: PathBatch, rows: np.ndarray, members: np.ndarray) -> None:
        """Overwrite ``rows`` of ``batch`` with the given members (indices from :meth:`select`)."""
        batch.put(rows, self.store, self.slots[members])

    def _grid_cells(self, objectives: np.ndarray) -> np.ndarray:
        lo = objectives.min(axis=0)
        span = objectives.max(axis=0) - lo
        scaled = np.divide(objectives - lo, span, out=np.zeros_like(objectives), where=span > 0)
        index = np.minimum((scaled * self.divisions).astype(np.int64), self.divisions - 1)
        return (index[:, 0] * self.divisions + index[:, 1]) * self.divisions + index[:, 2]

    def _crowded_removals(self, cells: np.ndarray, excess: int, rng: np.random.Generator) -> np.ndarray:
        """Indices of ``excess`` members removed one at a time by the crowding roulette."""
        # A removed member is swapped with its cell's last one, so the live members of each
        # cell stay contiguous in ``order``.
        # Plain Python: a wheel of a few hundred cells per removal is cheaper in lists than
        # in NumPy calls, and the sums are the same sequential float additions as np.cumsum's.
        order, first, counts = (a.tolist() for a in _members_by_cell(cells))
        fitness = [float(n * n) for n in counts]
        removed = []
        for _ in range(excess):
            cumulative = list(accumulate(fitness))
            cell = min(bisect_right(cumulative, rng.random() * cumulative[-1]), len(counts) - 1)
            slot = first[cell] + int(rng.random() * counts[cell])
            last = first[cell] + counts[cell] - 1
            removed.append(order[slot])
            order[slot] = order[last]
            counts[cell] -= 1
            fitness[cell] = float(counts[cell] * counts[cell])
        return np.array(removed, np.int64)


class _SparseRoulette:
    """The selection wheel over one grid state: cell fitness 1 / n_c, then a uniform member
    of the chosen cell. REP is fixed within a generation while it is drawn from several
    times, so the wheel is built once per update."""

    def __init__(self, cells: np.ndarray):
        self.order, self.first, self.counts = _members_by_cell(cells)
        fitness = 1.0 / self.counts
        # The wheel of Generator.choice(p=fitness / fitness.sum()), without its checks on p.
        cdf = np.cumsum(fitness / fitness.sum())
        self.cdf = cdf / cdf[-1]

    def draw(self, rng: np.random.Generator, size: int) -> np.ndarray:
        chosen_cells = np.searchsorted(self.cdf, rng.random(size), side="right")
        offsets = (rng.random(size) * self.counts[chosen_cells]).astype(np.int64)
        return self.order[self.first[chosen_cells] + offsets]


def _members_by_cell(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Members grouped by occupied grid cell: cell c (in ascending cell id) holds members
    ``order[first[c] : first[c] + counts[c]]`` in index order. cells (M,) -> three arrays."""
    # One stable sort (np.unique with inverse and counts sorts and scans twice as much).
    order = cells.argsort(kind="stable")
    grouped = cells[order]
    starts = np.ones(len(cells), bool)                     # where a new cell begins
    starts[1:] = grouped[1:] != grouped[:-1]
    first = np.flatnonzero(starts)
    return order, first, np.diff(np.append(first, len(cells)))
