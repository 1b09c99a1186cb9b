"""`agritwin run --mirror`: a simulated 3-robot run streamed into a live mirror, then replayed from its trajectory;
and the run's side when the mirror is down, refuses the token, or comes up late."""

import json
import socket
import time

import pytest

from agritwin.cli import main
from agritwin.fleet.messages import Telemetry
from agritwin.fleet.mirror.client import ClientParams, MirrorClient
from agritwin.fleet.mirror.field_layout import layout_of, run_field
from agritwin.fleet.mirror.replay import read_metrics_beside, read_trajectory, replay_messages
from agritwin.fleet.mirror.server import MirrorServer, ServerParams
from agritwin.fleet.mirror.state import MirrorState
from agritwin.fleet.mirror.twin import TwinCamera
from agritwin.scenario import load_scenario

from .conftest import TOKEN, state
from .test_protocol_state import telemetry

SCENARIO = """\
name: mirror-three
seed: 3
duration_s: 25
field:
  file: demo-6rows.yaml
  overrides:
    rows: {count: 6, length_m: 3.0}
    perimeter: [[-3.5, -3.5], [7.5, -3.5], [7.5, 7.25], [-3.5, 7.25]]
robots:
  - {id: r1, start_row: 0, speed_mps: 1.0}
  - {id: r2, start_row: 2, speed_mps: 1.0}
  - {id: r3, start_row: 4, speed_mps: 1.0}
outputs: {report: false}
"""


def write_scenario(folder):
    path = folder / "three.yaml"
    path.write_text(SCENARIO)
    return path


def mirror_for(scenario_path, *, twin: bool = False) -> MirrorServer:
    scenario, spec = load_scenario(scenario_path)
    field = run_field(spec, scenario.seed)
    camera = TwinCamera(field, scenario.lighting, scenario.camera.model()) if twin else None
    return MirrorServer(MirrorState(layout_of(field)), token=TOKEN, params=ServerParams(port=0), twin=camera).start()


@pytest.fixture(scope="module")
def live_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("mirror_run")
    scenario = write_scenario(folder)
    srv = mirror_for(scenario)
    try:
        code = main(["run", str(scenario), "--mirror", srv.url, "--token", TOKEN, "--quiet", "--out",
                     str(folder / "out")])
        time.sleep(0.3)  # the last batch
        yield code, state(srv), folder / "out"
    finally:
        srv.close()


def test_the_runs_robots_rows_and_frames_reach_the_mirror(live_run, capsys):
    code, snap, out = live_run
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert sorted(snap["robots"]) == ["r1", "r2", "r3"]
    for rid, robot in snap["robots"].items():
        assert robot["source"] == "sim" and robot["mode"] == "done"
        assert len(robot["completed_rows"]) == metrics["robots"][rid]["rows_completed"] == 1
        assert robot["frame_seq"] >= 1  # camera frames came with the telemetry
        assert robot["rows_assigned"] == robot["completed_rows"]
    assert [r["status"] for r in snap["rows"]] == ["done", "waiting"] * 3
    # one telemetry message per robot per control tick (10 Hz) of the run
    ticks = round(metrics["sim"]["sim_time_s"] * 10)
    assert abs(snap["server"]["telemetry_accepted"] - 3 * ticks) <= 3
    assert snap["totals"]["rows_done"] == 3 and snap["totals"]["time_left_s"] == 0.0
    assert snap["totals"]["area_covered_m2"] == pytest.approx(3 * 3.0 * 0.75)
    assert snap["server"]["rejected_messages"] == 0


def test_a_replay_of_the_recorded_run_shows_the_same_rows_done(live_run):
    _, live, out = live_run
    scenario, spec = load_scenario(out.parent / "three.yaml")
    layout = layout_of(run_field(spec, scenario.seed))
    samples = read_trajectory(out / "trajectory.csv")
    timeline = replay_messages(samples, layout, metrics=read_metrics_beside(out / "trajectory.csv"))
    last = {}
    for _, msg in timeline:
        if isinstance(msg, Telemetry):
            last[msg.robot_id] = msg
    assert {rid: list(m.completed_rows) for rid, m in last.items()} == \
        {rid: r["completed_rows"] for rid, r in live["robots"].items()}
    srv = MirrorServer(MirrorState(layout), token=TOKEN, params=ServerParams(port=0)).start()
    try:
        duration = timeline[-1][0] - timeline[0][0]
        srv.start_replay(timeline, speed=duration / 0.5, name="trajectory.csv")
        for _ in range(100):
            snap = state(srv)
            if snap["server"]["replay"]["done"]:
                break
            time.sleep(0.05)
        time.sleep(0.1)
        snap = state(srv)
    finally:
        srv.close()
    assert snap["server"]["replay"]["done"]
    assert [r["status"] for r in snap["rows"]] == [r["status"] for r in live["rows"]]
    for rid, robot in snap["robots"].items():
        assert robot["source"] == "replay" and robot["tanks_l"] is None
        assert robot["pose"] == pytest.approx(live["robots"][rid]["pose"], abs=1e-3)


