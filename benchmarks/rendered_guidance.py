"""Guidance error on rendered frames: the navigation unit against the simulation's ground truth.

Usage: .venv/bin/python benchmarks/rendered_guidance.py [--look classic|realistic] [--step M]
The demo field with row 2 straddled, four poses (offset right of the row, heading), frames every 0.5 m from
x = 2 to 18 m, suns at 15°, 45°, 90° and weeds 0 and 5 per m². Prints, per condition, the median error and the
90th percentile / maximum of the single-frame absolute errors (offset cm, heading °). `--look realistic` renders
the same poses with the realistic look (`appearance: {}` drawn by seed 100 + condition, its camera effects); the
navigation unit is not re-tuned for it.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agritwin.camera_model import CameraModel  # noqa: E402
from agritwin.perception.guidance import row_guidance  # noqa: E402
from agritwin.perception.rows import detect_rows  # noqa: E402
from agritwin.scenario import load_field_spec  # noqa: E402
from agritwin.sim.camera import SimCamera, look_transform  # noqa: E402
from agritwin.sim.field import build_field  # noqa: E402
from agritwin.sim.lighting import LightingSpec  # noqa: E402
from agritwin.sim.world import World  # noqa: E402
from agritwin.sim.appearance import AppearanceSpec, draw_appearance  # noqa: E402
from agritwin.sim.setup import camera_params_for  # noqa: E402

POSES = [(0.03, 2.0), (-0.05, -3.0), (0.0, 0.0), (0.1, 5.0)]
ROW_Y_M = 1.5


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--look", choices=("classic", "realistic"), default="classic")
    ap.add_argument("--step", type=float, default=0.5, help="metres between frames along the row (default 0.5)")
    ap.add_argument("--suns", type=float, nargs="+", default=[15, 45, 90], help="sun elevations, degrees")
    args = ap.parse_args(argv)
    print("| sun ° | weeds /m² | median offset cm | median heading ° | p90 offset cm | p90 heading ° | max offset cm | max heading ° |")
    print("|---|---|---|---|---|---|---|---|")
    for k, elevation in enumerate(args.suns):
        for j, density in enumerate((0.0, 5.0)):
            spec = load_field_spec("assets/fields/demo-6rows.yaml", {"weeds": {"density_per_m2": density}})
            field = build_field(spec, rng=np.random.default_rng(1), seed=1)
            model = CameraModel()
            errs = []
            # Each condition its own seeded look (soil, leaves, cloud, camera), the same for every run.
            look = draw_appearance(AppearanceSpec(), 100 + 2 * k + j) if args.look == "realistic" else None
            with World(field, LightingSpec(sun_elevation_deg=elevation), appearance=look) as world:
                cam = SimCamera(world, model, params=camera_params_for(look))
                for right_m, heading_deg in POSES:
                    for x in np.arange(2.0, 18.5, args.step):
                        img = cam.render(look_transform(float(x), ROW_Y_M - right_m, math.radians(heading_deg)))
                        g = row_guidance(detect_rows(img), model)
                        errs.append((g.lateral_offset_m - right_m * math.cos(math.radians(heading_deg)),
                                     math.degrees(g.heading_error_rad) + heading_deg))
            e = np.array(errs)
            med = np.median(e, axis=0)
            p90 = np.percentile(np.abs(e), 90, axis=0)
            mx = np.abs(e).max(axis=0)
            print(f"| {elevation:g} | {density:g} | {med[0] * 100:+.2f} | {med[1]:+.2f} | {p90[0] * 100:.2f} | {p90[1]:.2f} | "
                  f"{mx[0] * 100:.2f} | {mx[1]:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
