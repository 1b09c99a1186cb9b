"""Stage 2, cells: boustrophedon decomposition of the workable area, given in the row frame (x = u along the rows,
y = v across them).

The sweep line lies along the rows (v = const, the line a crop row follows) and advances across them, along v.
Events are the v of every vertex. Between consecutive events the area falls into trapezoids (every slice has the
same number of intervals there); a trapezoid joins the cell below it when the connectivity does not change, i.e.
it has exactly one neighbour below and that neighbour has exactly one neighbour above. Every slice of a cell is
therefore one interval: a crop row crosses a cell in one piece.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import MultiPolygon, Polygon, box
from shapely.ops import unary_union

from agritwin.fleet.headlands import as_polygonal


@dataclass(frozen=True)
class CellParams:
    # Vertices closer than this across the rows make one sweep event (buffered arcs give near-equal v's).
    event_merge_m: float = 1e-6
    # Shared edges shorter than this do not connect two trapezoids (touching corners are not a passage).
    min_shared_edge_m: float = 1e-6


def _event_levels(region: Polygon | MultiPolygon, merge_m: float) -> np.ndarray:
    ys = []
    for poly in getattr(region, "geoms", [region]):
        ys.append(np.asarray(poly.exterior.coords)[:, 1])
        ys.extend(np.asarray(ring.coords)[:, 1] for ring in poly.interiors)
    ys = np.unique(np.concatenate(ys))
    keep = np.concatenate([[True], np.diff(ys) > merge_m])
    levels = ys[keep]
    levels[-1] = ys[-1]  # the top level is the true maximum, so the last strip reaches it
    return levels


def _edge_interval(poly: Polygon, level: float, tol: float) -> tuple[float, float] | None:
    """The x-extent of the polygon's vertices on the line y = level (its top or bottom edge), if any."""
    xy = np.asarray(poly.exterior.coords)
    on = np.abs(xy[:, 1] - level) <= tol
    if not on.any():
        return None
    return float(xy[on, 0].min()), float(xy[on, 0].max())


def _connected(below: Polygon, above: Polygon, level: float, params: CellParams) -> bool:
    a = _edge_interval(below, level, params.event_merge_m)
    b = _edge_interval(above, level, params.event_merge_m)
    if a is None or b is None:
        return False
    return min(a[1], b[1]) - max(a[0], b[0]) > params.min_shared_edge_m


def boustrophedon_cells(region: Polygon | MultiPolygon, *, params: CellParams) -> tuple[Polygon, ...]:
    """Cells in sweep order (by the strip they start in, then along u). Row frame in, row frame out."""
    minx, miny, maxx, maxy = region.bounds
    levels = _event_levels(region, params.event_merge_m)
    strips: list[list[Polygon]] = []
    for y0, y1 in zip(levels[:-1], levels[1:]):
        piece = as_polygonal(region.intersection(box(minx - 1.0, y0, maxx + 1.0, y1)))
        parts = list(getattr(piece, "geoms", [piece])) if not piece.is_empty else []
        strips.append(sorted(parts, key=lambda p: (p.bounds[0], p.bounds[2])))
    cell_of: list[list[int]] = []
    members: list[list[Polygon]] = []
    for k, strip in enumerate(strips):
        ids = []
        prev = strips[k - 1] if k else []
        level = float(levels[k])
        for trap in strip:
            down = [j for j, p in enumerate(prev) if _connected(p, trap, level, params)]
            joined = None
            if len(down) == 1:
                below = prev[down[0]]
                ups = [t for t in strip if _connected(below, t, level, params)]
                if len(ups) == 1:
                    joined = cell_of[k - 1][down[0]]
            if joined is None:
                joined = len(members)
                members.append([])
            members[joined].append(trap)
            ids.append(joined)
        cell_of.append(ids)
    cells = []
    for parts in members:
        merged = as_polygonal(unary_union(parts))
        if isinstance(merged, MultiPolygon):  # float dust between strips; the parts do touch along shared edges
            merged = as_polygonal(unary_union([p.buffer(params.event_merge_m) for p in parts]).buffer(-params.event_merge_m))
        cells.append(merged)
    return tuple(cells)
