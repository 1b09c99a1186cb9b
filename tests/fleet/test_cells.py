"""Boustrophedon cells: counts on known shapes, the cells tile the area, every slice of a cell is one interval."""

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union

from agritwin.fleet.cells import CellParams, boustrophedon_cells

P = CellParams()


def _slices_are_single_intervals(cell, n=50):
    minx, miny, maxx, maxy = cell.bounds
    for v in np.linspace(miny, maxy, n + 2)[1:-1]:
        cut = cell.intersection(LineString([(minx - 1, v), (maxx + 1, v)]))
        assert len(getattr(cut, "geoms", [cut])) == 1, f"slice at v={v} is not one interval"


def _check_tiling(region, cells):
    assert unary_union(cells).symmetric_difference(region).area < 1e-6
    assert sum(c.area for c in cells) == pytest.approx(region.area, rel=1e-9)
    for c in cells:
        _slices_are_single_intervals(c)


def test_convex_polygon_is_one_cell():
    region = Polygon([(0, 0), (30, -5), (40, 10), (10, 20)])
    cells = boustrophedon_cells(region, params=P)
    assert len(cells) == 1
    _check_tiling(region, cells)


def test_a_hole_makes_four_cells():
    # Below, left of, right of and above the hole.
    region = box(0, 0, 20, 20).difference(box(8, 8, 12, 12))
    cells = boustrophedon_cells(region, params=P)
    assert len(cells) == 4
    _check_tiling(region, cells)


def test_a_u_shape_opening_up_makes_three_cells():
    region = Polygon([(0, 0), (30, 0), (30, 20), (20, 20), (20, 8), (10, 8), (10, 20), (0, 20)])
    cells = boustrophedon_cells(region, params=P)
    assert len(cells) == 3  # the base and the two arms
    _check_tiling(region, cells)


def test_a_round_hole_with_many_vertices_still_makes_four_cells():
    region = box(0, 0, 20, 20).difference(Polygon(LineString([(10, 10), (10, 10.001)]).buffer(3.0, quad_segs=16).exterior))
    cells = boustrophedon_cells(region, params=P)
    assert len(cells) == 4
    _check_tiling(region, cells)


def test_separate_parts_are_separate_cells():
    region = box(0, 0, 5, 5).union(box(10, 2, 15, 9))
    cells = boustrophedon_cells(region, params=P)
    assert len(cells) == 2
    _check_tiling(region, cells)
