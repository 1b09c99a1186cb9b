"""Frame cost with and without terrain: 25 renders of the demo field at the same poses (median seconds a frame).

Run from a checkout: PYTHONPATH=. python benchmarks/terrain_frame.py
"""
import time, numpy as np, yaml, sys
from agritwin.camera_model import CameraModel
from agritwin.sim.camera import SimCamera
from agritwin.sim.field import build_field
from agritwin.sim.field_spec import FieldSpec
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.world import World, robot_ground_transform
from agritwin.sim.render_set import place_robot
from agritwin.types import Pose2D
d = yaml.safe_load(open('assets/fields/demo-6rows.yaml'))
res = {}
for name, terr in (("flat", None), ("terrain", {"beds": {"height_m": 0.1}, "roughness": {"rms_m": 0.015, "wavelength_min_m": 0.25}, "side_slope_deg": 4})):
    spec = FieldSpec(**{**d, "terrain": terr})
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    with World(field, LightingSpec()) as w:
        r = w.add_robot("r1", Pose2D(2, 1.5, 0)); w.step(60)
        cam = SimCamera(w, CameraModel())
        ts = []
        for k in range(30):
            place_robot(w, r, Pose2D(2 + 0.4 * k, 1.5, 0.0))
            t = time.perf_counter(); cam.render(robot_ground_transform(w, r)); ts.append(time.perf_counter() - t)
        res[name] = np.median(ts[5:])
print({k: round(v * 1000, 2) for k, v in res.items()}, "ratio", round(res["terrain"] / res["flat"], 3))
