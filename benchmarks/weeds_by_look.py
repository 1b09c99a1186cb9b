"""The weed unit on the classic and the realistic look: the same fields and poses, detect_weeds as shipped.

    python benchmarks/weeds_by_look.py [--seeds 23 24 25] [--frames 6]

Frames of the weedy-spray field (benchmarks/split_eval.py's field, poses and scoring: a weed counts as found when a
detection box holds its centre, wrong when the smallest such box has the other class), rendered once with the
classic look and once with the realistic look drawn by the field seed (`appearance: {}`, its camera effects). The
weed unit is not re-tuned for the realistic look: the table is the drop a switch of default would cause today.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import split_eval  # noqa: E402


def frames(seed: int, n: int, *, realistic: bool):
    from agritwin.camera_model import CameraModel
    from agritwin.scenario import load_field_spec
    from agritwin.sim.appearance import AppearanceSpec, draw_appearance
    from agritwin.sim.camera import SimCamera, look_transform
    from agritwin.sim.field import build_field
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.setup import camera_params_for
    from agritwin.sim.world import World

    spec = load_field_spec(split_eval.FIELD_FILE, split_eval.OVERRIDES)
    model = CameraModel()
    field_rng, pose_rng, cam_rng = np.random.default_rng(seed).spawn(3)
    field = build_field(spec, rng=field_rng, seed=seed)
    look = draw_appearance(AppearanceSpec(), seed) if realistic else None
    with World(field, LightingSpec(sun_elevation_deg=50.0, sun_azimuth_deg=120.0), appearance=look) as world:
        cam = SimCamera(world, model, params=camera_params_for(look), rng=cam_rng)
        for _ in range(n):
            x = float(pose_rng.uniform(0.0, spec.rows.length_m - 2.0))
            y = float(spec.rows.spacing_m * pose_rng.integers(0, spec.rows.count))
            yaw = float(pose_rng.normal(0.0, 0.03))
            yield cam.render(look_transform(x, y, yaw)), field.plants, (x, y, yaw), model


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[23, 24, 25])
    ap.add_argument("--frames", type=int, default=6, help="frames per field seed")
    args = ap.parse_args(argv)
    if args.frames < 1:
        print("--frames must be at least 1", file=sys.stderr)
        return 2
    from agritwin.perception.weeds import WeedParams

    params = WeedParams()
    print(f"field seeds {args.seeds}, {args.frames} frames each, 12 weeds/m² (half in patches)")
    print("| look | detections | on crop only | weeds in view | found | wrong class |")
    print("|---|---|---|---|---|---|")
    for realistic in (False, True):
        t: dict[str, int] = {}
        for seed in args.seeds:
            for rgb, plants, pose, camera in frames(seed, args.frames, realistic=realistic):
                for key, val in split_eval.score_frame(rgb, plants, pose, camera, params).items():
                    t[key] = t.get(key, 0) + val
        w = max(t["weeds"], 1)
        print(f"| {'realistic' if realistic else 'classic'} | {t['detections']} | {t['crop_only']} | {t['weeds']} | "
              f"{t['found']} ({t['found'] / w:.2f}) | {t['wrong']} ({t['wrong'] / max(t['found'], 1):.2f}) |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
