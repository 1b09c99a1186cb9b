"""The run's observer as the mirror's robots: a spraying run's messages against what the run itself recorded."""

import cv2
import numpy as np
import pytest

from agritwin.fleet.messages import Telemetry
from agritwin.fleet.mirror.protocol import CameraFrame, WorkReport, decode, encode
from agritwin.fleet.mirror.run_feed import FeedParams, RunFeed
from agritwin.fleet.mirror.state import MirrorState
from agritwin.perception.strips import StripParams
from agritwin.robot.sprayer import SECONDS_PER_MINUTE, NozzleParams
from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

SPRAYING = """\
name: mirror-spray
seed: 15
duration_s: 20
spraying: true
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 3.5}
    perimeter: [[-3.5, -3.5], [8.5, -3.5], [8.5, 7.25], [-3.5, 7.25]]
    weeds: {density_per_m2: 6.0, patch_fraction: 0.5}
robots:
  - {id: r1, start_row: 2, speed_mps: 0.6}
outputs: {report: false}
"""


class Collect:
    def __init__(self):
        self.sent = []

    def send(self, msg):
        self.sent.append(decode(encode(msg)))  # what would go on the wire, checked both ways


@pytest.fixture(scope="module")
def spraying_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("feed") / "spray.yaml"
    path.write_text(SPRAYING)
    scenario, spec = load_scenario(path)
    sink = Collect()
    result = run_scenario(scenario, spec, observer=RunFeed(sink, params=FeedParams(frame_rate_hz=2.0)))
    return result, sink.sent


def test_telemetry_at_the_control_rate_follows_the_recorded_trajectory(spraying_run):
    result, sent = spraying_run
    tel = [m for m in sent if isinstance(m, Telemetry)]
    samples = result.records["r1"].samples
    assert len(tel) == len(samples)
    assert np.allclose([(m.stamp_s, m.x_m, m.y_m) for m in tel], [(s[0], s[2], s[3]) for s in samples])
    assert all(a.progress_pct <= b.progress_pct for a, b in zip(tel, tel[1:]) if a.row_id == b.row_id == 2)
    assert tel[-1].completed_rows == (2,) and result.metrics()["robots"]["r1"]["rows_completed"] == 1


def test_sprays_tanks_and_herbicide_agree_with_the_run(spraying_run):
    result, sent = spraying_run
    tel = [m for m in sent if isinstance(m, Telemetry)]
    work = [m for m in sent if isinstance(m, WorkReport)]
    events = [e for m in tel for e in m.spray_events]
    log = result.weeds["r1"]
    assert events, "a weedy row gets sprayed"
    assert {e.tank for e in events} <= {"broad", "narrow"}
    litres = sum(e.volume_l for e in events)
    used = 20.0 - tel[-1].tank_broad_l - tel[-1].tank_narrow_l  # two full 10 l tanks at the start
    assert litres == pytest.approx(used, rel=0.05)
    final = work[-1]
    assert final.source == "sim" and final.rows_assigned == (2,)
    assert final.herbicide_used_l == pytest.approx(used, abs=0.002)  # the last report is up to a second old
    # "Blanket": every section open whenever the robot was on its row, up to that report
    nozzle = NozzleParams()
    samples = [s for s in result.records["r1"].samples if s[0] <= final.stamp_s + 1e-9]
    on_row_s = sum(b[0] - a[0] for a, b in zip(samples, samples[1:]) if b[10] in ("row", "exit"))
    assert final.herbicide_blanket_l == pytest.approx(
        len(nozzle.section_lateral_m) * nozzle.flow_lpm * on_row_s / SECONDS_PER_MINUTE)
    assert used < final.herbicide_blanket_l <= log["litres_blanket"]  # the scoring's blanket spans the whole run
    state = MirrorState()
    for i, m in enumerate(sent, start=1):
        state.apply(type(m)(**{**m.__dict__, "seq": i}), now=0.0)
    view = state.robot_view("r1", 0.0)
    assert view["weeds_sprayed"]["broad"] + view["weeds_sprayed"]["narrow"] == len(events)


def test_frames_are_jpegs_with_the_rows_drawn(spraying_run):
    result, sent = spraying_run
    frames = [m for m in sent if isinstance(m, CameraFrame)]
    assert len(frames) >= 2 * int(result.sim_time_s) - 1
    img = cv2.imdecode(np.frombuffer(frames[len(frames) // 2].jpeg, np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (300, 400, 3)
    # the detection is drawn: its strip borders are white lines across the whole frame (draw_overlay)
    white_rows = ((img.min(axis=2) > 180).mean(axis=1) > 0.9).sum()
    assert white_rows >= StripParams().n_strips - 1
