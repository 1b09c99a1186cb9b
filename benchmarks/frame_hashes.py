"""Hashes of rendered frames, to check that two checkouts render the same bytes (the classic look must stay main's):

    for t in /work/main /work/i16c; do (cd $t && PYTHONPATH=$t python /work/i16c/benchmarks/frame_hashes.py); done

12 frames per (look, seed): the demo field with weeds, two seeds and suns, poses along row 2 with varying offset
and heading; the realistic look's appearance drawn by the same seed.
"""
import hashlib, sys, math, numpy as np, cv2
from agritwin.camera_model import CameraModel
from agritwin.scenario import load_field_spec
from agritwin.sim.camera import SimCamera, look_transform
from agritwin.sim.field import build_field
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.world import World
from agritwin.sim.setup import camera_params_for
from agritwin.sim.appearance import AppearanceSpec, draw_appearance
out = {}
for look in ("classic", "real"):
    for seed, elev in ((0, 55.0), (3, 20.0)):
        spec = load_field_spec("assets/fields/demo-6rows.yaml", {"weeds": {"density_per_m2": 3.0}})
        field = build_field(spec, rng=np.random.default_rng(seed), seed=seed)
        app = draw_appearance(AppearanceSpec(), seed) if look == "real" else None
        with World(field, LightingSpec(sun_elevation_deg=elev), appearance=app) as world:
            cam = SimCamera(world, CameraModel(), params=camera_params_for(world.appearance), rng=np.random.default_rng(seed))
            h = hashlib.sha256()
            for k in range(12):
                h.update(cam.render(look_transform(1.0 + k * 0.4, 1.5 + 0.02 * k, math.radians(k - 5))).tobytes())
            out[(look, seed)] = h.hexdigest()[:16]
            print(look, seed, out[(look, seed)], flush=True)
