"""The three objectives of paper §3.1, for one path and for a padded batch of paths.

* length (eq. 1–2): sum of Euclidean segment lengths, map units;
* safety (eq. 3): minus the minimum distance from the path to any obstacle or to the border,
  map units (more negative is safer);
* smoothness (eq. 4–5): mean *turning* angle over the path's n rotation points, degrees, 0 for
  a straight path. Eq. 4 as printed (π − arccos) is the interior angle, 180° for a straight
  path; the text asks for 0° when straight, so we use the turning angle (the deviation of the
  heading). The angle is computed as atan2(|u × v|, u · v), which is exact near 0 where
  arccos loses half its digits. A rotation point with a zero-length neighbouring segment has
  no defined heading change and counts 0°; the planner never produces such points.
"""
from __future__ import annotations

import numpy as np

from .world import World


def turning_angles(points: np.ndarray) -> np.ndarray:
    """Turning angle at every interior point of a polyline, (N, 2) -> (N - 2,) degrees."""
    points = np.asarray(points, dtype=float)
    if len(points) < 3:
        return np.zeros(0)
    u = points[1:-1] - points[:-2]
    v = points[2:] - points[1:-1]
    return _angle_between(u, v)


def _angle_between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Angle in degrees between vectors u[..., 2] and v[..., 2]; 0 where either is zero."""
    return _angle_between_xy(u[..., 0], u[..., 1], v[..., 0], v[..., 1])


def _angle_between_xy(ux, uy, vx, vy) -> np.ndarray:
    """:func:`_angle_between` on separate x and y component arrays (reductions over a
    trailing axis of length 2 are slow on the batched hot path)."""
    # A zero vector makes both arguments ±0; adding +0.0 turns a −0 dot product into +0, and
    # arctan2(+0, +0) = 0, so degenerate pairs come out 0° without a mask.
    return np.degrees(np.arctan2(np.abs(ux * vy - uy * vx), ux * vx + uy * vy + 0.0))


def path_length(points: np.ndarray) -> float:
    """Eq. (2): total Euclidean length of the polyline points (N, 2), map units."""
    points = np.asarray(points, dtype=float)
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def path_smoothness(points: np.ndarray) -> float:
    """Eq. (5) with turning angles: mean over the N − 2 rotation points, degrees (0 if none)."""
    angles = turning_angles(points)
    return float(angles.mean()) if len(angles) else 0.0


def path_safety(world: World, points: np.ndarray, measure=None) -> float:
    """Eq. (3): −(minimum clearance of any segment of points (N, 2)), map units; with a
    :class:`~.corridor.CorridorMeasure`, minus the corridor clearance instead."""
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return -float(world.point_clearance(points).min())
    if measure is not None:
        return -measure.path_clearance(world, points)
    return -float(world.segment_clearance(points[:-1], points[1:]).min())


def evaluate_path(world: World, points: np.ndarray, measure=None) -> np.ndarray:
    """(length, safety, smoothness) of one path, points (N, 2) -> (3,) float64 (safety by
    ``measure``: None = eq. 3, or a :class:`~.corridor.CorridorMeasure`)."""
    return np.array([path_length(points), path_safety(world, points, measure),
                     path_smoothness(points)])


def batch_length_smoothness(points: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Length and smoothness of a padded batch.

    Args:
        points: (B, K, 2) float64; row b holds counts[b] real points, then copies of its last
            point (zero-length padding segments, which add nothing).
        counts: (B,) int, points per row (>= 2).

    Returns:
        length (B,) map units, smoothness (B,) degrees.
    """
    x, y = points[..., 0], points[..., 1]
    dx, dy = x[:, 1:] - x[:, :-1], y[:, 1:] - y[:, :-1]                          # (B, K-1)
    length = np.hypot(dx, dy).sum(axis=1)
    angles = _angle_between_xy(dx[:, :-1], dy[:, :-1], dx[:, 1:], dy[:, 1:])  # padding gives 0
    n_rotation = counts - 2
    total = angles.sum(axis=1)
    # No rotation point: every angle is padding, so total is 0 and 0 / 1 gives the 0 of eq. 5
    # (cheaper than np.divide's where=, whose masked loop is slow on these small arrays).
    smooth = total / np.maximum(n_rotation, 1)
    return length, smooth
