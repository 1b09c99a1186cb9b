"""Headland traffic on what the central unit has heard (issue 17): another robot's position is its newest report
that came through its lossy link, and the clearance covers how far it may have driven since along the paths it
was granted (the regions themselves: tests/fleet/test_traffic.py). Stand-in loops, no PyBullet."""

import numpy as np

from agritwin.fleet.link import LinkParams
from agritwin.runner.fleet_run import HeadlandParams
from agritwin.runner.rtk import RtkParams
from test_fleet_make_way import LENGTH_M, TRAP, TRAP_TIMING, _run  # tests/runner/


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
