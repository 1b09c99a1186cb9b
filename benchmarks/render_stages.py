"""Where a frame's time goes, per rendering stage (process time), for one camera of the demo field:

    PYTHONPATH=$PWD python benchmarks/render_stages.py classic|realistic [SEED]

Wraps the camera's stages (TinyRenderer calls by image width, ground, shadows, camera effects, OpenCV calls)
with timers, renders 60 frames along row 2 at 0.5 m/s and prints ms per frame over the last 50.
"""
import time, sys, numpy as np, collections
from agritwin.sim._pybullet import p
import agritwin.sim.camera as camm, agritwin.sim.sun_shadows as ss, agritwin.sim.camera_effects as ce, agritwin.sim.ground as gr
acc = collections.defaultdict(float)
def wrap(mod, name, label):
    f = getattr(mod, name)
    def g(*a, **k):
        t = time.process_time(); r = f(*a, **k); acc[label] += time.process_time() - t; return r
    setattr(mod, name, g)
real_gci = p.getCameraImage
def gci(*a, **k):
    t = time.process_time(); r = real_gci(*a, **k); acc["gci_%d" % a[0]] += time.process_time() - t; return r
p.getCameraImage = gci
wrap(camm, "draw_beyond", "beyond"); wrap(camm, "shade_frame", "shade_frame"); wrap(ss, "sun_view", "sun_view_geom")
wrap(camm.SimCamera, "_leaf_texture", "leaf_tex"); wrap(camm.SimCamera, "visible_plants", "visible")
wrap(ce.EffectsState, "apply", "effects"); wrap(gr.GroundRenderer, "draw", "ground_draw"); wrap(gr.GroundRenderer, "_make_tile", "tiles")
wrap(camm.SimCamera, "_expose_classic", "expose_classic"); wrap(camm.SimCamera, "render", "render_total")
import cv2
for fn in ("imencode", "imdecode", "LUT", "GaussianBlur", "multiply", "add", "filter2D", "warpAffine"):
    wrap(cv2, fn, "cv2." + fn)
from agritwin.camera_model import CameraModel
from agritwin.scenario import load_field_spec
from agritwin.sim.field import build_field
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.world import World
from agritwin.sim.setup import camera_params_for
from agritwin.sim.appearance import AppearanceSpec, draw_appearance
cv2.setNumThreads(1)
look = sys.argv[1] if len(sys.argv) > 1 else "realistic"; seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
spec = load_field_spec("assets/fields/demo-6rows.yaml")
field = build_field(spec, rng=np.random.default_rng(0), seed=0)
world = World(field, LightingSpec(), appearance=draw_appearance(AppearanceSpec(), seed) if look == "realistic" else None)
cam = camm.SimCamera(world, CameraModel(), params=camera_params_for(world.appearance))
N = 60
for k in range(N):
    if k == 10: acc.clear()
    cam.render(camm.look_transform(1.0 + k * 0.5 / 15, 1.5, 0.0))
for k, v in sorted(acc.items(), key=lambda kv: -kv[1]):
    print(f"{k:18} {v / (N - 10) * 1e3:7.2f} ms/frame")
