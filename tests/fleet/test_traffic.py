"""Where another robot may be, on what the central unit has heard of it (agritwin/fleet/traffic.py, issue 17):
its newest report, the path it was driving then and the paths granted to it since, each only as far as it can
have driven. Pure geometry, no PyBullet."""

import math

import numpy as np
from shapely.geometry import LineString, Point

from agritwin.fleet.traffic import Grant, HeardReport, could_be, grants_since, margin_m

BOUND_M = 0.06


def _report(parked=False, stamp_s=10.0):
    return HeardReport(Point(0.0, 0.0), bound_m=BOUND_M, stamp_s=stamp_s, parked=parked)


def _margin(pieces, x, y):
    return margin_m(pieces, Point(x, y))


def test_a_parked_robot_granted_nothing_since_is_where_it_said_however_old_the_report():
    old = Grant(2.0, LineString([(-5.0, 0.0), (0.0, 0.0)]), BOUND_M)  # the path it had finished
    region = could_be(_report(parked=True), [old], 1000.0, max_speed_mps=0.5)
    assert math.isclose(_margin(region, 0.1, 0.0), 0.1 - BOUND_M)
    assert math.isclose(_margin(region, -4.0, 0.0), 4.0 - BOUND_M)


def test_a_moving_robot_is_on_the_path_it_was_driving_within_reach_of_its_report():
    path = LineString([(-5.0, 0.0), (5.0, 0.0)])
    region = could_be(_report(), [Grant(5.0, path, BOUND_M)], 12.0, max_speed_mps=0.5)  # 2 s old: 1 m
    assert _margin(region, 0.0, 0.9) > 0.8  # beside the path: out of reach
    assert _margin(region, 1.0, 0.0) < 0.0  # 1 m along it: in reach
    # Along it as far as reach + the report's bound (the report may be that far off), not beyond.
    assert _margin(region, 1.06, 0.0) <= 1e-9 and 0.0 < _margin(region, 1.2, 0.0) < 0.15
    # Either way along it (the report does not say which way it drives), never where age x speed cannot reach.
    assert _margin(region, -1.0, 0.0) < 0.0 and _margin(region, -3.0, 0.0) > 1.8


def test_a_path_granted_since_the_report_counts_only_as_far_as_driven_since_the_grant():
    """The regression of session 2: r2's report stamped 0.1 s, its row granted at 0.4 s, and traffic then took
    it for anywhere within age x speed, a disk growing without bound that held its neighbour at its start."""
    row = LineString([(0.0, 0.0), (6.0, 0.0), (9.15, 0.0)])  # the row and on to its parking spot
    heard = HeardReport(Point(0.0, 0.0), bound_m=BOUND_M, stamp_s=0.1, parked=True)
    log = [Grant(0.4, row, 0.08)]
    early = could_be(heard, log, 4.4, max_speed_mps=0.5)  # 2 m along it at most
    assert _margin(early, 2.0, 0.0) < 0.0 and math.isclose(_margin(early, 3.0, 0.0), 1.0 - 0.08)
    late = could_be(heard, log, 200.0, max_speed_mps=0.5)
    # However late: on the path (anywhere along it, it may have stalled), never off it: a row 1.5 m away is clear.
    assert _margin(late, 9.15, 0.0) < 0.0 and _margin(late, 4.0, 0.0) < 0.0
    assert math.isclose(_margin(late, 3.0, 1.5), 1.5 - 0.08)
    assert math.isclose(_margin(late, 12.0, 0.0), 12.0 - 9.15 - 0.08)


def test_every_grant_since_the_report_counts_from_its_own_grant_time():
    shift = LineString([(6.0, 0.0), (4.5, 0.0)])  # a make-way move back into the row
    turn = LineString([(4.5, 0.0), (7.0, 0.0), (7.0, 1.5), (0.0, 1.5)])
    heard = HeardReport(Point(6.0, 0.0), bound_m=BOUND_M, stamp_s=10.0, parked=True)
    region = could_be(heard, [Grant(11.0, shift, BOUND_M), Grant(20.0, turn, BOUND_M)], 22.0, max_speed_mps=1.0)
    assert _margin(region, 4.5, 0.0) < 0.0  # the move is done
    assert _margin(region, 6.4, 0.0) < 0.0 and _margin(region, 7.0, 1.0) > 0.3  # 2 m into the turn, no further


def test_the_log_keeps_the_grant_driven_at_the_report_and_those_since():
    log = [Grant(t, LineString([(t, 0.0), (t + 1.0, 0.0)]), BOUND_M) for t in (1.0, 5.0, 9.0)]
    assert [g.granted_s for g in grants_since(log, 6.0)] == [5.0, 9.0]
    assert [g.granted_s for g in grants_since(log, 0.5)] == [1.0, 5.0, 9.0]
    assert [g.granted_s for g in grants_since(log, 9.0)] == [5.0, 9.0]  # granted the tick it reported: since


def test_the_region_holds_the_whole_reach_disk_around_a_bend():
    """Clipping by a disk around the report: a point on the path within reach is never left out, whatever the
    path's shape (the polygon standing in for the disk holds the whole disk)."""
    angles = np.linspace(0.0, 2 * math.pi, 40)
    r_m = 1.0 + BOUND_M  # 2 s at 0.5 m/s, plus the report's bound: just within reach
    ring = LineString([(r_m * math.cos(a), r_m * math.sin(a)) for a in angles])
    region = could_be(_report(), [Grant(0.0, ring, BOUND_M)], 12.0, max_speed_mps=0.5)
    assert all(_margin(region, *xy) <= 1e-9 for xy in ring.coords)
