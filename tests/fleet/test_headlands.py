"""Headlands: the inner area, the obstacle margins, and clear errors for polygons that cannot be planned."""

import pytest

from agritwin.errors import ScenarioError
from agritwin.fleet.headlands import HeadlandParams, headlands

SQUARE = [(0, 0), (20, 0), (20, 10), (0, 10)]


def test_inner_area_is_the_field_shrunk_by_the_headland():
    area = headlands(SQUARE, [], params=HeadlandParams(width_m=2.0, obstacle_margin_m=1.0))
    assert area.inner.bounds == pytest.approx((2, 2, 18, 8))
    assert area.workable.area == pytest.approx(16 * 6)


def test_obstacles_are_cut_out_with_their_margin():
    pond = [(9, 4), (11, 4), (11, 6), (9, 6)]
    area = headlands(SQUARE, [pond], params=HeadlandParams(width_m=1.0, obstacle_margin_m=1.0))
    hole = area.inner.area - area.workable.area
    # A 2×2 square grown by 1 m with rounded corners: 4 + 4·2·1 + π·1².
    assert hole == pytest.approx(4 + 8 + 3.14159, rel=0.01)
    assert area.workable.distance(area.obstacles[0]) == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("perimeter, obstacles, message", [
    ([(0, 0), (10, 10), (10, 0), (0, 10)], [], r"perimeter: not a simple polygon"),
    ([(0, 0), (5, 0), (10, 0)], [], r"perimeter:"),
    (SQUARE, [[(18, 8), (25, 8), (25, 12)]], r"obstacles\[0\]: the obstacle is not inside"),
    (SQUARE, [[(5, 5), (6, 6), (6, 5), (5, 6)]], r"obstacles\[0\]: not a simple polygon"),
    ([(0, 0), (4, 0), (4, 4), (0, 4)], [], r"headland_width_m: .* leaves nothing"),
])
def test_bad_polygons_name_the_key(perimeter, obstacles, message):
    with pytest.raises(ScenarioError, match=message):
        headlands(perimeter, obstacles, params=HeadlandParams(width_m=2.0, obstacle_margin_m=1.0))
