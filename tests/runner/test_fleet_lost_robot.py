"""A robot that breaks down for good (issue 6): the central unit marks it lost and the others complete its rows,
past it where it stands in the headland, without touching it or each other.

Three robots on a 6-row field of 6 m rows, two rows each; r3 breaks down at its first headland stop, with one of its
rows left."""

import pytest
from scenario_run import run_scenario_dict  # tests/runner/scenario_run.py


SCENARIO = {
    "name": "fleet-lost-robot-test", "seed": 8, "duration_s": 150, "render_workers": 0,
    "field": {"file": "demo-6rows.yaml",
              "overrides": {"headland_width_m": 3.5, "perimeter": [[-3.5, -3.5], [9.5, -3.5], [9.5, 7.25], [-3.5, 7.25]],
                            "rows": {"count": 6, "length_m": 6.0}}},
    "fleet": {"link": {"latency_s": 0.2, "jitter_s": 0.1, "loss": 0.2}, "failures_s": {"r3": 5.0},
              "offline_policy": "hold", "lost_after_s": 10.0},
    "robots": [{"id": "r1", "speed_mps": 0.5}, {"id": "r2", "speed_mps": 0.5}, {"id": "r3", "speed_mps": 0.5}],
}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return run_scenario_dict(SCENARIO, tmp_path_factory, "fleet-lost")


def test_lost_robot_is_marked_lost_and_its_rows_are_done_by_the_others(run):
    result, m = run
    fleet = m["fleet"]
    assert fleet["robots"]["r3"]["status"] == "lost"
    assert fleet["robots"]["r3"]["rows_completed"] == 1
    assert fleet["rows"]["reassigned"] >= 1
    assert fleet["rows"]["completed"] == 6 and fleet["rows"]["covered_twice"] == 0
    assert fleet["rows"]["driven"] == 6 and fleet["rows"]["driven_twice"] == 0
    assert fleet["robots"]["r1"]["rows_completed"] + fleet["robots"]["r2"]["rows_completed"] == 5
    assert result.all_done is False  # r3 never finishes: the run ends when every robot still alive is done
    assert m["sim"]["sim_time_s"] < SCENARIO["duration_s"]


def test_no_contacts_with_the_broken_down_robot(run):
    _, m = run
    assert m["clearance"]["contacts"] == 0
    assert m["clearance"]["min_robot_distance_m"] > 0.83
