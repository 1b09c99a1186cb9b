"""ms per classic-look exposure (gain, auto-exposure, noise) and per full render, 400x300.
Run from a checkout, alternating with another for a before/after (the old exposure took no generator):
    PYTHONPATH=. python benchmarks/camera_expose.py 200"""
import inspect, sys, time
import numpy as np
from agritwin.camera_model import CameraModel
from agritwin.scenario import load_field_spec
from agritwin.sim.camera import CameraParams, SimCamera, look_transform
from agritwin.sim.field import build_field
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.world import World
n = int(sys.argv[1])
spec = load_field_spec("assets/fields/demo-6rows.yaml")
field = build_field(spec, rng=np.random.default_rng(0), seed=0)
with World(field, LightingSpec()) as world:
    cam = SimCamera(world, CameraModel(), params=CameraParams())
    img = cam.render(look_transform(2.0, 1.5, 0.0))
    two = len(inspect.signature(cam._expose_classic).parameters) == 2
    rng = np.random.default_rng(1)
    f = (lambda: cam._expose_classic(img, rng)) if two else (lambda: cam._expose_classic(img))
    f(); ts = []
    for _ in range(n):
        t = time.perf_counter(); f(); ts.append(time.perf_counter() - t)
    rs = []
    for k in range(n // 4):
        t = time.perf_counter(); cam.render(look_transform(2.0 + 0.033 * k, 1.5, 0.0)); rs.append(time.perf_counter() - t)
print(f"{'new' if two else 'old'} expose_classic median {np.median(ts)*1e3:.2f} ms, render median {np.median(rs)*1e3:.2f} ms")
