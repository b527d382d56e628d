"""Figures of a planning result: the map with the Pareto paths, and the front in objective space.

The right-hand panel reproduces the style of the paper's Figs 9–13 (Xue & Sun 2018, §5: the
non-dominated set in (length, safety, smoothness) space, one marker style per algorithm, the
ideal point marked) and the left-hand panel that of Figs 14–18 (the map with the best path).

Only :class:`matplotlib.figure.Figure` and the Agg canvas are used, never ``pyplot``, so no GUI
backend is ever selected and the functions are safe in headless processes and threads. The
``plot_*`` functions draw into an axes the caller owns, so other code (the benchmarks'
multi-algorithm figures) can compose them; :func:`save_result_figure` is the two-panel figure
of one run that ``moea_plan --plot`` writes.
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry.polygon import orient
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PathCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath
from shapely.geometry.base import BaseGeometry

from .core.result import OBJECTIVE_NAMES, PlanResult
from .core.world import World

#: Axis labels of the three objectives, with units.
OBJECTIVE_LABELS = {
    "length": "length (map units)",
    "safety": "safety = −clearance (map units)",
    "smoothness": "smoothness (mean turn, deg)",
}

OBSTACLE_COLOR = "#4d4d4d"     # obstacles as given, and everything outside the border
INFLATION_COLOR = "#c6c6c6"    # the margin added by robot_radius
FREE_COLOR = "white"
BEST_COLOR = "crimson"
IDEAL_COLOR = "gold"


# --------------------------------------------------------------------------- map
def geometry_path(geometries: Sequence[BaseGeometry]) -> MplPath | None:
    """One compound matplotlib Path holding every polygon (holes included) of ``geometries``.

    Rings are re-oriented (exteriors counter-clockwise, holes clockwise) so that matplotlib's
    non-zero fill rule leaves holes empty and fills overlapping polygons as their union.
    Non-areal parts are ignored. Returns None when there is nothing to draw.
    """
    vertices, codes = [], []
    for geom in geometries:
        for poly in shapely.get_parts(np.asarray(geom, dtype=object)):
            if not isinstance(poly, shapely.Polygon) or poly.is_empty:
                continue
            poly = orient(poly, sign=1.0)  # exterior CCW, holes CW (works on Shapely 2.0 too)
            for ring in (poly.exterior, *poly.interiors):
                xy = np.asarray(ring.coords, dtype=float)
                if len(xy) < 4:  # a closed ring needs 3 distinct vertices + the repeat
                    continue
                ring_codes = np.full(len(xy), MplPath.LINETO, dtype=np.uint8)
                ring_codes[0] = MplPath.MOVETO
                ring_codes[-1] = MplPath.CLOSEPOLY
                vertices.append(xy)
                codes.append(ring_codes)
    if not vertices:
        return None
    return MplPath(np.concatenate(vertices), np.concatenate(codes))


def _fill(ax: Axes, geometries: Sequence[BaseGeometry], color: str, zorder: float) -> PathPatch | None:
    path = geometry_path(geometries)
    if path is None:
        return None
    patch = PathPatch(path, facecolor=color, edgecolor="none", linewidth=0, zorder=zorder)
    ax.add_patch(patch)
    return patch


def plot_map(ax: Axes, world: World, *, start: Sequence[float] | None = None,
             goal: Sequence[float] | None = None, margin: float = 0.02) -> list[PathPatch]:
    """Draw the workspace of ``world`` into a 2-D axes.

    Free space is white, obstacles (as given) and everything outside the border dark grey, and
    the margin added by ``world.robot_radius`` (inflated obstacles, shrunk border) light grey.
    ``start`` / ``goal`` ((2,) map units), when given, get a green circle / red star labelled
    for a legend. The axes get an equal aspect ratio and limits ``world.bounds`` widened by
    ``margin`` (a fraction of the extent) on every side.

    Returns the filled patches, bottom to top (the border, then each obstacle layer).
    """
    ax.set_facecolor(OBSTACLE_COLOR)
    patches = [
        _fill(ax, [world.original_border], INFLATION_COLOR, 0.0),
        _fill(ax, [world.border], FREE_COLOR, 0.1),
        _fill(ax, world.obstacles, INFLATION_COLOR, 0.2),
        _fill(ax, world.original_obstacles, OBSTACLE_COLOR, 0.3),
    ]
    xmin, ymin, xmax, ymax = world.bounds
    dx, dy = margin * (xmax - xmin), margin * (ymax - ymin)
    ax.set_xlim(xmin - dx, xmax + dx)
    ax.set_ylim(ymin - dy, ymax + dy)
    ax.set_aspect("equal")
    ax.set_xlabel("x (map units)")
    ax.set_ylabel("y (map units)")
    if start is not None:
        ax.plot(*np.asarray(start, dtype=float), marker="o", markersize=9, color="limegreen",
                markeredgecolor="black", linestyle="none", label="start", zorder=5)
    if goal is not None:
        ax.plot(*np.asarray(goal, dtype=float), marker="*", markersize=14, color="red",
                markeredgecolor="black", linestyle="none", label="goal", zorder=5)
    return [p for p in patches if p is not None]


# --------------------------------------------------------------------------- paths
def plot_paths(ax: Axes, paths: Sequence[np.ndarray], values: Sequence[float] | None = None,
               best: int | None = None, *, cmap: str = "viridis",
               colorbar_label: str | None = None, linewidth: float = 1.2,
               best_label: str = "best compromise") -> LineCollection:
    """Draw every path as a polyline, coloured by ``values``, the ``best`` one on top, thicker.

    Args:
        paths: M arrays of shape (N_k, 2), map units.
        values: (M,) the value each path is coloured by (e.g. one objective column); None draws
            all paths in one colour.
        best: index of the path to highlight (drawn 3× thicker in crimson with a black
            outline, labelled ``best_label``), or None.
        cmap: matplotlib colormap name for ``values``.
        colorbar_label: when given (and ``values`` too), add a colour bar with this label.
        linewidth: width of the ordinary paths, points.

    Returns the LineCollection of all paths (its array holds ``values``).
    """
    paths = [np.asarray(p, dtype=float).reshape(-1, 2) for p in paths]
    collection = LineCollection(paths, linewidths=linewidth, zorder=2, alpha=0.9)
    if values is not None:
        values = np.asarray(values, dtype=float).reshape(-1)
        if len(values) != len(paths):
            raise ValueError(f"values has {len(values)} entries for {len(paths)} paths")
        collection.set_array(values)
        collection.set_cmap(cmap)
        if len(values):
            collection.set_norm(Normalize(float(values.min()), float(values.max())))
    else:
        collection.set_color("tab:blue")
    ax.add_collection(collection)
    if best is not None:
        if not 0 <= best < len(paths):
            raise ValueError(f"best index {best} out of range for {len(paths)} paths")
        p = paths[best]
        ax.plot(p[:, 0], p[:, 1], color=BEST_COLOR, linewidth=3 * linewidth + 0.5, zorder=3,
                marker="o" if len(p) < 2 else None, label=best_label,
                path_effects=[patheffects.Stroke(linewidth=3 * linewidth + 2.5, foreground="black"),
                              patheffects.Normal()])
    if colorbar_label is not None and values is not None and ax.figure is not None:
        ax.figure.colorbar(collection, ax=ax, label=colorbar_label, shrink=0.85)
    return collection


# --------------------------------------------------------------------------- front
def plot_front(ax: Axes, objectives, best=None, *, label: str | None = None, color=None,
               marker: str = "o", ideal: Sequence[float] | None = None, colorbar: bool = True,
               size: float = 22.0) -> list[PathCollection]:
    """Scatter one or several Pareto sets in objective space.

    On a 3-D axes (``projection="3d"``) the points are (length, safety, smoothness); on a 2-D
    axes they are (length, safety). ``objectives`` is either one (M, 3) array (columns in
    ``OBJECTIVE_NAMES`` order) or a mapping ``label -> (M, 3) array`` drawing several labelled
    sets (e.g. one per algorithm, as the paper's MOEA-vs-PSO figures); then ``best`` and
    ``color`` may be mappings ``label -> index`` / ``label -> colour`` too, unset colours come
    from the property cycle ``C0, C1, ...`` and a legend is added.

    A single set on a 2-D axes with ``color=None`` is coloured by smoothness (with a colour bar
    unless ``colorbar=False``); otherwise each set gets one colour. ``best`` (an index into the
    set) is marked with a large crimson star, ``ideal`` ((3,) objective vector) with a gold
    star. Empty sets are skipped.

    Returns the scatter artists of the sets, in drawing order.
    """
    is_3d = getattr(ax, "name", "") == "3d"
    if isinstance(objectives, Mapping):
        artists = []
        best_map = best if isinstance(best, Mapping) else {}
        color_map = color if isinstance(color, Mapping) else {}
        for k, (set_label, objs) in enumerate(objectives.items()):
            artists += plot_front(ax, objs, best_map.get(set_label), label=str(set_label),
                                  color=color_map.get(set_label, f"C{k}"), marker=marker,
                                  colorbar=False, size=size)
        if ideal is not None:
            _plot_ideal(ax, ideal, is_3d)
        ax.legend(loc="best", fontsize="small")
        _label_front_axes(ax, is_3d)
        return artists

    objs = np.asarray(objectives, dtype=float).reshape(-1, 3)
    artists = []
    if len(objs):
        coords = objs.T if is_3d else objs[:, :2].T
        if color is None and not is_3d:
            sc = ax.scatter(*coords, c=objs[:, 2], cmap="viridis", s=size, marker=marker,
                            label=label, edgecolors="none", zorder=2)
            if colorbar and ax.figure is not None:
                ax.figure.colorbar(sc, ax=ax, label=OBJECTIVE_LABELS["smoothness"], shrink=0.85)
        else:
            sc = ax.scatter(*coords, color=color if color is not None else "C0", s=size,
                            marker=marker, label=label, edgecolors="none", zorder=2,
                            **({"depthshade": False} if is_3d else {}))
        artists.append(sc)
        if best is not None:
            if not 0 <= best < len(objs):
                raise ValueError(f"best index {best} out of range for {len(objs)} points")
            point = objs[best] if is_3d else objs[best, :2]
            ax.scatter(*point, marker="*", s=12 * size, color=BEST_COLOR, edgecolors="black",
                       linewidths=0.8, zorder=4,
                       label=f"best compromise ({label})" if label else "best compromise",
                       **({"depthshade": False} if is_3d else {}))
    if ideal is not None:
        _plot_ideal(ax, ideal, is_3d)
    _label_front_axes(ax, is_3d)
    return artists


def _plot_ideal(ax: Axes, ideal: Sequence[float], is_3d: bool) -> None:
    ideal = np.asarray(ideal, dtype=float).reshape(3)
    ax.scatter(*(ideal if is_3d else ideal[:2]), marker="*", s=260, color=IDEAL_COLOR,
               edgecolors="black", linewidths=0.8, zorder=4, label="ideal point",
               **({"depthshade": False} if is_3d else {}))


def _label_front_axes(ax: Axes, is_3d: bool) -> None:
    ax.set_xlabel(OBJECTIVE_LABELS[OBJECTIVE_NAMES[0]])
    ax.set_ylabel(OBJECTIVE_LABELS[OBJECTIVE_NAMES[1]])
    if is_3d:
        ax.set_zlabel(OBJECTIVE_LABELS[OBJECTIVE_NAMES[2]])


# --------------------------------------------------------------------------- figure
def result_figure(world: World, result: PlanResult, title: str | None = None, *,
                  color_by: str = "length", front: str = "3d",
                  best_label: str = "best compromise") -> Figure:
    """The two-panel figure of one run (see :func:`save_result_figure`), not yet saved;
    ``result.best_index`` is the path highlighted, called ``best_label``."""
    if color_by not in OBJECTIVE_NAMES:
        raise ValueError(f"color_by must be one of {OBJECTIVE_NAMES}, got {color_by!r}")
    if front not in ("2d", "3d"):
        raise ValueError(f"front must be '2d' or '3d', got {front!r}")
    fig = Figure(figsize=(13.0, 6.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax_map = fig.add_subplot(1, 2, 1)
    ax_front = fig.add_subplot(1, 2, 2, projection="3d" if front == "3d" else None)
    objectives = np.asarray(result.objectives, dtype=float).reshape(-1, 3)
    best = result.best_index if len(result.paths) else None

    plot_map(ax_map, world, start=result.start, goal=result.goal)
    plot_paths(ax_map, result.paths, objectives[:, OBJECTIVE_NAMES.index(color_by)], best,
               colorbar_label=OBJECTIVE_LABELS[color_by], best_label=best_label)
    ax_map.legend(loc="best", fontsize="small", framealpha=0.85)
    summary = f"{len(result.paths)} Pareto paths, coloured by {color_by}"
    if best is not None:
        b = objectives[best]
        summary += (f"\n{best_label} #{best}: length {b[0]:.6g}, safety {b[1]:.6g}, "
                    f"smoothness {b[2]:.3g}°")
    ax_map.set_title(summary, fontsize="medium")

    plot_front(ax_front, objectives, best, color="tab:blue" if front == "3d" else None,
               label="Pareto set")
    ax_front.set_title("front in objective space", fontsize="medium")
    if front == "3d":
        ax_front.legend(loc="upper right", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def save_result_figure(path: str | os.PathLike, world: World, result: PlanResult,
                       title: str | None = None, *, color_by: str = "length",
                       front: str = "3d", dpi: int = 110, format: str | None = None,
                       best_label: str = "best compromise") -> Path:
    """Write the figure of one run: left the map with every Pareto path, right the front.

    Left panel: :func:`plot_map` with start/goal, :func:`plot_paths` coloured by the objective
    ``color_by`` (``"length"``, ``"safety"`` or ``"smoothness"``, with a colour bar), the best
    compromise highlighted. Right panel: :func:`plot_front`, a 3-D (length, safety, smoothness)
    scatter (``front="3d"``, like the paper's Figs 9–13) or a 2-D length-vs-safety scatter
    coloured by smoothness (``front="2d"``), best marked.

    ``format`` (e.g. ``"png"``, ``"svg"``) defaults to the file extension, PNG when there is
    none; parent directories are created. Returns the path written.
    """
    path = Path(path)
    fig = result_figure(world, result, title, color_by=color_by, front=front,
                        best_label=best_label)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, format=format or path.suffix[1:].lower() or "png")
    return path