def test_a_bad_trajectory_file_is_one_clear_error(tmp_path, capsys):
    bad = tmp_path / "trajectory.csv"
    bad.write_text("time_s,robot\n0,r1\n")
    scenario = write_scenario(tmp_path)
    assert main(["mirror", "--scenario", str(scenario), "--replay", str(bad), "--port", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a trajectory.csv" in err[0]


def _one_error_line(capsys, argv) -> str:
    try:
        status = main(argv)
    except SystemExit as exc:  # the argument parser's own usage errors exit from inside main
        status = exc.code
    assert status == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    # A usage mistake caught by the argument parser names the sub-command too ("agritwin mirror: error: ...").
    assert len(err) == 1 and err[0].startswith(("agritwin: error: ", "agritwin mirror: error: ")) \
        and "Traceback" not in captured.err, err
    return err[0]


def test_bad_replay_files_and_options_are_one_clear_error(live_run, tmp_path, capsys):
    _, _, out = live_run
    scenario = write_scenario(tmp_path)
    base = ["mirror", "--scenario", str(scenario), "--port", "0", "--no-twin"]
    binary = tmp_path / "binary" / "trajectory.csv"
    binary.parent.mkdir()
    binary.write_bytes(b"\xff\xfe\x00\x81garbage\n")
    assert "not a trajectory.csv" in _one_error_line(capsys, base + ["--replay", str(binary)])
    # A row the field does not have, in the headland (no progress is computed there, yet it is refused).
    lines = (out / "trajectory.csv").read_text().splitlines()
    header, first = lines[0].split(","), lines[1].split(",")
    first[header.index("mode")], first[header.index("row_id")] = "turn", "77"
    wrong = tmp_path / "wrong" / "trajectory.csv"
    wrong.parent.mkdir()
    wrong.write_text("\n".join([lines[0], ",".join(first)] + lines[2:]) + "\n")
    assert "row 77 is not in the field" in _one_error_line(capsys, base + ["--replay", str(wrong)])
    # metrics.json beside a good trajectory, but not a run's metrics
    odd = tmp_path / "odd"
    odd.mkdir()
    (odd / "trajectory.csv").write_text((out / "trajectory.csv").read_text())
    for text, says in (("[1, 2]", "no \"robots\" object"),
                       ('{"robots": {"r1": {"plants_damaged": "many"}}}', "plants_damaged must be a number")):
        (odd / "metrics.json").write_text(text)
        assert says in _one_error_line(capsys, base + ["--replay", str(odd / "trajectory.csv")])
    assert "--replay-speed" in _one_error_line(capsys, base + ["--replay-speed", "nan"])
    assert "--seed: a seed must be in 0..2^63-1" in _one_error_line(capsys, base + ["--seed", "-1"])
    assert "--port: a TCP port is 0..65535" in _one_error_line(capsys, ["mirror", "--port", "99999", "--no-twin"])
    assert "not found" in _one_error_line(capsys, ["mirror", "--field", str(tmp_path / "missing.yaml")])


def test_a_run_goes_on_with_one_warning_when_the_mirror_is_down(tmp_path, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nobody listens here once closed
    scenario = write_scenario(tmp_path)
    code = main(["run", str(scenario), "--mirror", f"http://127.0.0.1:{port}", "--token", TOKEN, "--quiet",
                 "--duration", "1.0", "--out", str(tmp_path / "out")])
    assert code == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "mirror" in line]
    assert len(err) == 1 and err[0].startswith("agritwin: warning: mirror") and "goes on without it" in err[0]
    assert (tmp_path / "out" / "metrics.json").is_file()


def test_a_refused_token_stops_the_client_with_one_warning():
    srv = MirrorServer(MirrorState(), token=TOKEN, params=ServerParams(port=0)).start()
    warnings = []
    try:
        client = MirrorClient(srv.url, token="wrong", robot_ids=["r1", "r2"], warn=warnings.append)
        for _ in range(50):
            if client.error:
                break
            time.sleep(0.05)
        client.send(telemetry("r1"))  # ignored, never raises
        client.close()
    finally:
        srv.close()
    assert "401" in client.error and len(warnings) == 1
    assert srv.rejected_auth == 2 and srv.state.robots == {}


def test_the_client_connects_when_the_mirror_comes_up_late():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    warnings = []
    client = MirrorClient(f"http://127.0.0.1:{port}", token=TOKEN, robot_ids=["r1"], warn=warnings.append,
                          params=ClientParams(reconnect_delay_s=0.1, max_reconnect_delay_s=0.2))
    srv = None
    try:
        for k in range(5):
            client.send(telemetry("r1", x=float(k)))  # queued while the mirror is down
        time.sleep(0.3)
        srv = MirrorServer(MirrorState(), token=TOKEN, params=ServerParams(port=port)).start()
        for _ in range(100):
            if client.connected() == ["r1"]:
                break
            time.sleep(0.05)
        client.send(telemetry("r1", x=9.0))
        client.close()
        time.sleep(0.1)
        robot = state(srv)["robots"]["r1"]
    finally:
        if srv is not None:
            srv.close()
    assert len(warnings) == 1
    assert robot["messages"] == 6 and robot["pose"]["x_m"] == 9.0 and client.dropped == 0
