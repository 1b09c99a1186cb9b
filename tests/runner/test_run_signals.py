"""`agritwin run` stopped from outside (issue 19): Ctrl-C any number of times and SIGTERM write a consistent
`interrupted: true` result; a kill -9 leaves a trajectory of whole lines, flushed at every control tick."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agritwin.runner.simrun import TRAJECTORY_COLUMNS

SCENARIO = Path("scenarios/quickstart.yaml").read_text().replace(
    "file: demo-6rows.yaml", f"file: {Path('assets/fields/demo-6rows.yaml').resolve()}").replace(
    "width_px: 400\n  height_px: 300", "width_px: 96\n  height_px: 72")
STARTED_ROWS = 3
WAIT_S = 300  # a wait until, not a timing: a loaded machine starts a run slowly

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")


def trajectory_rows(path: Path) -> list[list[str]]:
    if not path.exists():
        return []
    with path.open(newline="") as fh:
        return list(csv.reader(fh))[1:]


def start(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(Path.cwd())}
    proc = subprocess.Popen([sys.executable, "-m", "agritwin.cli", "run", str(scenario), "--out", str(out),
                             "--quiet", "--duration", "600"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    deadline = time.monotonic() + WAIT_S
    while len(trajectory_rows(out / "trajectory.csv")) < STARTED_ROWS:
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline, "the run did not start recording"
        time.sleep(0.2)
    return proc, out


def check_interrupted(proc, out, status):
    try:
        assert proc.wait(WAIT_S) == status, proc.stderr.read()
    finally:
        proc.kill()
    assert "Traceback" not in proc.stderr.read()
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["sim"]["interrupted"] is True
    rows = trajectory_rows(out / "trajectory.csv")
    assert all(len(r) == len(TRAJECTORY_COLUMNS) for r in rows)
    times = [float(r[0]) for r in rows]
    assert times == sorted(times) and len(set(times)) == len(times)  # one robot: each tick once, none lost
    # The result and the trajectory tell the same run.
    assert abs(times[-1] - metrics["sim"]["sim_time_s"]) < 0.2
    assert (out / "report.png").stat().st_size > 0
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "report.png", "trajectory.csv"]


def test_ctrl_c_three_times_still_writes_the_result(tmp_path):
    proc, out = start(tmp_path)
    for _ in range(3):
        proc.send_signal(signal.SIGINT)
        time.sleep(0.1)
    check_interrupted(proc, out, 130)


def test_sigterm_writes_the_result(tmp_path):
    proc, out = start(tmp_path)
    proc.send_signal(signal.SIGTERM)
    check_interrupted(proc, out, 128 + signal.SIGTERM)


def test_kill_9_leaves_whole_lines_written_as_the_run_went(tmp_path):
    proc, out = start(tmp_path)
    before = len(trajectory_rows(out / "trajectory.csv"))
    time.sleep(1.5)
    proc.kill()
    proc.wait(WAIT_S)
    rows = trajectory_rows(out / "trajectory.csv")
    assert len(rows) >= before >= STARTED_ROWS
    # A line cut in half by the kill is possible only at the very end.
    assert all(len(r) == len(TRAJECTORY_COLUMNS) for r in rows[:-1])
    assert not (out / "metrics.json").exists()  # no result claims to be complete


def test_a_signal_while_the_run_winds_down_keeps_its_results(tmp_path):
    """A Ctrl-C in the teardown after a normal finish (closing render workers, scoring) is noted, not raised: the
    run's figures are kept and it is not marked interrupted."""
    from agritwin.runner.simrun import run_scenario
    from agritwin.runner.stop import stop_signals
    from agritwin.scenario import load_scenario

    path = tmp_path / "s.yaml"
    path.write_text(SCENARIO)
    scenario, field = load_scenario(path)
    with stop_signals() as signals:
        def wind_down():
            signals.wind_down()
            os.kill(os.getpid(), signal.SIGINT)

        result = run_scenario(scenario, field, duration_s=1.0, winding_down=wind_down)
    assert signals.received == 1 and not result.interrupted
    assert result.metrics()["robots"]["r1"]["distance_m"] > 0
