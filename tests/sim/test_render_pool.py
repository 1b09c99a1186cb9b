"""Render workers give the frames the main process would render, through their shared-memory buffers, whatever
ground tiles they made ahead while idle."""

import os

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.scenario import load_field_spec
from agritwin.sim.camera import CameraParams, SimCamera, look_transform
from agritwin.sim.field import build_field
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.render_pool import CameraJob, RenderPool, tiles_ahead
from agritwin.sim.robot_urdf import AgribotGeometry, agribot_urdf_path
from agritwin.sim.world import World

KEYS = {"r1": (11, 12), "r2": (21, 22)}


def _field():
    spec = load_field_spec("assets/fields/demo-6rows.yaml", {"rows": {"count": 3, "length_m": 6.0}})
    return build_field(spec, rng=np.random.default_rng(5), seed=5)


def _poses(k: int) -> dict[str, np.ndarray]:
    # Two robots driving along rows 0 and 2; each frame's tiles are new ground for the prefetch to have made.
    return {"r1": look_transform(0.5 + 0.9 * k, 0.0, 0.01 * k), "r2": look_transform(0.5 + 0.9 * k, 1.5, -0.01 * k)}


def test_pool_frames_equal_in_process_frames():
    field = _field()
    geometry = AgribotGeometry()
    jobs = [CameraJob(robot_id=rid, model=CameraModel(), params=CameraParams(), noise_key=key,
                      urdf_path=str(agribot_urdf_path(geometry)), spawn_z_m=-50.0) for rid, key in KEYS.items()]
    pool = RenderPool(field, LightingSpec(), jobs, workers=1)
    shm_dir = pool._dir
    try:
        got = {}
        for k in range(4):
            for rid, t in _poses(k).items():
                pool.submit(rid, t, {}, stamp_s=k / 15.0)
            # Collected out of submission order: r1's frame is held while r2's is awaited.
            got[k] = {rid: pool.collect(rid) for rid in ("r2", "r1")}
    finally:
        pool.close()
    assert not os.path.exists(shm_dir)
    with World(field, LightingSpec()) as world:
        # The workers' robot bodies stand 50 m under the field (never in view); the main world has none.
        cams = {rid: SimCamera(world, CameraModel(), params=CameraParams(), noise_key=key) for rid, key in KEYS.items()}
        for k in (3, 0, 2, 1):  # in another order than the workers rendered them
            for rid, t in _poses(k).items():
                np.testing.assert_array_equal(got[k][rid], cams[rid].render(t, stamp_s=k / 15.0))


def test_tiles_ahead_are_ahead():
    field = _field()
    with World(field, LightingSpec()) as world:
        cam = SimCamera(world, CameraModel())
        tile_m = world.ground.params.tile_m
        here = tiles_ahead(cam, look_transform(1.0, 0.0, 0.0), tile_m)
        assert here and all(tx >= 0 for tx, _ in here)  # driving +x from x = 1 m: nothing behind x = 0
        turned = tiles_ahead(cam, look_transform(1.0, 0.0, np.pi), tile_m)
        assert all(tx <= 0 for tx, _ in turned)
