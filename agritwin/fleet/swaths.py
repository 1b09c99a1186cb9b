"""Stage 3, rows: every crop row cut into one piece per cell it crosses (row frame: rows are lines v = const).

Crop rows come from the field: either its explicit rows (row i at v = i·spacing, u from 0 to length_m) or, when
the field asks to be filled, every line of the lattice v = k·spacing that crosses the workable area. A row lying on
a cell boundary is given to the first cell in sweep order; pieces shorter than a robot can work are dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from shapely.geometry import LineString, Polygon

from agritwin.sim.field_spec import RowsSpec


@dataclass(frozen=True)
class CropRow:
    index: int  # the field's row number (row 0 is the right-most)
    v_m: float
    u_min_m: float
    u_max_m: float


@dataclass(frozen=True)
class RowPiece:
    id: int
    crop_row: int
    cell: int
    v_m: float
    u_start_m: float  # u_start < u_end: a piece's start is its end against the row direction
    u_end_m: float

    @property
    def length_m(self) -> float:
        return self.u_end_m - self.u_start_m


@dataclass(frozen=True)
class SwathParams:
    # Shorter pieces are not worth a pass: a robot body does not fit in them.
    min_piece_length_m: float = 0.5
    # Intervals of one row closer than this are the same interval (float dust on shared cell edges).
    overlap_tolerance_m: float = 1e-6


def crop_rows(rows: RowsSpec, *, v_range_m: tuple[float, float]) -> list[CropRow]:
    """The field's crop rows in the row frame. Fill: the lattice lines within v_range_m (the workable area's extent
    across the rows), renumbered from 0 at the right-most; explicit: the field's rows as given."""
    if not rows.fill:
        return [CropRow(i, i * rows.spacing_m, 0.0, rows.length_m) for i in range(rows.count)]
    k_lo = math.ceil(v_range_m[0] / rows.spacing_m)
    k_hi = math.floor(v_range_m[1] / rows.spacing_m)
    return [CropRow(k - k_lo, k * rows.spacing_m, -math.inf, math.inf) for k in range(k_lo, k_hi + 1)]


def _intervals(cell: Polygon, row: CropRow) -> list[tuple[float, float]]:
    minx, _, maxx, _ = cell.bounds
    lo, hi = max(minx, row.u_min_m), min(maxx, row.u_max_m)
    if hi <= lo:
        return []
    cut = cell.intersection(LineString([(lo, row.v_m), (hi, row.v_m)]))
    out = []
    for g in getattr(cut, "geoms", [cut]):
        if isinstance(g, LineString) and not g.is_empty:
            xs = [c[0] for c in g.coords]
            out.append((min(xs), max(xs)))
    return out


def _subtract(interval: tuple[float, float], taken: list[tuple[float, float]], tol: float) -> list[tuple[float, float]]:
    pieces = [interval]
    for t0, t1 in taken:
        nxt = []
        for a, b in pieces:
            if t1 <= a + tol or t0 >= b - tol:
                nxt.append((a, b))
                continue
            if t0 > a + tol:
                nxt.append((a, t0))
            if t1 < b - tol:
                nxt.append((t1, b))
        pieces = nxt
    return pieces


def row_pieces(cells: Sequence[Polygon], rows: Sequence[CropRow], *, params: SwathParams) -> tuple[list[RowPiece], int]:
    """Pieces in working order (cell by cell in sweep order, then across the rows, then along them) and the number
    of pieces dropped as too short."""
    taken: dict[int, list[tuple[float, float]]] = {}
    found: list[tuple[int, float, float, int, float]] = []
    dropped = 0
    for c, cell in enumerate(cells):
        _, miny, _, maxy = cell.bounds
        for row in rows:
            if not miny <= row.v_m <= maxy:
                continue
            for interval in _intervals(cell, row):
                for a, b in _subtract(interval, taken.get(row.index, []), params.overlap_tolerance_m):
                    taken.setdefault(row.index, []).append((a, b))
                    if b - a < params.min_piece_length_m:
                        dropped += 1
                        continue
                    found.append((c, row.v_m, a, row.index, b))
    found.sort()
    pieces = [RowPiece(id=i, crop_row=r, cell=c, v_m=v, u_start_m=a, u_end_m=b) for i, (c, v, a, r, b) in enumerate(found)]
    return pieces, dropped
