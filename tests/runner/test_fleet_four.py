"""Issue 6 acceptance: a 4-robot fleet on a 12-row field completes every row, none covered twice, no collisions.

scenarios/fleet-four.yaml with its rows shortened to 4 m so the test stays short (the full scenario is measured in
the README): rows from the coverage planner through the central unit over links losing 10 % of the messages."""

import pytest
import yaml

from agritwin.config import SCENARIOS_DIR
from scenario_run import run_scenario_dict  # tests/runner/scenario_run.py


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    data = yaml.safe_load((SCENARIOS_DIR / "fleet-four.yaml").read_text())
    data["field"]["overrides"]["rows"]["length_m"] = 4.0
    data["field"]["overrides"]["perimeter"] = [[-3.5, -3.5], [7.5, -3.5], [7.5, 11.75], [-3.5, 11.75]]
    data["render_workers"] = 0
    return run_scenario_dict(data, tmp_path_factory, "fleet-four")


def test_every_row_once_no_collisions(run):
    result, m = run
    rows = m["fleet"]["rows"]
    assert rows["total"] == 12 and rows["completed"] == 12 and rows["covered_twice"] == 0
    assert rows["driven"] == 12 and rows["driven_twice"] == 0
    assert m["clearance"]["contacts"] == 0 and m["clearance"]["min_robot_distance_m"] > 0.83
    assert result.all_done and m["fleet"]["makespan_s"] is not None


def test_each_robot_follows_its_rows_and_damages_nothing(run):
    _, m = run
    for rid, robot in m["robots"].items():
        assert robot["rows_completed"] == 3, rid
        assert robot["plants_damaged"] == 0, rid
        assert robot["cte_rms_m"] < 0.04, rid


def test_no_message_lost_or_applied_twice(run):
    msgs = run[1]["fleet"]["messages"]
    assert msgs["sent"] > 0 and msgs["lost"] == 0 and msgs["delivered"] == msgs["sent"]
    assert run[1]["fleet"]["link"]["uplink"]["lost"] > 0  # the links really lost messages
