"""Fleet runs in PyBullet: robots keep clear of each other in shared headlands (issue 6).

Two robots on a 4-row field of 6 m rows: r1 works rows 0, 1 and r2 rows 2, 3, so r1's second row runs beside
r2's first (0.75 m apart, less than a robot's 0.83 m outer width). r2's link is down while it waits at the end of
its first row: r1 must wait at the headland until r2 has left, or they would touch."""

import pytest
import yaml

from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

SCENARIO = {
    "name": "fleet-headland-test", "seed": 5, "duration_s": 120, "render_workers": 0,
    "field": {"file": "demo-6rows.yaml",
              "overrides": {"perimeter": [[-3.5, -3.5], [9.5, -3.5], [9.5, 5.75], [-3.5, 5.75]],
                            "rows": {"count": 4, "length_m": 6.0}}},
    "fleet": {"link": {"latency_s": 0.3, "jitter_s": 0.15, "loss": 0.3}, "outages_s": {"r2": [[2.0, 50.0]]},
              "offline_policy": "hold", "lost_after_s": 60.0},
    "robots": [{"id": "r1", "speed_mps": 0.5}, {"id": "r2", "speed_mps": 0.5}],
}
OUTAGE = (2.0, 50.0)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("fleet") / "scenario.yaml"
    path.write_text(yaml.safe_dump(SCENARIO))
    scenario, field = load_scenario(path)
    result = run_scenario(scenario, field)
    return result, result.metrics()


def test_every_row_done_exactly_once_and_no_contacts(run):
    result, m = run
    assert m["fleet"]["rows"]["completed"] == 4 and m["fleet"]["rows"]["covered_twice"] == 0
    assert m["clearance"]["contacts"] == 0
    assert m["clearance"]["min_robot_distance_m"] > 0.83


def test_messages_at_most_once_under_30_percent_loss(run):
    msgs = run[1]["fleet"]["messages"]
    assert run[1]["fleet"]["link"]["downlink"]["lost"] > 0  # the link really lost messages
    # Each message applied at most once; the run stops when every robot is done, which may leave the last
    # message (an ack-less status) counted as not delivered.
    assert msgs["delivered"] + msgs["lost"] == msgs["sent"] and msgs["lost"] <= 1


def test_r1_waits_in_the_headland_for_r2(run):
    assert run[1]["fleet"]["headland_blocked_ticks"]["r1"] > 0


def test_hold_policy_no_row_started_while_offline(run):
    result, _ = run
    modes = [(s[0], s[10], s[11]) for s in result.records["r2"].samples]
    # r2 ends its first row inside the outage; it must not leave that row end before the link is back.
    waiting = [t for t, mode, _ in modes if mode == "wait" and OUTAGE[0] < t < OUTAGE[1]]
    assert waiting
    after_wait = [t for t, mode, _ in modes if waiting[0] < t < OUTAGE[1] and mode != "wait"]
    assert not after_wait


def test_headland_params_are_checked():
    from agritwin.errors import ProtocolError
    from agritwin.runner.fleet_run import HeadlandParams
    with pytest.raises(ProtocolError, match="clearance_m"):
        HeadlandParams(clearance_m=0.0)
