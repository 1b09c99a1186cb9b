"""The whole loop in PyBullet: camera → navigation unit → controller → wheels, on one simulated clock."""

import json
import subprocess
import sys

import pytest

from agritwin.runner.outputs import write_all
from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario


@pytest.fixture(scope="module")
def quickstart(tmp_path_factory):
    scenario, field = load_scenario("scenarios/quickstart.yaml")
    result = run_scenario(scenario, field)
    out = tmp_path_factory.mktemp("quickstart")
    return result, write_all(result, out), out


def test_robot_completes_a_row_turns_in_the_headland_and_follows_the_next(quickstart):
    result, metrics, _ = quickstart
    r1 = metrics["robots"]["r1"]
    assert result.all_done and r1["rows_completed"] == 2
    modes = [s[10] for s in result.records["r1"].samples]
    assert "turn" in modes and modes.index("turn") < len(modes) - 1 - modes[::-1].index("row")
    # The turn stays inside the headland: beyond the row ends by less than the field's headland width.
    spec = result.field.spec
    xs = [s[2] for s in result.records["r1"].samples]
    assert max(xs) < spec.rows.length_m + spec.headland_width_m - 0.3


def test_row_following_accuracy_and_no_crop_damage(quickstart):
    r1 = quickstart[1]["robots"]["r1"]
    assert r1["cte_rms_m"] <= 0.02 and r1["cte_p95_m"] <= 0.04
    assert r1["map_error_rms_m"] > 0.002  # the map it followed was not the field (default sowing error)
    assert r1["plants_damaged"] == 0


def test_outputs_are_written(quickstart):
    _, metrics, out = quickstart
    assert json.loads((out / "metrics.json").read_text())["robots"]["r1"]["rows_completed"] == 2
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["time_s", "robot", "x_m", "y_m", "yaw_rad"] and "cte_m" in header
    assert (out / "report.png").stat().st_size > 10000
    assert metrics["sim"]["real_time_factor"] > 0


def _strip_wall(m):
    m = json.loads(json.dumps(m))
    del m["sim"]["wall_time_s"], m["sim"]["real_time_factor"]
    return m


def test_same_scenario_and_seed_give_identical_metrics():
    scenario, field = load_scenario("scenarios/weedy.yaml")
    # A hard start at 1 m/s pitches the robot, so the camera sees ground beyond its level footprint.
    scenario = scenario.model_copy(update={"robots": [r.model_copy(update={"speed_mps": 1.0}) for r in scenario.robots]})
    a = run_scenario(scenario, field, duration_s=5.0).metrics()
    b = run_scenario(scenario, field, duration_s=5.0).metrics()
    assert _strip_wall(a) == _strip_wall(b)
    c = run_scenario(scenario, field, duration_s=5.0, seed=scenario.seed + 1).metrics()
    assert _strip_wall(a) != _strip_wall(c)


def test_interrupted_run_keeps_what_it_recorded(tmp_path):
    scenario, field = load_scenario("scenarios/straight.yaml")

    def interrupt(t, total, wall):
        if t > 2.0:
            raise KeyboardInterrupt

    result = run_scenario(scenario, field, progress=interrupt)
    metrics = write_all(result, tmp_path)
    assert result.interrupted and metrics["sim"]["interrupted"]
    assert 2.0 < metrics["sim"]["sim_time_s"] < 3.0
    rows = (tmp_path / "trajectory.csv").read_text().splitlines()
    assert len(rows) > 20


def test_cli_run_on_a_bad_scenario_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(open("scenarios/quickstart.yaml").read().replace("speed_mps: 0.5", "speed_mps: 0.5\n    colour: red"))
    out = subprocess.run([sys.executable, "-m", "agritwin.cli", "run", str(bad), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "robots[0].colour: unknown key" in out.stderr


def test_ctrl_c_on_the_cli_still_writes_the_outputs(tmp_path):
    import signal
    import time

    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "agritwin.cli", "run", "scenarios/straight.yaml", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The progress bar (not a TTY: one line per 10 %) shows the run has started stepping.
    line = proc.stderr.readline()
    while line and "simulated" not in line:
        line = proc.stderr.readline()
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    stdout, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["sim"]["interrupted"] and metrics["sim"]["sim_time_s"] > 0
    assert len((out / "trajectory.csv").read_text().splitlines()) > 2 and "INTERRUPTED" in stdout


def test_render_workers_give_a_deterministic_run_like_one_process():
    scenario, field = load_scenario("scenarios/four-robots.yaml")
    scenario = scenario.model_copy(update={"robots": scenario.robots[:2]})
    pooled = [run_scenario(scenario, field, duration_s=3.0).metrics() for _ in range(2)]
    assert _strip_wall(pooled[0]) == _strip_wall(pooled[1])
    inline = run_scenario(scenario.model_copy(update={"render_workers": 0}), field, duration_s=3.0).metrics()
    for rid, r in inline["robots"].items():
        # Robot bodies in the workers do not turn their wheels: a few pixels may differ, the driving must not.
        assert abs(pooled[0]["robots"][rid]["cte_rms_m"] - r["cte_rms_m"]) < 0.003
        assert pooled[0]["robots"][rid]["samples"] == r["samples"]
