"""Occupancy grids -> exact obstacle polygons (paper §3's polygon workspace from a ROS map).

The planner works on polygons (paper §3.1); ROS delivers maps as ``nav_msgs/OccupancyGrid``
raster cells. :func:`occupancy_to_polygons` returns the *exact* union of the occupied cells as
Shapely polygons (cell edges, holes where free cells are enclosed) and :func:`grid_world` builds
a :class:`~moea_planner.core.world.World` whose border is the grid's extent.

Method (vectorised NumPy + SciPy, no per-cell Python loop):

1. Every grid corner is classified by its four surrounding cells (a marching-squares code).
   Corners where the boundary turns (1 or 3 occupied neighbours) or crosses diagonally
   (a "saddle": two occupied cells touching at a corner) are the polygon vertices; the
   maximal straight boundary segments start at them, directed with the occupied cells on
   the left (exteriors counter-clockwise, holes clockwise).
2. The end of a segment is the next vertex along its row or column, so the successor of
   every segment is found by index arithmetic; at a saddle the turn is to the left, which
   keeps diagonal-touching occupied cells in separate polygons.
3. Rings are the cycles of the successor permutation (``scipy.sparse.csgraph``: connected
   components, then one depth-first walk over all cycles chained together gives the vertex
   order). A ring that passes a saddle twice (a hole touching its own exterior, or two holes
   touching at a corner) is split there by switching that saddle's pairing, so every ring is
   simple and every polygon valid in the OGC sense.
4. Counter-clockwise rings (integer shoelace sign) are exteriors. Each clockwise ring is a hole
   of the smallest exterior containing the centre of the occupied cell on its left (one
   ``STRtree`` query of all hole points against the prepared exteriors).
   ``shapely.linearrings`` / ``shapely.polygons`` build all geometries in one call each.

Placement follows ``nav_msgs/OccupancyGrid``: cell ``(r, c)`` (row 0 at the *bottom*) covers
``x in [x0 + c*res, x0 + (c+1)*res]``, ``y in [y0 + r*res, y0 + (r+1)*res]`` before the
origin's yaw, which rotates the whole grid counter-clockwise about ``(x0, y0)``
(map_server's ``origin: [x, y, yaw]``; yaw is almost always 0).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, depth_first_order
from shapely.geometry import Polygon

from .errors import InvalidMapError
from .world import COORDINATE_LIMIT, World

# Segment directions, in the column order used for the outgoing-edge table.
_EAST, _NORTH, _WEST, _SOUTH = 0, 1, 2, 3
#: Offsets (di, dj) from a segment's start corner to the occupied cell on its left.
_LEFT_CELL = np.array([[0, 0], [0, -1], [-1, -1], [-1, 0]], dtype=np.int64)
#: Switches of the saddle pairing before the per-ring fallback takes over (see _segments_and_cycles).
_BULK_SWITCH_ROUNDS = 4
#: How far (in cells) inflated grid obstacles may grow when their outlines are simplified
#: (``grid_world(..., simplify=True)``): a quarter cell already removes most of the
#: staircase vertices that simplification can, and costs every clearance only that much.
SIMPLIFY_CELLS = 0.25
#: Largest grid accepted, cells: 8000 x 8000, a 400 m square at 5 cm, four times the
#: 4000 x 4000 benchmark grids and well above real SLAM maps. Tracing and the World need
#: tens of bytes per cell in temporary arrays, so a larger grid is most likely a corrupt
#: header or message, not a map. maps.py applies the same limit to image pixels before
#: decoding; it is below Pillow's decompression-bomb warning threshold (89 478 485 pixels).
MAX_GRID_CELLS = 64_000_000


def occupancy_to_polygons(occupied: np.ndarray, resolution: float,
                          origin: Sequence[float] = (0.0, 0.0), *,
                          yaw: float = 0.0) -> list[Polygon]:
    """Exact polygons of the union of the occupied cells of a grid.

    Args:
        occupied: (H, W) bool, ``True`` = obstacle cell; row 0 is the bottom row (y = y0).
        resolution: cell edge length, metres (> 0, finite).
        origin: ``(x0, y0)``, metres: the outer corner of cell (0, 0).
        yaw: rotation of the grid about ``origin``, radians, counter-clockwise.

    Returns:
        Valid Polygons (may have holes) in metres, one per 4-connected group of occupied
        cells; cells touching only at a corner give separate polygons that touch at that
        point. Collinear cell edges are merged, so a vertex is a corner of the outline.
        Empty list for a grid without occupied cells.

    Raises:
        InvalidMapError: ``occupied`` not 2-D / not boolean, more than :data:`MAX_GRID_CELLS`
            cells, bad resolution, origin or yaw, or a grid reaching beyond
            ±:data:`~moea_planner.core.world.COORDINATE_LIMIT` metres.
    """
    occupied = _as_bool_grid(occupied)
    resolution, (x0, y0), yaw = _check_placement(resolution, origin, yaw, occupied.shape)
    if not occupied.any():
        return []
    return list(_polygons(occupied, lambda corners: _place(corners, resolution, x0, y0, yaw)))


def grid_world(data: np.ndarray, resolution: float, origin: Sequence[float] = (0.0, 0.0), *,
               yaw: float = 0.0, occupied_threshold: int = 65,
               unknown_is_obstacle: bool = True, robot_radius: float = 0.0,
               simplify: bool = False) -> World:
    """A World from ``nav_msgs/OccupancyGrid`` data.

    Args:
        data: (H, W) integer occupancy values, row 0 at the bottom: -1 unknown, 0..100 the
            occupancy probability in percent (read ``OccupancyGrid.data`` as int8).
        resolution: metres per cell (> 0).
        origin: ``(x0, y0)`` of the outer corner of cell (0, 0), metres.
        yaw: rotation of the grid about ``origin``, radians.
        occupied_threshold: a cell with value >= this (1..100) is an obstacle.
        unknown_is_obstacle: whether unknown (-1) cells are obstacles (else free).
        robot_radius: obstacle inflation / border shrink, metres (>= 0).
        simplify: with a robot radius, let the inflated cells grow by up to a quarter of a
            cell (:data:`SIMPLIFY_CELLS`) so that their outlines need fewer vertices
            (``World(..., simplify=)``; they never shrink, so paths stay clear of every cell by
            the robot radius). Off by default: the quarter cell is taken off every clearance,
            which matters in narrow passages more than the fewer vertices speed plans up
            (docs/performance.md).

    Returns:
        A World whose border is the grid's rectangle (rotated by ``yaw``) and whose obstacles
        are :func:`occupancy_to_polygons` of the obstacle cells.

    Raises:
        InvalidMapError: wrong shape or dtype, more than :data:`MAX_GRID_CELLS` cells, a
            value outside {-1, 0..100} (the first one is named with its cell), bad threshold,
            resolution, origin, yaw or robot radius, a grid reaching beyond
            ±:data:`~moea_planner.core.world.COORDINATE_LIMIT` metres, or a grid with no
            free cell.
    """
    grid = _as_occupancy_values(data)
    if isinstance(occupied_threshold, bool) or not isinstance(occupied_threshold, (int, np.integer)) \
            or not 1 <= occupied_threshold <= 100:
        raise InvalidMapError(
            f"occupied_threshold must be an integer in 1..100, got {occupied_threshold!r}")
    if not isinstance(unknown_is_obstacle, (bool, np.bool_)):
        raise InvalidMapError(f"unknown_is_obstacle must be a bool, got {unknown_is_obstacle!r}")
    resolution, (x0, y0), yaw = _check_placement(resolution, origin, yaw, grid.shape)
    obstacle = grid >= occupied_threshold
    if unknown_is_obstacle:
        obstacle |= grid < 0
    if obstacle.all():
        raise InvalidMapError(
            f"every cell of the {grid.shape[0]}x{grid.shape[1]} grid is an obstacle "
            f"(occupied_threshold={occupied_threshold}, unknown_is_obstacle={bool(unknown_is_obstacle)})")
    height, width = grid.shape
    corners = np.array([[0, 0], [0, width], [height, width], [height, 0]], dtype=np.int64)
    border = Polygon(_place(corners, resolution, x0, y0, yaw))
    polygons = occupancy_to_polygons(obstacle, resolution, (x0, y0), yaw=yaw)
    return World(border, polygons, robot_radius=robot_radius,
                 simplify=SIMPLIFY_CELLS * resolution if simplify else 0.0)


# ---------------------------------------------------------------------------- validation
def _as_bool_grid(occupied) -> np.ndarray:
    arr = np.asarray(occupied)
    if arr.ndim != 2:
        raise InvalidMapError(f"the occupancy grid must be 2-D (H, W), got shape {arr.shape}")
    if arr.dtype != np.bool_:
        raise InvalidMapError(
            f"occupancy_to_polygons expects a bool grid (True = occupied), got dtype {arr.dtype}")
    _check_cell_count(arr.shape)
    return arr


def _check_cell_count(shape: tuple[int, int]) -> None:
    if shape[0] * shape[1] > MAX_GRID_CELLS:
        raise InvalidMapError(
            f"the occupancy grid has {shape[0]} x {shape[1]} = {shape[0] * shape[1]:,} cells, "
            f"more than the limit of {MAX_GRID_CELLS:,}")


def _as_occupancy_values(data) -> np.ndarray:
    try:
        arr = np.asarray(data)
    except (TypeError, ValueError) as exc:
        raise InvalidMapError(f"occupancy data must be an (H, W) integer array: {exc}") from exc
    if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
        raise InvalidMapError(f"occupancy data must be a non-empty 2-D (H, W) array, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        raise InvalidMapError(
            f"occupancy data must be integers (-1 unknown, 0..100), got dtype {arr.dtype}")
    _check_cell_count(arr.shape)
    bad = (arr < -1) | (arr > 100)
    if bad.any():
        r, c = (int(v) for v in np.argwhere(bad)[0])
        raise InvalidMapError(
            f"occupancy value {int(arr[r, c])} at row {r}, column {c} is outside -1..100 "
            f"({int(bad.sum())} such cells; was int8 data read as uint8?)")
    return arr


def _check_placement(resolution, origin, yaw,
                     shape: tuple[int, int]) -> tuple[float, tuple[float, float], float]:
    if isinstance(resolution, bool) or not isinstance(resolution, (int, float, np.integer, np.floating)):
        raise InvalidMapError(f"resolution must be a number (metres per cell), got {resolution!r}")
    resolution = float(resolution)
    if not math.isfinite(resolution) or resolution <= 0:
        raise InvalidMapError(f"resolution must be a finite number > 0, got {resolution!r}")
    try:
        o = np.asarray(origin, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidMapError(f"origin must be (x0, y0) numbers, got {origin!r}") from exc
    if o.shape != (2,):
        raise InvalidMapError(f"origin must be (x0, y0), got {origin!r}")
    if not np.all(np.isfinite(o)):
        raise InvalidMapError(f"origin must be finite, got {tuple(o.tolist())}")
    if isinstance(yaw, bool) or not isinstance(yaw, (int, float, np.integer, np.floating)) \
            or not math.isfinite(yaw):
        raise InvalidMapError(f"yaw must be a finite number (radians), got {yaw!r}")
    x0, y0, yaw = float(o[0]), float(o[1]), float(yaw)
    # The World rejects coordinates beyond COORDINATE_LIMIT too, but only after the tracing
    # has placed every vertex; a resolution of 1e308 would already overflow there.
    height, width = shape
    with np.errstate(over="ignore", invalid="ignore"):
        corners = _place(np.array([[0, 0], [0, width], [height, width], [height, 0]], dtype=np.int64),
                         resolution, x0, y0, yaw)
        reach = float(np.abs(corners).max())
    if not reach <= COORDINATE_LIMIT:       # also catches inf and NaN
        raise InvalidMapError(
            f"the {height} x {width} grid at resolution {resolution:g} from origin ({x0:g}, {y0:g}) "
            f"reaches a coordinate of {reach:g}, beyond the limit ±{COORDINATE_LIMIT:g} m")
    return resolution, (x0, y0), yaw


def _place(corners: np.ndarray, resolution: float, x0: float, y0: float, yaw: float) -> np.ndarray:
    """Grid corners (N, 2) int (row i, column j) -> (N, 2) float64 metres."""
    u = corners[:, 1] * resolution
    v = corners[:, 0] * resolution
    if yaw == 0.0:
        return np.column_stack([x0 + u, y0 + v])
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack([x0 + c * u - s * v, y0 + s * u + c * v])


# ---------------------------------------------------------------------------- tracing
def _polygons(occupied: np.ndarray, place) -> np.ndarray:
    """Polygons of the occupied cells; ``place`` maps (N, 2) int (row, column) corners to metres."""
    vi, vj, seg_vertex, seg_dir, successor, labels, n_rings = _segments_and_cycles(occupied)
    order = _walk_cycles(successor, labels, n_rings)
    ring = labels[order]                         # non-decreasing: cycles are walked in label order
    start, end = seg_vertex[order], seg_vertex[successor[order]]
    # Twice the signed area (shoelace) in grid units: the products stay far below 2**53.
    cross = (vj[start] * vi[end] - vj[end] * vi[start]).astype(np.float64)
    is_hole = np.bincount(ring, weights=cross, minlength=n_rings) < 0
    rings = shapely.linearrings(place(np.column_stack([vi[start], vj[start]])), indices=ring)
    if not is_hole.any():
        return shapely.polygons(rings)
    # A hole belongs to the smallest exterior that contains the occupied cell on the left of
    # its first segment (that cell's own group's exterior; larger ones enclose the group).
    lead = order[np.r_[0, np.flatnonzero(np.diff(ring)) + 1][is_hole]]
    cell = np.column_stack([vi[seg_vertex[lead]], vj[seg_vertex[lead]]]) + _LEFT_CELL[seg_dir[lead]]
    centres = place(cell.astype(np.float64) + 0.5)
    shells = shapely.polygons(rings[~is_hole])
    shell_index, hole_index = shapely.STRtree(shapely.points(centres)).query(shells, predicate="contains")
    pick = np.lexsort((shapely.area(shells)[shell_index], hole_index))
    hole_index, shell_index = hole_index[pick], shell_index[pick]
    smallest = np.r_[True, hole_index[1:] != hole_index[:-1]]
    if smallest.sum() != lead.size:
        raise RuntimeError("occupancy tracing: a hole has no enclosing exterior (internal error)")
    polygon_of_ring = np.empty(n_rings, dtype=np.int64)
    polygon_of_ring[~is_hole] = np.arange(shells.size)
    polygon_of_ring[np.flatnonzero(is_hole)[hole_index[smallest]]] = shell_index[smallest]
    regroup = np.lexsort((is_hole, polygon_of_ring))     # each polygon's exterior first
    return shapely.polygons(rings[regroup], indices=polygon_of_ring[regroup])


def _segments_and_cycles(occupied: np.ndarray):
    """Vertices, directed maximal boundary segments and their successor permutation.

    Returns ``(vi, vj, seg_vertex, seg_dir, successor, labels, n_rings)``: vertex corner
    rows/columns (V,), each segment's start vertex and direction (S,), the index of the next
    segment along its ring (S,), the ring label of each segment (S,) and the ring count.
    """
    height, width = occupied.shape
    padded = np.zeros((height + 2, width + 2), dtype=bool)
    padded[1:-1, 1:-1] = occupied
    # The four cells around corner (i, j), i in 0..H, j in 0..W.
    sw, se = padded[:-1, :-1], padded[:-1, 1:]
    nw, ne = padded[1:, :-1], padded[1:, 1:]
    saddle = (sw == ne) & (se == nw) & (sw != se)
    vi, vj = np.nonzero(sw ^ se ^ nw ^ ne | saddle)
    c_sw, c_se, c_nw, c_ne = sw[vi, vj], se[vi, vj], nw[vi, vj], ne[vi, vj]
    # Outgoing edges (E, N, W, S) keep the occupied cell on their left; a saddle has two.
    outgoing = np.column_stack([c_ne & ~c_se, c_nw & ~c_ne, c_sw & ~c_nw, c_se & ~c_sw])
    seg_vertex, seg_dir = np.nonzero(outgoing)
    per_vertex = outgoing.sum(axis=1)
    first_segment = np.cumsum(per_vertex) - per_vertex

    # A segment ends at the next vertex along its line: the row-major neighbour for E/W
    # (vertices come row-major from nonzero), the column-major neighbour for N/S.
    n_vertices = vi.size
    by_column = np.lexsort((vi, vj))
    column_rank = np.empty(n_vertices, dtype=np.int64)
    column_rank[by_column] = np.arange(n_vertices)
    end_vertex = seg_vertex.copy()
    for direction, delta in ((_EAST, 1), (_WEST, -1)):
        m = seg_dir == direction
        end_vertex[m] += delta
    for direction, delta in ((_NORTH, 1), (_SOUTH, -1)):
        m = seg_dir == direction
        end_vertex[m] = by_column[column_rank[seg_vertex[m]] + delta]

    # Saddle NE+SW has segments (E, W): arriving southwards the left turn is E (offset 0),
    # northwards W (1). Saddle NW+SE has (N, S): arriving westwards S (1), eastwards N (0).
    end_is_saddle = per_vertex[end_vertex] == 2
    left_offset = (end_is_saddle & ((seg_dir == _NORTH) | (seg_dir == _WEST))).astype(np.int64)
    base = first_segment[end_vertex]
    saddles = np.flatnonzero(per_vertex == 2)
    switched = np.zeros(n_vertices, dtype=bool)
    rounds = 0
    while True:
        successor = base + np.where(switched[end_vertex], 1 - left_offset, left_offset)
        n_rings, labels = _cycles(successor)
        # A ring through both segments of a saddle touches itself there; switching that
        # saddle's pairing splits it into two simple rings (exterior + touching hole, or two
        # holes touching at a corner).
        pinched = saddles[labels[first_segment[saddles]] == labels[first_segment[saddles] + 1]]
        if pinched.size == 0:
            return vi, vj, seg_vertex, seg_dir, successor, labels, n_rings
        rounds += 1
        if rounds > _BULK_SWITCH_ROUNDS:
            # Switching several saddles of one ring at once can re-join pieces; one saddle
            # per ring always splits it, so this fallback terminates.
            _, keep = np.unique(labels[first_segment[pinched]], return_index=True)
            pinched = pinched[keep]
        switched[pinched] ^= True


def _cycles(successor: np.ndarray) -> tuple[int, np.ndarray]:
    """Label the cycles of a permutation: (count, (N,) label of each element)."""
    n = successor.size
    graph = csr_matrix((np.ones(n, dtype=np.int8), successor, np.arange(n + 1)), shape=(n, n))
    return connected_components(graph, directed=True, connection="weak")


def _walk_cycles(successor: np.ndarray, labels: np.ndarray, n_rings: int) -> np.ndarray:
    """All elements, cycle after cycle in label order, each cycle in successor order. (N,) int."""
    n = successor.size
    leader = np.empty(n_rings, dtype=np.int64)
    leader[labels] = np.arange(n)        # any member of each cycle will do
    predecessor = np.empty(n, dtype=np.int64)
    predecessor[successor] = np.arange(n)
    tails = predecessor[leader]
    # Link the end of each cycle to the start of the next: one path through everything,
    # which a single depth-first walk follows in linear time.
    chained = successor.copy()
    chained[tails[:-1]] = leader[1:]
    chained[tails[-1]] = tails[-1]
    graph = csr_matrix((np.ones(n, dtype=np.int8), chained, np.arange(n + 1)), shape=(n, n))
    return depth_first_order(graph, int(leader[0]), directed=True, return_predecessors=False)
