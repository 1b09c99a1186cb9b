"""Differential spraying with real detections: rendered frames → SprayController → score_spraying.

Usage: .venv/bin/python benchmarks/spray_eval.py [--rows 1 2 3 4] [--densities 5 12] [--seed 15] [--diagnose]
                                                [--preset default|before] [--sections-per-side N]
A weedy `demo-6rows` (15 m rows, half the weeds in patches, field seed --seed), a kinematic robot at 0.5 m/s
weaving ±2 cm about each row (no physics, no robot body in view), frames rendered at 15 fps, the on-board chain
(`SprayController.step`: detect_rows → row_guidance → detect_weeds → tracker → scheduler) at 10 Hz with the newest
frame and its true pose, sprays scored against the truth over the rows. Prints one table line per density (rows
summed); --diagnose adds, per missed weed, why (see `why_missed`). Deterministic from the seeds.
--preset before: the boom, scheduler and tracker before issue 5's second round (four 9.75 cm sections, no
partial-box weighting, no radius gain, no mixed-patch rule, the newest row offset as is), for the before/after
table of docs/weeds.md; --sections-per-side: the default boom with N equal sections a side (flow per nozzle scaled
to keep litres per sprayed m²).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agritwin.camera_model import CameraModel  # noqa: E402
from agritwin.perception.weeds.regions import vegetation_mask  # noqa: E402
from agritwin.perception.weeds.unit import WeedParams  # noqa: E402
from agritwin.robot.sprayer import (NozzleParams, RowOffsetFilter, RowOffsetParams, ScheduleParams,  # noqa: E402
                                    SpotSprayer, SprayController, symmetric_boom, to_robot_frame)
from agritwin.robot.weed_tracker import TrackerParams, WeedTracker  # noqa: E402
from agritwin.scenario import load_field_spec  # noqa: E402
from agritwin.sim.camera import SimCamera, look_transform  # noqa: E402
from agritwin.sim.field import KIND_BROAD, KIND_CROP, KIND_NARROW, build_field  # noqa: E402
from agritwin.sim.lighting import LightingSpec  # noqa: E402
from agritwin.scoring.spray import ScoringParams, Trajectory, score_spraying  # noqa: E402
from agritwin.sim.world import World  # noqa: E402
from agritwin.types import Pose2D  # noqa: E402

DEMO = "assets/fields/demo-6rows.yaml"
ROW_LENGTH_M = 15.0
SPEED_MPS = 0.5
CONTROL_HZ = 10.0
TRUTH_HZ = 100.0
WOBBLE_M = 0.02
WOBBLE_PERIOD_M = 4.0
START_X_M = -0.6
TANK_L = 10.0
COUNTS = ("weeds_in_band", "weeds_sprayed_right_tank", "weeds_sprayed_wrong_tank", "weeds_missed",
          "crop_plants_passed", "crop_plants_sprayed", "litres_used", "litres_blanket")
# Diagnosis: a track this close to a weed is that weed's track.
TRACK_MATCH_M = 0.08
BAND_INNER_M, BAND_OUTER_M = 0.18, 0.375
# The stages as they were before the narrow boom (commit e1f8059): 4 × 9.75 cm sections, 0.4 l/min each.
PRESETS = {
    "default": (NozzleParams(), ScheduleParams(), TrackerParams(), RowOffsetParams()),
    "before": (NozzleParams(section_lateral_m=(-0.32625, -0.22875, 0.22875, 0.32625), footprint_width_m=0.0975,
                            footprint_length_m=0.05, flow_lpm=0.4),
               ScheduleParams(margin_m=0.025, lateral_margin_m=0.01, band_tolerance_m=0.0),
               TrackerParams(partial_weight=1.0, radius_gain=(1.0, 1.0), mixed_share=1.0),
               RowOffsetParams(limit_m=math.inf, window=1)),
}


def true_pose(t: float, row_y: float) -> Pose2D:
    x = START_X_M + SPEED_MPS * t
    k = 2 * math.pi / WOBBLE_PERIOD_M
    return Pose2D(x, row_y + WOBBLE_M * math.sin(k * x), math.atan(WOBBLE_M * k * math.cos(k * x)))


def weedy_field(seed: int, density: float):
    spec = load_field_spec(DEMO, {"rows": {"length_m": ROW_LENGTH_M},
                                  "weeds": {"density_per_m2": density, "patch_fraction": 0.5}})
    return build_field(spec, rng=np.random.default_rng(seed), seed=seed)


class FrameDiagnosis:
    """Per frame, for every weed whose centre is in view: detected (a detection box is its blob's box) or why not."""

    def __init__(self, fm, camera: CameraModel, params: WeedParams) -> None:
        self.fm, self.camera, self.params = fm, camera, params
        self.weeds = np.flatnonzero((fm.plants.kind == KIND_BROAD) | (fm.plants.kind == KIND_NARROW))
        self.crops = np.flatnonzero(fm.plants.kind == KIND_CROP)
        self.reasons: dict[int, Counter] = {}

    def frame(self, rgb: np.ndarray, pose: Pose2D, detections) -> None:
        pl, cam = self.fm.plants, self.camera
        rel = to_robot_frame(pl.xy[self.weeds], pose)
        near = (rel[:, 0] > 0.2) & (rel[:, 0] < 3.0) & (np.abs(rel[:, 1]) < 1.5)
        if not near.any():
            return
        uv, front = cam.ground_to_pixels(rel[near])
        mask = vegetation_mask(rgb, params=self.params.regions)
        _, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        crel = to_robot_frame(pl.xy[self.crops], pose)
        cuv, cfront = cam.ground_to_pixels(crel)
        h, w = labels.shape
        cin = cfront & (cuv[:, 0] >= 0) & (cuv[:, 0] <= w - 1) & (cuv[:, 1] >= 0) & (cuv[:, 1] <= h - 1)
        crop_labels = set(labels[np.round(cuv[cin, 1]).astype(int), np.round(cuv[cin, 0]).astype(int)].tolist())
        boxes = {(d.x_px, d.y_px, d.width_px, d.height_px) for d in detections}
        min_area = max(self.params.regions.min_area_px, self.params.frame.min_area_px)
        for i, (u, v), f in zip(self.weeds[near], uv, front):
            if not (f and 0 <= u <= w - 1 and 0 <= v <= h - 1):
                continue
            r = max(2, int(pl.radius_m[i] / max(rel[0, 0], 0.3) * cam.fy * 0.3))
            win = labels[max(int(v) - r, 0):int(v) + r + 1, max(int(u) - r, 0):int(u) + r + 1]
            ids = win[win > 0]
            if ids.size == 0:
                why = "no vegetation pixels"
            else:
                lab = int(np.bincount(ids).argmax())
                box = tuple(int(x) for x in stats[lab, :4])
                if box in boxes:
                    why = "detected"
                elif stats[lab, 4] < min_area:
                    why = "blob too small"
                elif lab in crop_labels:
                    why = "merged with a crop blob"
                else:
                    why = "row filter"
            self.reasons.setdefault(int(i), Counter())[why] += 1


def why_missed(i: int, fm, diag: FrameDiagnosis, tracks: dict, sprayed_ids: set, min_hits: int, row_y: float) -> str:
    """The reason a weed in the band was not sprayed with its tank."""
    pl = fm.plants
    c = diag.reasons.get(i, Counter())
    if not c:
        return "never in view"
    if c["detected"] == 0:
        return "not detected: " + max((k for k in c if k != "detected"), key=lambda k: c[k])
    d = {tid: float(np.linalg.norm(t[0] - pl.xy[i])) for tid, t in tracks.items()}
    near = [tid for tid, dist in d.items() if dist <= TRACK_MATCH_M]
    if not near:
        return f"detected {c['detected']}× but no track within {TRACK_MATCH_M} m"
    tid = min(near, key=d.get)
    xy, radius, kind, hits = tracks[tid]
    truth_kind = "broad" if pl.kind[i] == KIND_BROAD else "narrow"
    if hits < min_hits:
        return f"track not confirmed ({hits} hit)"
    if kind != truth_kind:
        return "tracked, misclassified"
    if tid not in sprayed_ids:
        return "tracked, not scheduled"
    e = (xy - pl.xy[i]) * 100
    return (f"tracked, footprint short (err along {e[0]:+.1f} cm, across {e[1]:+.1f} cm, r est {radius * 100:.1f} vs "
            f"{pl.radius_m[i] * 100:.1f} cm, {(pl.xy[i, 1] - row_y) * 100:+.1f} cm from the row)")


def drive_row(world_cam: SimCamera, fm, row: int, *, diagnose: bool, nozzle: NozzleParams,
              schedule: ScheduleParams, tracker_params: TrackerParams,
              row_params: RowOffsetParams) -> tuple[dict, list[str]]:
    camera = world_cam.model
    row_y = float(fm.rows[row].centerline[0, 1])
    tracker = WeedTracker(camera, tracker_params)
    ctl = SprayController(tracker, SpotSprayer(nozzle, schedule, {"broad": TANK_L, "narrow": TANK_L}),
                          RowOffsetFilter(row_params))
    weed_params = WeedParams()
    diag = FrameDiagnosis(fm, camera, weed_params) if diagnose else None
    tracks: dict[int, tuple] = {}
    duration = (ROW_LENGTH_M - 2 * START_X_M) / SPEED_MPS
    last_frame = -1
    for k in range(int(duration * CONTROL_HZ)):
        t = k / CONTROL_HZ
        n_frame = int(math.floor(t * camera.fps + 1e-9))
        frame = None
        t_frame = n_frame / camera.fps
        pose_frame = true_pose(t_frame, row_y)
        if n_frame != last_frame:
            last_frame = n_frame
            frame = world_cam.render(look_transform(pose_frame.x_m, pose_frame.y_m, pose_frame.yaw_rad))
        pose = true_pose(t, row_y)
        ctl.step(t, frame, pose_frame, pose, SPEED_MPS, frame_stamp_s=t_frame)
        if diag is not None and frame is not None:
            from agritwin.perception.rows import detect_rows
            from agritwin.perception.weeds import detect_weeds
            diag.frame(frame, pose_frame, detect_weeds(frame, rows=detect_rows(frame)))
        for tr in tracker.tracks:
            tracks[tr.id] = (tr.xy.copy(), tr.radius_m, tr.kind, tr.hits)
    t_truth = np.arange(-START_X_M / SPEED_MPS, (ROW_LENGTH_M - START_X_M) / SPEED_MPS, 1 / TRUTH_HZ)
    poses = [true_pose(t, row_y) for t in t_truth]
    traj = Trajectory(t_truth, np.array([[p.x_m, p.y_m] for p in poses]), np.array([p.yaw_rad for p in poses]))
    m = score_spraying(fm.plants, traj, ctl.sprayer.log, nozzle=nozzle, params=ScoringParams(), detail=diagnose)
    reasons = []
    if diagnose:
        sprayed_ids = set(ctl.sprayer._done)
        for i in m["missed_weed_indices"] + m["wrong_weed_indices"]:
            reasons.append(why_missed(int(i), fm, diag, tracks, sprayed_ids, tracker_params.min_hits, row_y))
    return m, reasons


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, nargs="+", default=[1, 2, 3, 4])
    ap.add_argument("--densities", type=float, nargs="+", default=[5.0, 12.0])
    ap.add_argument("--seed", type=int, default=15)
    ap.add_argument("--diagnose", action="store_true")
    ap.add_argument("--preset", choices=sorted(PRESETS), default="default")
    ap.add_argument("--sections-per-side", type=int, default=None)
    args = ap.parse_args(argv)
    nozzle, schedule, tracker_params, row_params = PRESETS[args.preset]
    if args.sections_per_side is not None:
        lateral, width = symmetric_boom(inner_edge_m=BAND_INNER_M, outer_edge_m=BAND_OUTER_M,
                                        sections_per_side=args.sections_per_side)
        nozzle = replace(nozzle, section_lateral_m=lateral, footprint_width_m=width,
                         flow_lpm=nozzle.flow_lpm * width / nozzle.footprint_width_m)
    print("| weeds /m² | rows | in band | right tank | wrong | missed | crop sprayed | herbicide saved | "
          "weed cover in band |")
    print("|---|---|---|---|---|---|---|---|---|")
    for density in args.densities:
        fm = weedy_field(args.seed, density)
        all_m, all_r = [], []
        with World(fm, LightingSpec()) as world:
            cam = SimCamera(world, CameraModel(), rng=np.random.default_rng(args.seed))
            for row in args.rows:
                m, r = drive_row(cam, fm, row, diagnose=args.diagnose, nozzle=nozzle, schedule=schedule,
                                 tracker_params=tracker_params, row_params=row_params)
                all_m.append(m)
                all_r += r
        s = {k: sum(x[k] for x in all_m) for k in COUNTS}
        band_area = sum(x["band_length_m"] * x["band_width_m"] for x in all_m)
        cover = sum(x["weed_cover_fraction_in_band"] * x["band_length_m"] * x["band_width_m"] for x in all_m)
        print(f"| {density:g} | {' '.join(map(str, args.rows))} | {s['weeds_in_band']} | "
              f"**{s['weeds_sprayed_right_tank'] / s['weeds_in_band'] * 100:.1f} %** | "
              f"{s['weeds_sprayed_wrong_tank']} | {s['weeds_missed']} | "
              f"{s['crop_plants_sprayed']}/{s['crop_plants_passed']} = "
              f"{s['crop_plants_sprayed'] / s['crop_plants_passed'] * 100:.1f} % | "
              f"**{(1 - s['litres_used'] / s['litres_blanket']) * 100:.1f} %** | {cover / band_area * 100:.1f} % |",
              flush=True)
        if args.diagnose:
            for why, n in Counter(r.split(" (")[0] for r in all_r).most_common():
                print(f"    {n:3d} × {why}")
            for r in all_r:
                print("        ", r)
    return 0


if __name__ == "__main__":
    sys.exit(main())
