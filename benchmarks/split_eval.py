"""Touching plants of different kinds: how many weeds get the other class's label in a camera frame, with and
without splitting blobs (regions.split_thin_parts), on rendered frames of the weedy-spray field.

    .venv/bin/python benchmarks/split_eval.py [--seeds 23 24 25] [--frames 8] [--model FRAME_MODEL]

Blobs whole, split by the opening (regions.split_thin_parts) and by the watershed (weeds/watershed.py).

Frames are rendered (PyBullet) from poses on the crop rows looking ahead, as the robots' cameras see them, for
field seeds the settings were not chosen on (they were chosen by eye on seeds 101–102). Each weed whose centre
projects into the image is looked up in the detections of `detect_weeds(frame, rows=detect_rows(frame))`: the
smallest box holding its centre gives its class; a weed is "merged" when that box also holds the centre of a
plant of the other kind (crop plants count as narrow-leaved: the crop of demo-6rows is maize-like).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agritwin.perception.rows import detect_rows  # noqa: E402
from agritwin.perception.weeds import WeedParams, detect_weeds  # noqa: E402

FIELD_FILE = "assets/fields/demo-6rows.yaml"
MODEL = [None]  # the frame model for detect_weeds (--model), None: the shipped one
OVERRIDES = {"rows": {"length_m": 10.0}, "weeds": {"density_per_m2": 12.0, "patch_fraction": 0.5}}


def frames(seed: int, n: int):
    """(rgb, plants, pose, camera) of n frames of field `seed`, from poses on its rows."""
    from agritwin.camera_model import CameraModel
    from agritwin.scenario import load_field_spec
    from agritwin.sim.camera import SimCamera, look_transform
    from agritwin.sim.field import build_field
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.world import World

    spec = load_field_spec(FIELD_FILE, OVERRIDES)
    model = CameraModel()
    field_rng, pose_rng, cam_rng = np.random.default_rng(seed).spawn(3)
    field = build_field(spec, rng=field_rng, seed=seed)
    with World(field, LightingSpec(sun_elevation_deg=50.0, sun_azimuth_deg=120.0)) as world:
        cam = SimCamera(world, model, rng=cam_rng)
        for _ in range(n):
            x = float(pose_rng.uniform(0.0, spec.rows.length_m - 2.0))
            y = float(spec.rows.spacing_m * pose_rng.integers(0, spec.rows.count))
            yaw = float(pose_rng.normal(0.0, 0.03))
            yield cam.render(look_transform(x, y, yaw)), field.plants, (x, y, yaw), model


def score_frame(rgb, plants, pose, camera, params: WeedParams) -> dict:
    from agritwin.sim.field import KIND_BROAD, KIND_NARROW

    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    d = plants.xy - np.array([x, y])
    xr = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], 0.5 * plants.height_m], axis=1)
    near = (xr[:, 0] > 0) & (xr[:, 0] < 6.0) & (np.abs(xr[:, 1]) < 4.0)
    idx = np.flatnonzero(near)
    uv, front = camera.project_robot_points(xr[idx])
    h, w = rgb.shape[:2]
    inside = front & (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    idx, uv = idx[inside], uv[inside]
    broad = plants.kind[idx] == KIND_BROAD
    dets = detect_weeds(rgb, rows=detect_rows(rgb), params=params, model=MODEL[0])
    out = {"weeds": 0, "found": 0, "wrong": 0, "merged": 0, "merged_wrong": 0}
    for j, i in enumerate(idx):
        if plants.kind[i] not in (KIND_BROAD, KIND_NARROW):
            continue
        out["weeds"] += 1
        u, v = uv[j]
        holding = [dd for dd in dets if dd.x_px <= u <= dd.x_px + dd.width_px and dd.y_px <= v <= dd.y_px + dd.height_px]
        if not holding:
            continue
        det = min(holding, key=lambda dd: dd.width_px * dd.height_px)
        out["found"] += 1
        wrong = det.kind != ("broad" if broad[j] else "narrow")
        out["wrong"] += int(wrong)
        in_box = ((uv[:, 0] >= det.x_px) & (uv[:, 0] <= det.x_px + det.width_px)
                  & (uv[:, 1] >= det.y_px) & (uv[:, 1] <= det.y_px + det.height_px))
        merged = bool(np.any(in_box & (broad != broad[j])))
        out["merged"] += int(merged)
        out["merged_wrong"] += int(merged and wrong)
    out["detections"] = len(dets)
    # Detections on crop plants only (no weed centre in the box): what the sprayer would spray on the crop.
    crop = np.array([plants.kind[i] not in (KIND_BROAD, KIND_NARROW) for i in idx], dtype=bool)
    out["crop_only"] = 0
    for dd in dets:
        in_box = ((uv[:, 0] >= dd.x_px) & (uv[:, 0] <= dd.x_px + dd.width_px)
                  & (uv[:, 1] >= dd.y_px) & (uv[:, 1] <= dd.y_px + dd.height_px))
        out["crop_only"] += int(bool(np.any(in_box & crop)) and not np.any(in_box & ~crop))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[23, 24, 25])
    ap.add_argument("--frames", type=int, default=8, help="frames per field seed")
    ap.add_argument("--model", type=Path, default=None, help="detect_weeds' frame model file (default: shipped)")
    args = ap.parse_args(argv)
    MODEL[0] = args.model
    if args.frames < 1:
        print("--frames must be at least 1", file=sys.stderr)
        return 2
    base = WeedParams()
    variants = {"whole blobs": replace(base, split=replace(base.split, enabled=False)),
                "opening": replace(base, split=replace(base.split, method="opening")),
                "watershed": replace(base, split=replace(base.split, method="watershed"))}
    totals = {k: {} for k in variants}
    for seed in args.seeds:
        for rgb, plants, pose, camera in frames(seed, args.frames):
            for name, p in variants.items():
                for key, val in score_frame(rgb, plants, pose, camera, p).items():
                    totals[name][key] = totals[name].get(key, 0) + val
    print(f"field seeds {args.seeds}, {args.frames} frames each, 12 weeds/m² (half in patches)")
    print("| blobs | detections | on crop only | weeds in view | found | wrong class | merged with the other kind "
          "| of those wrong |")
    print("|---|---|---|---|---|---|---|---|")
    for name, t in totals.items():
        print(f"| {name} | {t['detections']} | {t['crop_only']} | {t['weeds']} | {t['found']} | {t['wrong']} | "
              f"{t['merged']} | {t['merged_wrong']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
