"""The repository REP of paper §4.1: non-dominated paths on an adaptive objective-space grid.

After every update the objective ranges of the members define a grid of ``divisions`` equal
cells per objective (steps (4) and (5c)). Two roulette wheels run over the occupied cells:

* selecting a replacement ``REP[h]`` favours sparse cells: cell fitness 1 / n_c, then a uniform
  member of the cell, so a member of a cell with n_c members is drawn with probability ∝ 1/n_c²;
* truncating to capacity favours crowded cells: cell fitness n_c², then a uniform member,
  one removal at a time with the counts updated. (Fitness n_c would make every member equally
  likely — the crowding preference the paper asks for would cancel out.) After truncation the
  grid is rebuilt on the survivors' ranges, so selection always sees the current grid.

Beyond the paper, truncation never removes the best path of an objective (so the exact
shortest seed survives) nor the last path of a route (:mod:`.routes`: each route keeps its
member nearest the ideal point), and differences below ``rtol`` (relative to each
objective's largest magnitude) count as ties in dominance, so the set holds no path whose
only advantage is at rounding level.
"""
from __future__ import annotations

from bisect import bisect_right
from itertools import accumulate

import numpy as np

from .batch import PathBatch
from .pareto import nondominated_mask, normalised
from .routes import RouteSignature, route_ids
from .selection import extremes, route_alternatives


class Repository:
    """Bounded archive of mutually non-dominated feasible paths.

    The members live in ``capacity`` fixed slots of one batch: an update writes the paths that
    join into the slots of those that left and copies nothing else (re-stacking all ~300
    members every generation would copy them all for the few that change). Member k (k = 0 .. M-1, in the order of the
    updates: survivors keep their order, newcomers follow in candidate order) sits in slot
    ``slots[k]``.

    Args:
        capacity, divisions: the size of REP and of its grid (paper: 300, 12).
        rtol: relative tie tolerance of the dominance test (0: exact).
        signature: the routes of the plan's paths (None: no route is protected).

    Attributes:
        objectives: (M, 3) float64 objectives of the members, in member order.
        cells: (M,) int64 grid cell id of each member.
        slots: (M,) int64 slot of each member in ``store``.
        store: PathBatch of ``capacity`` rows; rows not in ``slots`` hold nothing of use.
        signatures: (M, H) int32 route signature of each member (H = 0 without ``signature``).
    """

    def __init__(self, capacity: int, divisions: int, *, rtol: float = 0.0,
                 signature: RouteSignature | None = None):
        self.capacity = capacity
        self.divisions = divisions
        self.rtol = rtol
        self.signature = signature
        width = 0 if signature is None else len(signature.points)
        self.signatures = np.zeros((0, width), np.int32)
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
        survivors = np.nonzero(nondominated_mask(objectives, self.rtol))[0]
        old = survivors < len(self)                  # survivors are sorted: old members first
        signatures = np.concatenate([self.signatures[survivors[old]],
                                     self._signatures(candidates, survivors[~old] - len(self))])
        cells = self._grid_cells(objectives[survivors])
        excess = len(survivors) - self.capacity
        if excess > 0:
            alive = np.ones(len(survivors), bool)
            keep = self._protected(objectives[survivors], signatures)
            alive[self._crowded_removals(cells, excess, rng, keep)] = False
            survivors, signatures = survivors[alive], signatures[alive]
            cells = self._grid_cells(objectives[survivors])   # the ranges may have shrunk
            old = survivors < len(self)
        kept = self.slots[survivors[old]]
        newcomers = survivors[~old] - len(self)
        taken = np.zeros(self.capacity, bool)
        taken[kept] = True
        free = np.flatnonzero(~taken)[:len(newcomers)]
        self.store.put(free, candidates, newcomers)
        self.slots = np.concatenate([kept, free])
        self.objectives = objectives[survivors]
        self.signatures = signatures
        self.cells = cells
        self._roulette = None

    def _signatures(self, batch: PathBatch, rows: np.ndarray) -> np.ndarray:
        if self.signature is None or len(rows) == 0:
            return np.zeros((len(rows), self.signatures.shape[1]), np.int32)
        return self.signature.of_batch(batch.points[rows])

    def _protected(self, objectives: np.ndarray, signatures: np.ndarray) -> np.ndarray:
        """(S,) bool: the members truncation must keep: the best of each objective, and each
        route's member nearest the ideal point (objectives normalised over the set)."""
        keep = np.zeros(len(objectives), bool)
        keep[extremes(objectives)] = True
        if signatures.shape[1]:
            keep[route_alternatives(objectives, route_ids(signatures), len(objectives))] = True
        if keep.sum() > self.capacity:          # more routes than room: the first ones
            keep[np.flatnonzero(keep)[self.capacity:]] = False
        return keep

    def select(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """Indices of ``size`` members drawn by the sparse-favouring roulette (REP[h])."""
        if self._roulette is None:
            self._roulette = _SparseRoulette(self.cells)
        return self._roulette.draw(rng, size)

    def copy_members(self, batch: PathBatch, rows: np.ndarray, members: np.ndarray) -> None:
        """Overwrite ``rows`` of ``batch`` with the given members (indices from :meth:`select`)."""
        batch.put(rows, self.store, self.slots[members])

    def _grid_cells(self, objectives: np.ndarray) -> np.ndarray:
        index = np.minimum((normalised(objectives) * self.divisions).astype(np.int64), self.divisions - 1)
        return (index[:, 0] * self.divisions + index[:, 1]) * self.divisions + index[:, 2]

    def _crowded_removals(self, cells: np.ndarray, excess: int, rng: np.random.Generator,
                          protected: np.ndarray) -> np.ndarray:
        """Indices of ``excess`` members removed one at a time by the crowding roulette, which
        only draws unprotected members (cells count their unprotected members)."""
        # A removed member is swapped with its cell's last one, so the live members of each
        # cell stay contiguous in ``order``.
        # Plain Python: a wheel of a few hundred cells per removal is cheaper in lists than
        # in NumPy calls, and the sums are the same sequential float additions as np.cumsum's.
        removable = np.flatnonzero(~protected)
        excess = min(excess, len(removable))
        order, first, counts = (a.tolist() for a in _members_by_cell(cells[removable]))
        order = removable[order].tolist()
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
