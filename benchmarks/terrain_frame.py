"""Frame cost with and without terrain: renders of the demo field at the same poses (median seconds a frame).

flat: no terrain. terrain: beds, roughness and a 4° side slope with the relief drawn (agritwin.sim.terrain_relief);
terrain-plane: the same world and poses with the relief pass off (the ground as its plane only), rendered in turn
with the relief frames so both see the same machine load.

Run from a checkout: PYTHONPATH=. python benchmarks/terrain_frame.py
"""
import time

import numpy as np
import yaml

from agritwin.camera_model import CameraModel
from agritwin.sim.camera import CameraParams, SimCamera
from agritwin.sim.field import build_field
from agritwin.sim.field_spec import FieldSpec
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.render_set import place_robot
from agritwin.sim.terrain_relief import ReliefParams
from agritwin.sim.world import World, robot_ground_transform
from agritwin.types import Pose2D

FRAMES, WARM_UP = 30, 5
d = yaml.safe_load(open('assets/fields/demo-6rows.yaml'))
res = {}
terrain = {"beds": {"height_m": 0.1}, "roughness": {"rms_m": 0.015, "wavelength_min_m": 0.25}, "side_slope_deg": 4}
for name, terr in (("flat", None), ("terrain", terrain)):
    spec = FieldSpec(**{**d, "terrain": terr})
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    with World(field, LightingSpec()) as w:
        r = w.add_robot("r1", Pose2D(2, 1.5, 0)); w.step(60)
        cams = {name: SimCamera(w, CameraModel())}
        if terr is not None:
            cams["terrain-plane"] = SimCamera(w, CameraModel(), params=CameraParams(relief=ReliefParams(min_relief_m=1e9)))
        ts = {k: [] for k in cams}
        for k in range(FRAMES):
            place_robot(w, r, Pose2D(2 + 0.4 * k, 1.5, 0.0))
            for key, cam in cams.items():
                t = time.perf_counter(); cam.render(robot_ground_transform(w, r)); ts[key].append(time.perf_counter() - t)
        res.update({key: float(np.median(v[WARM_UP:])) for key, v in ts.items()})
print({k: round(v * 1000, 1) for k, v in res.items()}, "ms;",
      "terrain/flat", round(res["terrain"] / res["flat"], 3), "terrain/terrain-plane", round(res["terrain"] / res["terrain-plane"], 3))
