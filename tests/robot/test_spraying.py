"""Spot spraying without the physics: a kinematic robot drives a row of a weedy field, synthetic detections are
made from the truth projected into the camera (with noise, misses and class errors), the tracker and the
scheduler run on board, and the sprays are scored against the truth. Plus unit tests of the pieces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agritwin.camera_model import CameraModel
from agritwin.perception.weeds import WeedDetection
from agritwin.robot.sprayer import NozzleParams, ScheduleParams, SpotSprayer, to_robot_frame
from agritwin.robot.weed_tracker import TrackerParams, WeedTracker, detections_to_ground
from agritwin.scenario import load_field_spec
from agritwin.sim.field import KIND_BROAD, KIND_NARROW, build_field
from agritwin.scoring.spray import ScoringParams, Trajectory, score_spraying
from agritwin.types import Pose2D

DEMO = "assets/fields/demo-6rows.yaml"
ROW = 2
SPEED_MPS = 0.5
CONTROL_HZ = 10.0
TRUTH_HZ = 100.0
RIM_SAMPLES = 12
# The four-section boom of the scheduler's unit tests below (the default boom has ten narrower sections).
FOUR_SECTIONS = dict(section_lateral_m=(-0.32625, -0.22875, 0.22875, 0.32625), footprint_width_m=0.0975,
                     footprint_length_m=0.05, flow_lpm=0.4)


def weedy_field(seed: int, density: float = 5.0):
    # Rows planted as planned: these runs drive a scripted straight path along the row's start line, not the
    # closed loop that follows the planted row (a sowing wobble would move the crop under the boom's band).
    spec = load_field_spec(DEMO, {"rows": {"length_m": 15.0}, "weeds": {"density_per_m2": density,
                                                                          "patch_fraction": 0.5},
                                  "sowing": {"pass_offset_sd_m": 0, "pass_heading_sd_deg": 0,
                                             "wobble_amplitude_m": 0}})
    return build_field(spec, rng=np.random.default_rng(seed), seed=seed)


def true_pose(t: float, row_y: float, *, wobble_m: float) -> Pose2D:
    """Along +x at constant speed from x = -0.6, weaving ±wobble_m about the row over a 4 m period."""
    x = -0.6 + SPEED_MPS * t
    k = 2 * math.pi / 4.0
    return Pose2D(x, row_y + wobble_m * math.sin(k * x), math.atan(wobble_m * k * math.cos(k * x)))


def synthetic_detections(fm, pose: Pose2D, camera: CameraModel, rng, *, miss: float, flip: float,
                         noise_px: float) -> list[WeedDetection]:
    """Boxes of the weed cylinders (rim on the ground and at the plant's height) seen from `pose`."""
    pl = fm.plants
    weeds = np.flatnonzero((pl.kind == KIND_BROAD) | (pl.kind == KIND_NARROW))
    rel = to_robot_frame(pl.xy[weeds], pose)
    near = (rel[:, 0] > 0.2) & (rel[:, 0] < 2.5) & (np.abs(rel[:, 1]) < 1.5)
    out = []
    a = np.linspace(0, 2 * math.pi, RIM_SAMPLES, endpoint=False)
    circle = np.stack([np.cos(a), np.sin(a)], axis=1)
    for i, xy in zip(weeds[near], rel[near]):
        rim = xy + pl.radius_m[i] * circle
        pts = np.concatenate([np.c_[rim, np.zeros(RIM_SAMPLES)], np.c_[rim, np.full(RIM_SAMPLES, pl.height_m[i])]])
        uv, front = camera.project_robot_points(pts)
        if not front.all():
            continue
        uv = uv + rng.normal(0, noise_px, 2)
        x0, y0 = np.floor(uv.min(axis=0) + 0.5)
        x1, y1 = np.floor(uv.max(axis=0) + 0.5)
        if x0 < 0 or y0 < 0 or x1 > camera.width_px - 1 or y1 > camera.height_px - 1 or rng.random() < miss:
            continue
        kind = "broad" if pl.kind[i] == KIND_BROAD else "narrow"
        if rng.random() < flip:
            kind = "narrow" if kind == "broad" else "broad"
        out.append(WeedDetection(int(x0), int(y0), int(x1 - x0 + 1), int(y1 - y0 + 1), kind,
                                 float(rng.uniform(0.55, 1.0)), 0))
    return out


def drive_and_spray(fm, *, seed: int, row: int = ROW, miss: float = 0.2, flip: float = 0.1, noise_px: float = 1.0,
                    wobble_m: float = 0.02, odo_scale: float = 1.0, tank_l: float = 10.0,
                    nozzle: NozzleParams = NozzleParams()):
    rng = np.random.default_rng(seed)
    camera = CameraModel()
    row_y = float(fm.rows[row].centerline[0, 1])
    tracker = WeedTracker(camera, TrackerParams())
    sprayer = SpotSprayer(nozzle, ScheduleParams(), {"broad": tank_l, "narrow": tank_l})
    duration = (fm.spec.rows.length_m + 1.2) / SPEED_MPS
    start = true_pose(0.0, row_y, wobble_m=wobble_m)

    def odometry(p: Pose2D) -> Pose2D:  # a wheel-scale error: odometry stretches the distance driven
        return Pose2D(start.x_m + odo_scale * (p.x_m - start.x_m), p.y_m, p.yaw_rad)

    commands = []
    for k in range(int(duration * CONTROL_HZ)):
        t = k / CONTROL_HZ
        pose = true_pose(t, row_y, wobble_m=wobble_m)
        dets = synthetic_detections(fm, pose, camera, rng, miss=miss, flip=flip, noise_px=noise_px)
        tracker.update(dets, frame_pose=odometry(pose), t_s=t)
        tracker.prune(odometry(pose))
        row_offset = float(to_robot_frame(np.array([[pose.x_m, row_y]]), pose)[0, 1])
        commands += sprayer.schedule(tracker.confirmed(), t_s=t, pose=odometry(pose), speed_mps=SPEED_MPS,
                                     row_offset_m=row_offset + rng.normal(0, 0.005))
    # The scored stretch: the row itself, robot centre from its start to its end.
    t_truth = np.arange(0.6 / SPEED_MPS, (fm.spec.rows.length_m + 0.6) / SPEED_MPS, 1 / TRUTH_HZ)
    poses = [true_pose(t, row_y, wobble_m=wobble_m) for t in t_truth]
    traj = Trajectory(t_truth, np.array([[p.x_m, p.y_m] for p in poses]), np.array([p.yaw_rad for p in poses]))
    return score_spraying(fm.plants, traj, sprayer.log, nozzle=nozzle, params=ScoringParams()), sprayer, commands


COUNTS = ("weeds_in_band", "weeds_sprayed_right_tank", "weeds_sprayed_wrong_tank", "weeds_missed",
          "crop_plants_passed", "crop_plants_sprayed", "litres_used", "litres_blanket")


def combined(metrics: list[dict]) -> dict:
    """The counts of several rows summed, and the acceptance fractions of the sums."""
    m = {k: sum(x[k] for x in metrics) for k in COUNTS}
    m["right_tank_fraction"] = m["weeds_sprayed_right_tank"] / m["weeds_in_band"]
    m["crop_sprayed_fraction"] = m["crop_plants_sprayed"] / m["crop_plants_passed"]
    m["herbicide_saving_fraction"] = 1 - m["litres_used"] / m["litres_blanket"]
    return m


def drive_rows(fm, rows, **kw) -> dict:
    return combined([drive_and_spray(fm, row=r, seed=100 + r, **kw)[0] for r in rows])


@pytest.fixture(scope="module")
def weedy_run():
    fm = weedy_field(15)
    return drive_and_spray(fm, seed=1)


def test_acceptance_on_four_weedy_rows_at_half_a_metre_per_second():
    m = drive_rows(weedy_field(15), (1, 2, 3, 4))
    assert m["weeds_in_band"] >= 60
    assert m["right_tank_fraction"] >= 0.95
    assert m["crop_sprayed_fraction"] <= 0.03
    assert m["herbicide_saving_fraction"] >= 0.80
    assert m["weeds_in_band"] == m["weeds_sprayed_right_tank"] + m["weeds_sprayed_wrong_tank"] + m["weeds_missed"]


def test_one_row_reports_every_metric_and_no_tank_event(weedy_run):
    m, sprayer, commands = weedy_run
    assert not sprayer.events and len(commands) >= m["weeds_sprayed_right_tank"] // 3
    assert m["litres_used"] == pytest.approx(sum(m["litres_by_tank"].values()), abs=1e-4)
    assert 0 < m["weed_cover_fraction_in_band"] < 0.1 and m["band_width_m"] == pytest.approx(0.39)


def test_commands_are_disjoint_per_valve_and_latency_compensated(weedy_run):
    _, sprayer, commands = weedy_run
    nozzle = sprayer.nozzle
    for v in {c.valve for c in commands}:
        own = sorted((c for c in commands if c.valve == v), key=lambda c: c.open_s)
        assert all(a.close_s <= b.open_s + 1e-12 for a, b in zip(own, own[1:]))
    assert sum(i.litres for i in sprayer.log) == pytest.approx(
        sum(nozzle.litres(i.end_s - i.start_s) for i in sprayer.log), rel=1e-9)


def test_without_latency_compensation_weeds_are_missed():
    """The same run with a valve far slower than the scheduler believes: the spray lands behind the weeds."""
    fm = weedy_field(15)
    good, _, _ = drive_and_spray(fm, seed=1)
    slow = NozzleParams(open_latency_s=0.0, close_latency_s=0.0)
    m, sprayer, _ = drive_and_spray(fm, seed=1, nozzle=slow)
    assert m["right_tank_fraction"] >= 0.95  # zero latency, scheduled for zero: fine
    # Now shift every logged spray by a 0.4 s latency (20 cm at 0.5 m/s, beyond the margins) the scheduler did not
    # know.
    from dataclasses import replace
    late = [replace(i, start_s=i.start_s + 0.4, end_s=i.end_s + 0.4) for i in sprayer.log]
    row_y = float(fm.rows[ROW].centerline[0, 1])
    t = np.arange(1.2, 31.2, 0.01)
    poses = [true_pose(x, row_y, wobble_m=0.02) for x in t]
    traj = Trajectory(t, np.array([[p.x_m, p.y_m] for p in poses]), np.array([p.yaw_rad for p in poses]))
    bad = score_spraying(fm.plants, traj, late, nozzle=slow, params=ScoringParams())
    assert bad["right_tank_fraction"] < 0.5 < good["right_tank_fraction"]


def test_a_small_tank_runs_dry_is_reported_and_stops_spraying():
    fm = weedy_field(15)
    m, sprayer, commands = drive_and_spray(fm, seed=1, tank_l=0.01)
    assert {e[1] for e in sprayer.events} == {"tank broad empty", "tank narrow empty"}
    assert sprayer.is_empty("broad") and sprayer.is_empty("narrow")
    for tank in ("broad", "narrow"):
        assert sum(i.litres for i in sprayer.log if i.tank == tank) == pytest.approx(0.01)
        t_empty = min(t for t, e in sprayer.events if tank in e)
        assert all(i.end_s <= t_empty + 1e-9 for i in sprayer.log if i.tank == tank)
    # The score counts only the sprays inside the scored stretch (the row); a weed near the row start is sprayed
    # before it.
    assert 0.015 < m["litres_used"] <= 0.02 + 1e-4 and m["weeds_missed"] > m["weeds_in_band"] // 2


def test_odometry_scale_error_of_one_percent_keeps_the_acceptance():
    m = drive_rows(weedy_field(16), (1, 3), odo_scale=1.01)
    assert m["right_tank_fraction"] >= 0.95 and m["crop_sprayed_fraction"] <= 0.03


# -- unit tests ----------------------------------------------------------------------------------------------------

def test_ground_projection_of_a_box_recovers_the_weed():
    camera = CameraModel()
    pose = Pose2D(2.0, 1.0, math.radians(30))
    weed_robot = np.array([0.9, 0.2])
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    field_xy = np.array([pose.x_m + c * weed_robot[0] - s * weed_robot[1],
                         pose.y_m + s * weed_robot[0] + c * weed_robot[1]])
    a = np.linspace(0, 2 * math.pi, 24, endpoint=False)
    rim = weed_robot + 0.05 * np.stack([np.cos(a), np.sin(a)], axis=1)
    uv, _ = camera.ground_to_pixels(rim)
    (x0, y0), (x1, y1) = np.floor(uv.min(axis=0) + 0.5), np.floor(uv.max(axis=0) + 0.5)
    det = WeedDetection(int(x0), int(y0), int(x1 - x0 + 1), int(y1 - y0 + 1), "broad", 0.9, 0)
    g = detections_to_ground([det], camera=camera, frame_pose=pose)
    assert np.linalg.norm(g.xy[0] - field_xy) < 0.01 and g.radius_m[0] == pytest.approx(0.05, abs=0.01)


def test_box_edges_cut_at_the_leaf_height_recover_a_raised_rim():
    """A rosette whose rim is 3 cm above the ground: projected to the ground its box lands too far ahead and out;
    cut at 3 cm it comes back."""
    camera = CameraModel()
    pose = Pose2D(0.0, 0.0, 0.0)
    weed = np.array([1.0, 0.3])
    a = np.linspace(0, 2 * math.pi, 48, endpoint=False)
    rim = np.c_[weed + 0.05 * np.stack([np.cos(a), np.sin(a)], axis=1), np.full(48, 0.03)]
    uv, _ = camera.project_robot_points(rim)
    (x0, y0), (x1, y1) = np.floor(uv.min(axis=0) + 0.5), np.floor(uv.max(axis=0) + 0.5)
    det = WeedDetection(int(x0), int(y0), int(x1 - x0 + 1), int(y1 - y0 + 1), "broad", 0.9, 0)
    flat = detections_to_ground([det], camera=camera, frame_pose=pose)
    raised = detections_to_ground([det], camera=camera, frame_pose=pose, edge_height_m=(0.03, 0.0))
    assert np.linalg.norm(flat.xy[0] - weed) > 0.02
    assert np.linalg.norm(raised.xy[0] - weed) < 0.01 and raised.radius_m[0] == pytest.approx(0.05, abs=0.01)


def test_tracker_merges_frames_gates_and_votes():
    camera = CameraModel()
    tracker = WeedTracker(camera, TrackerParams(min_hits=2))

    def box(u, kind, score=0.9):
        return WeedDetection(u, 100, 12, 10, kind, score, 0)

    pose = Pose2D(0.0, 0.0, 0.0)
    tracker.update([box(100, "broad"), box(300, "narrow")], frame_pose=pose, t_s=0.0)
    assert len(tracker.tracks) == 2 and tracker.confirmed() == []
    g = detections_to_ground([box(100, "broad")], camera=camera, frame_pose=pose)
    # The robot moved 5 cm forward: the same ground point now sits lower in the image; give it the same field xy.
    moved = Pose2D(0.05, 0.0, 0.0)
    uv, _ = camera.ground_to_pixels(to_robot_frame(g.xy, moved))
    shift = int(round(uv[0, 1] - (100 + 9)))
    tracker.update([WeedDetection(100, 100 + shift, 12, 10, "narrow", 0.6, 0)], frame_pose=moved, t_s=0.1)
    assert len(tracker.tracks) == 2
    t0 = next(t for t in tracker.tracks if t.hits == 2)
    assert t0.kind == "broad"  # 0.9 broad vs 0.6 narrow
    tracker.prune(Pose2D(5.0, 0.0, 0.0))
    assert tracker.tracks == []


class _Track:
    def __init__(self, xy, kind="broad", radius=0.05, id_=0):
        self.id, self.xy, self.kind, self.radius_m = id_, np.asarray(xy, float), kind, radius
        self.kinds = (kind,)


def test_scheduler_opens_early_by_the_latency_and_covers_the_weed():
    nozzle = NozzleParams(open_latency_s=0.05, close_latency_s=0.02, **FOUR_SECTIONS)
    sp = SpotSprayer(nozzle, ScheduleParams(margin_m=0.02, lateral_margin_m=0.0, commit_horizon_s=10.0),
                     {"broad": 1.0, "narrow": 1.0})
    weed = _Track([1.28, 0.225])  # 1 m ahead of the boom, over section 2 (0.18..0.2775)
    cmds = sp.schedule([weed], t_s=0.0, pose=Pose2D(0.0, 0.0, 0.0), speed_mps=0.5)
    assert [(c.section, c.tank) for c in cmds] == [(2, "broad")]
    c = cmds[0]
    a, b = c.physical_interval(nozzle)
    # Spray from when the footprint's front edge (0.305) meets the weed's rear edge (1.21) to when its back edge
    # (0.255) leaves the weed's front edge (1.35).
    assert a == pytest.approx((1.21 - 0.305) / 0.5) and b == pytest.approx((1.35 - 0.255) / 0.5)
    assert c.open_s == pytest.approx(a - 0.05) and c.close_s == pytest.approx(b - 0.02)
    assert sp.schedule([weed], t_s=0.1, pose=Pose2D(0.05, 0.0, 0.0), speed_mps=0.5) == []  # once per track


def test_scheduler_waits_for_the_horizon_and_keeps_off_the_crop_row():
    sp = SpotSprayer(NozzleParams(**FOUR_SECTIONS), ScheduleParams(commit_horizon_s=0.2, row_clearance_m=0.12,
                                                                  lateral_margin_m=0.01),
                     {"broad": 1.0, "narrow": 1.0})
    far = _Track([2.0, -0.3], kind="narrow", id_=1)
    assert sp.schedule([far], t_s=0.0, pose=Pose2D(0.0, 0.0, 0.0), speed_mps=0.5) == []
    cmds = sp.schedule([far], t_s=3.3, pose=Pose2D(1.65, 0.0, 0.0), speed_mps=0.5)
    assert {(c.section, c.tank) for c in cmds} == {(0, "narrow"), (1, "narrow")}
    # The robot is 6 cm left of the row: the row line is at y = -0.06, section 1 (-0.27..-0.165) gets too close.
    sp2 = SpotSprayer(NozzleParams(**FOUR_SECTIONS), ScheduleParams(commit_horizon_s=10.0, band_tolerance_m=0.0),
                      {"broad": 1.0, "narrow": 1.0})
    cmds = sp2.schedule([_Track([1.0, -0.2])], t_s=0.0, pose=Pose2D(0.0, 0.0, 0.0), speed_mps=0.5, row_offset_m=-0.06)
    assert cmds == []


def test_footprint_geometry_and_valves():
    n = NozzleParams()
    fp = n.footprints()
    assert fp.shape == (10, 4) and np.allclose(fp[:, 1] - fp[:, 0], 0.03) and np.allclose(fp[:, 3] - fp[:, 2], 0.039)
    assert fp[5, 2] == pytest.approx(0.18) and fp[9, 3] == pytest.approx(0.375) and fp[0, 2] == pytest.approx(-0.375)
    assert [n.valve(s, t) for s in range(10) for t in n.tanks] == list(range(20))
    with pytest.raises(ValueError, match="32 valves"):
        NozzleParams(section_lateral_m=tuple(0.01 * i for i in range(17)))
    with pytest.raises(ValueError, match="unknown tank"):
        n.valve(0, "fungicide")
    with pytest.raises(ValueError, match="no level"):
        SpotSprayer(n, ScheduleParams(), {"broad": 1.0})
