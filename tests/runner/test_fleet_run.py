"""Fleet runs in PyBullet: robots keep clear of each other in shared headlands (issue 6), on what the central unit
has heard (issue 17).

Two robots on a 4-row field of 6 m rows: r1 works rows 0, 1 and r2 rows 2, 3, so r1's second row runs beside
r2's first (0.75 m apart, less than a robot's 0.83 m outer width). r2's link is down while it drives and parks at
the end of its first row: it waits parked deep in the headland; r1 works row 0 meanwhile (1.5 m from r2's path),
but row 1 only once r2 is heard again (until then r2 may be anywhere on the path it was granted)."""

import numpy as np
import pytest
from scenario_run import run_scenario_dict  # tests/runner/scenario_run.py


SCENARIO = {
    "name": "fleet-headland-test", "seed": 5, "duration_s": 130, "render_workers": 0,
    "field": {"file": "demo-6rows.yaml",
              "overrides": {"headland_width_m": 3.5, "perimeter": [[-3.5, -3.5], [9.5, -3.5], [9.5, 5.75], [-3.5, 5.75]],
                            "rows": {"count": 4, "length_m": 6.0}}},
    "fleet": {"link": {"latency_s": 0.3, "jitter_s": 0.15, "loss": 0.3}, "outages_s": {"r2": [[2.0, 42.0]]},
              "offline_policy": "hold", "lost_after_s": 60.0},
    "robots": [{"id": "r1", "speed_mps": 0.5}, {"id": "r2", "speed_mps": 0.5}],
}
# 40 s (120 s until session 3: the same behaviour, simulated for 200 s), shorter than lost_after_s: r2 keeps its
# rows and resumes.
OUTAGE = (2.0, 42.0)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return run_scenario_dict(SCENARIO, tmp_path_factory, "fleet")


def test_every_row_done_exactly_once_and_no_contacts(run):
    result, m = run
    assert m["fleet"]["rows"]["completed"] == 4 and m["fleet"]["rows"]["covered_twice"] == 0
    assert m["fleet"]["rows"]["driven"] == 4 and m["fleet"]["rows"]["driven_twice"] == 0
    assert m["fleet"]["coverage_fraction"] == 1.0
    # The last row is reported done after the outage (r2 resumes then) and before the run ends.
    assert OUTAGE[1] < m["fleet"]["makespan_s"] <= m["sim"]["sim_time_s"]
    assert m["clearance"]["contacts"] == 0
    assert m["clearance"]["min_robot_distance_m"] > 0.83


def test_messages_at_most_once_under_30_percent_loss(run):
    msgs = run[1]["fleet"]["messages"]
    assert run[1]["fleet"]["link"]["downlink"]["lost"] > 0  # the link really lost messages
    # Each message applied at most once; the run stops when every robot is done, which may leave the last
    # message (an ack-less status) counted as not delivered.
    assert msgs["delivered"] + msgs["lost"] == msgs["sent"] and msgs["lost"] <= 1


def test_held_robot_parks_clear_of_its_neighbours_row_end(run):
    """r2, held during its outage, waits deep in the headland past row 2's end, not beside row 1's end. r1 works
    row 0 during the outage (before session 3 it waited at its start until r2 reported again: traffic took a
    robot granted a path after its last report for anywhere within age x top speed) and row 1, beside r2's path,
    only after r2 is heard again."""
    result, _ = run
    from agritwin.runner.fleet_run import HeadlandParams, headland_layout
    from agritwin.robot.control import ControlParams
    layout = headland_layout(HeadlandParams(), headland_width_m=result.field.spec.headland_width_m,
                             control=ControlParams())
    row_end_x = float(result.field.rows[2].centerline[-1][0])
    held = [s for s in result.records["r2"].samples if s[10] == "wait" and OUTAGE[0] + 5 < s[0] < OUTAGE[1]]
    assert held
    assert min(s[2] for s in held) - row_end_x >= layout.park_m[-1] - 0.1
    r1_rows = [(s[0], s[11]) for s in result.records["r1"].samples if s[10] == "row"]
    assert {row for t, row in r1_rows if t < OUTAGE[1]} == {0}
    assert min(t for t, row in r1_rows if row == 1) > OUTAGE[1]
    assert result.records["r1"].samples[-1][10] == "done"


def test_hold_policy_no_row_started_while_offline(run):
    result, _ = run
    modes = [(s[0], s[10], s[11]) for s in result.records["r2"].samples]
    # r2 ends its first row inside the outage; it must not leave that row end before the link is back.
    waiting = [t for t, mode, _ in modes if mode == "wait" and OUTAGE[0] < t < OUTAGE[1]]
    assert waiting
    after_wait = [t for t, mode, _ in modes if waiting[0] < t < OUTAGE[1] and mode != "wait"]
    assert not after_wait
    # Link back: it resumes with its next row (row 3), which nobody else took.
    resumed = [(t, row) for t, mode, row in modes if t >= OUTAGE[1] and mode == "row"]
    assert resumed and resumed[0][1] == 3


def test_parking_layout_needs_room_for_turns_and_parked_robots():
    from agritwin.robot.control import ControlParams
    from agritwin.runner.fleet_run import HeadlandParams, headland_layout
    wide = headland_layout(HeadlandParams(), headland_width_m=3.5, control=ControlParams())
    deep, shallow = wide.park_m
    assert deep == pytest.approx(3.5 - 0.3 - 0.05) and shallow == pytest.approx(deep - 0.9)
    assert wide.turn_zone_m == pytest.approx(shallow - 0.9 - 0.25)
    # Neighbours parked deep and shallow on 0.75 m rows pass the traffic check with room for parking a little off
    # their spots (at a 0.75 m stagger they were 1.06 m apart against 1.02 m needed: the lost-robot test failed on
    # a neighbour parked 7 cm long).
    params, fix_bound_m = HeadlandParams(), 0.06
    apart_m = float(np.hypot(0.75, deep - shallow))
    assert apart_m - (params.clearance_m + 2 * fix_bound_m) >= 0.1
    # 3 m leaves no room for a U-turn in front of parked robots: robots then wait at their exit points.
    narrow = headland_layout(HeadlandParams(), headland_width_m=3.0, control=ControlParams())
    assert narrow.park_m == () and narrow.turn_zone_m is None


def test_headland_params_are_checked():
    from agritwin.errors import ProtocolError
    from agritwin.runner.fleet_run import HeadlandParams
    with pytest.raises(ProtocolError, match="clearance_m"):
        HeadlandParams(clearance_m=0.0)
