"""CPU milliseconds per 400x300 frame (process time, so a shared machine's load inflates it less than wall time),
for comparing two checkouts back to back:

    for t in /work/main /work/i16; do (cd $t && PYTHONPATH=$t python /work/i16/benchmarks/render_cost.py); done

Renders the demo field along row 2 at 0.5 m/s and 15 fps with the camera a scenario gets by default (with the
appearance's camera effects where the checkout has them). `--look realistic --seed S` renders the realistic look
of seed S (its soil, plants, shadows and camera effects) for comparing it with the classic look:

    for l in classic realistic; do PYTHONPATH=$PWD python benchmarks/render_cost.py --look $l; done
"""

from __future__ import annotations

import argparse
import time

import cv2
import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--look", choices=("classic", "realistic"), default="classic",
                    help="realistic: the world gets appearance: {} drawn by seed --seed (where the checkout has it)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    cv2.setNumThreads(1)
    from agritwin.camera_model import CameraModel
    from agritwin.scenario import load_field_spec
    from agritwin.sim.camera import CameraParams, SimCamera, look_transform
    from agritwin.sim.field import build_field
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.world import World

    spec = load_field_spec("assets/fields/demo-6rows.yaml")
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    if args.look == "realistic":
        from agritwin.sim.appearance import AppearanceSpec, draw_appearance

        world = World(field, LightingSpec(), appearance=draw_appearance(AppearanceSpec(), args.seed))
    else:
        world = World(field, LightingSpec())
    try:
        from agritwin.sim.setup import camera_params_for

        params, label = camera_params_for(world.appearance), f"{args.look} look"
    except ImportError:
        params, label = CameraParams(), "default camera"
    cam = SimCamera(world, CameraModel(), params=params)
    step = 0.5 / cam.model.fps
    cpu, wall = [], []
    for k in range(args.frames):
        c, w = time.process_time(), time.perf_counter()
        cam.render(look_transform(1.0 + k * step, 1.5, 0.0))
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - w)
    world.close()
    cpu_ms, wall_ms = np.asarray(cpu[10:]) * 1e3, np.asarray(wall[10:]) * 1e3
    print(f"{label}: cpu ms/frame median {np.median(cpu_ms):.2f} mean {cpu_ms.mean():.2f}; "
          f"wall median {np.median(wall_ms):.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
