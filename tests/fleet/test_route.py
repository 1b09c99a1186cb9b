"""Turn-length estimates and lawnmower routes."""

import math

import pytest

from agritwin.fleet.route import lawnmower, turn_length_m
from agritwin.fleet.swaths import RowPiece
from agritwin.robot.turns import TurnParams

T = TurnParams(turn_radius_m=1.0, min_turn_radius_m=0.375)


def test_u_turn_between_neighbouring_rows_is_a_semicircle():
    assert turn_length_m(0.75, 0.0, params=T) == pytest.approx(math.pi * 0.375)
    assert turn_length_m(2.0, 0.0, params=T) == pytest.approx(math.pi * 1.0)


def test_wide_turn_adds_the_straight_and_the_offset_along_the_rows():
    assert turn_length_m(-5.0, 3.0, params=T) == pytest.approx(math.pi + 3.0 + 3.0)


def test_rows_closer_than_two_radii_take_an_omega_turn():
    w, r = 0.5, 0.375
    alpha = math.atan2(math.sqrt(4 * r * r - (w / 2 + r) ** 2), w / 2 + r)
    assert turn_length_m(w, 0.0, params=T) == pytest.approx(r * (math.pi + 4 * alpha))
    assert turn_length_m(w, 0.0, params=T) > math.pi * w / 2


def test_lawnmower_alternates_and_sums_rows_and_turns():
    pieces = [RowPiece(i, i, 0, 0.75 * i, 0.0, 10.0 + i) for i in range(3)]
    route = lawnmower(pieces, first_forward=False, params=T)
    assert [p.forward for p in route.passes] == [False, True, False]
    # Turns: at the u = 0 ends (both start there), then at the far ends 11 and 12 apart by 1 m.
    assert route.turn_lengths_m == pytest.approx((math.pi * 0.375, math.pi * 0.375 + 1.0))
    assert route.path_length_m == pytest.approx(10 + 11 + 12 + sum(route.turn_lengths_m))
