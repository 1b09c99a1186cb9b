"""Row pieces: explicit rows clipped to the cells, fill rows on the lattice, each stretch of row given once."""

import pytest
from shapely.geometry import box

from agritwin.fleet.cells import CellParams, boustrophedon_cells
from agritwin.fleet.swaths import CropRow, SwathParams, crop_rows, row_pieces
from agritwin.sim.field_spec import RowsSpec

HOLE = box(0, 0, 20, 6).difference(box(8, 2, 12, 4))


def test_explicit_rows_are_the_fields_rows():
    rows = crop_rows(RowsSpec(spacing_m=0.5, count=4, length_m=12.0), v_range_m=(-100, 100))
    assert [(r.index, r.v_m, r.u_min_m, r.u_max_m) for r in rows] == [(i, 0.5 * i, 0.0, 12.0) for i in range(4)]


def test_fill_rows_cover_the_range_on_the_lattice():
    rows = crop_rows(RowsSpec(spacing_m=0.75, fill=True), v_range_m=(-1.0, 2.0))
    assert [r.v_m for r in rows] == pytest.approx([-0.75, 0.0, 0.75, 1.5])
    assert [r.index for r in rows] == [0, 1, 2, 3]


def test_rows_through_a_hole_become_one_piece_per_cell_and_are_clipped_to_their_length():
    cells = boustrophedon_cells(HOLE, params=CellParams())
    rows = [CropRow(i, 0.5 + i, 1.0, 19.0) for i in range(5)]  # v = 0.5 … 4.5; rows 2 and 3 cross the hole
    pieces, dropped = row_pieces(cells, rows, params=SwathParams())
    assert dropped == 0
    by_row = {}
    for p in pieces:
        by_row.setdefault(p.crop_row, []).append((round(p.u_start_m, 9), round(p.u_end_m, 9)))
    assert by_row[0] == [(1.0, 19.0)] and by_row[4] == [(1.0, 19.0)]
    assert sorted(by_row[2]) == [(1.0, 8.0), (12.0, 19.0)] and sorted(by_row[3]) == [(1.0, 8.0), (12.0, 19.0)]
    assert len({p.cell for p in pieces if p.crop_row == 2}) == 2


def test_a_row_on_a_cell_boundary_is_given_once():
    cells = boustrophedon_cells(HOLE, params=CellParams())
    rows = [CropRow(0, 2.0, 0.0, 20.0), CropRow(1, 4.0, 0.0, 20.0)]  # exactly on the hole's bottom and top edges
    pieces, _ = row_pieces(cells, rows, params=SwathParams())
    for i in (0, 1):
        spans = sorted((p.u_start_m, p.u_end_m) for p in pieces if p.crop_row == i)
        assert sum(b - a for a, b in spans) == pytest.approx(20.0)
        assert all(a1 >= b0 - 1e-9 for (_, b0), (a1, _) in zip(spans, spans[1:]))  # no overlap


def test_short_pieces_are_dropped_and_counted():
    cells = boustrophedon_cells(box(0, 0, 10, 2).union(box(0, 2, 0.3, 4)), params=CellParams())
    pieces, dropped = row_pieces(cells, [CropRow(0, 1.0, 0, 10), CropRow(1, 3.0, 0, 10)], params=SwathParams())
    assert [p.crop_row for p in pieces] == [0] and dropped == 1
