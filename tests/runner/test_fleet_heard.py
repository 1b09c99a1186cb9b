"""Headland traffic on what the central unit has heard (issue 17): another robot's position is its newest report
that came through its lossy link, and the clearance covers how far it may have driven since (age × top speed,
only along its granted path when it is on one). Pure geometry and stand-in loops, no PyBullet."""

import math

import numpy as np
from shapely.geometry import LineString, Point

from agritwin.fleet.link import LinkParams
from agritwin.runner.fleet_run import HeadlandParams, HeardReport, could_be
from agritwin.runner.rtk import RtkParams
from test_fleet_make_way import LENGTH_M, TRAP, TRAP_TIMING, _run  # tests/runner/


def _report(parked=False, on_path=False, stamp_s=10.0):
    return HeardReport(Point(0.0, 0.0), bound_m=0.06, stamp_s=stamp_s, parked=parked, on_path=on_path)


def test_a_parked_robot_is_where_it_said_however_old_the_report():
    region = could_be(_report(parked=True), 100.0, max_speed_mps=0.5, granted_path=None)
    assert region.distance(Point(0.1, 0.0)) == 0.1


def test_a_moving_robot_may_be_anywhere_within_age_times_speed():
    region = could_be(_report(), 12.0, max_speed_mps=0.5, granted_path=None)  # 2 s old: 1 m
    for angle in np.linspace(0.0, 2 * math.pi, 13):
        # The region holds the whole 1 m disk (never less), and not much more.
        assert region.distance(Point(math.cos(angle), math.sin(angle))) < 1e-9
        assert 0.0 < region.distance(Point(1.02 * math.cos(angle), 1.02 * math.sin(angle))) <= 0.02


def test_a_robot_on_its_granted_path_is_only_on_that_path():
    path = LineString([(-5.0, 0.0), (5.0, 0.0)])
    region = could_be(_report(on_path=True), 12.0, max_speed_mps=0.5, granted_path=path)
    assert region.distance(Point(0.0, 0.9)) > 0.85  # beside the path: out of reach
    assert region.distance(Point(1.0, 0.0)) < 1e-9  # 1 m along it: in reach
    # Along it as far as reach + the report's bound (the report may be that far off), not beyond.
    assert region.distance(Point(1.06, 0.0)) < 1e-9 and 0.12 < region.distance(Point(1.2, 0.0)) < 0.15


def test_late_and_lost_reports_still_keep_robots_apart():
    """The trap of test_fleet_make_way over a link that delays reports 0.3 ± 0.15 s and loses 30 % of them, with
    RTK noise and outages: traffic judges on stale reports, so robots wait longer, but the field is finished and
    they never come within the clearance."""
    link = LinkParams(latency_s=0.3, jitter_s=0.15, loss=0.3)
    harness, _, log = _run(*TRAP, until_s=150.0, rtk=RtkParams(outage_interval_s=20.0), link=link,
                           **TRAP_TIMING)
    assert harness.all_rows_done()
    assert harness.links["r1"].uplink.stats.lost_random > 0
    gaps = [np.hypot(e["r1"][2].x_m - e["r2"][2].x_m, e["r1"][2].y_m - e["r2"][2].y_m) for e in log
            if max(e["r1"][2].x_m, e["r2"][2].x_m) > LENGTH_M]
    assert gaps and min(gaps) >= HeadlandParams().clearance_m
