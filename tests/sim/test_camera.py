"""Camera geometry and image content of rendered frames."""

import numpy as np
import pytest

from agritwin.camera_model import CameraModel
from agritwin.sim.camera import CameraParams, SimCamera, look_transform
from agritwin.sim.field import build_field
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.world import World
from agritwin.scenario import load_field_spec

NO_NOISE = CameraParams(noise_std=0.0, auto_exposure=False)


@pytest.fixture(scope="module")
def bare_world():
    spec = load_field_spec("assets/fields/demo-6rows.yaml", {"weeds": {"density_per_m2": 0}, "rows": {"count": 1}})
    field = build_field(spec, rng=np.random.default_rng(0))
    # Keep the crop far from the markers: move every plant out of the way by using a field whose row is behind.
    with World(field, LightingSpec(shadows=False)) as world:
        yield world


def test_frame_is_rgb_300x400(bare_world):
    cam = SimCamera(bare_world, CameraModel(), params=NO_NOISE)
    img = cam.render(look_transform(5.0, 0.0, 0.0))
    assert img.shape == (300, 400, 3) and img.dtype == np.uint8


@pytest.mark.parametrize("ground_xy", [(0.9, 0.0), (1.2, 0.35), (0.6, -0.3), (1.5, -0.6)])
def test_marker_appears_where_the_pinhole_model_predicts(bare_world, ground_xy):
    model = CameraModel()
    robot_x, robot_y, yaw = 30.0, 3.0, 0.4  # a pose away from the crop row, turned, to catch frame mix-ups
    c, s = np.cos(yaw), np.sin(yaw)
    wx = robot_x + c * ground_xy[0] - s * ground_xy[1]
    wy = robot_y + s * ground_xy[0] + c * ground_xy[1]
    body = bare_world.add_marker((wx, wy), radius_m=0.015, rgba=(0.0, 0.0, 1.0, 1.0))
    try:
        img = SimCamera(bare_world, model, params=NO_NOISE).render(look_transform(robot_x, robot_y, yaw))
    finally:
        import pybullet as p

        p.removeBody(body, physicsClientId=bare_world.client)
    r, g, b = (img[..., k].astype(int) for k in range(3))
    blue = (b > r + 60) & (b > g + 60)
    assert blue.sum() > 4, "marker not visible"
    vv, uu = np.nonzero(blue)
    (u_pred, v_pred), = model.ground_to_pixels(np.array([ground_xy]))[0]
    assert abs(uu.mean() - u_pred) < 2.0 and abs(vv.mean() - v_pred) < 2.0


def test_crop_pixels_dominate_excess_green_where_rows_are():
    from agritwin.perception.greenness import excess_green

    spec = load_field_spec("assets/fields/demo-6rows.yaml", {"weeds": {"density_per_m2": 0}, "plants": {"gap_fraction": 0}})
    field = build_field(spec, rng=np.random.default_rng(2))
    model = CameraModel()
    with World(field, LightingSpec()) as world:
        img = SimCamera(world, model, params=CameraParams()).render(look_transform(4.0, 1.5, 0.0))
    exg = excess_green(img).astype(float)
    # Columns where the pinhole model puts the robot's row (y=0 in the robot frame) vs. the furrows (±0.375 m).
    xs = np.linspace(0.6, 1.5, 12)
    row_uv, _ = model.ground_to_pixels(np.stack([xs, np.zeros_like(xs)], 1))
    furrow_uv, _ = model.ground_to_pixels(np.stack([xs, np.full_like(xs, 0.375)], 1))

    def band_mean(uv):
        vals = [exg[int(v), max(0, int(u) - 6):int(u) + 7].mean() for u, v in uv]
        return float(np.mean(vals))

    assert band_mean(row_uv) > 4 * max(band_mean(furrow_uv), 1.0)


def test_same_pose_and_seed_render_the_same_frame():
    spec = load_field_spec("assets/fields/demo-6rows.yaml")
    frames = []
    for _ in range(2):
        field = build_field(spec, rng=np.random.default_rng(4), seed=4)
        with World(field, LightingSpec()) as world:
            cam = SimCamera(world, CameraModel(), rng=np.random.default_rng(9))
            frames.append(cam.render(look_transform(3.0, 0.75, 0.1)))
    assert np.array_equal(frames[0], frames[1])


def test_hectare_world_draws_only_what_the_camera_sees():
    spec = load_field_spec("assets/fields/hectare.yaml")
    field = build_field(spec, rng=np.random.default_rng(0))
    with World(field, LightingSpec()) as world:
        cam = SimCamera(world, CameraModel(), params=NO_NOISE)
        for k in range(5):
            cam.render(look_transform(50.0 + 0.5 * k, 48.0, 0.0))
        assert len(field.plants) > 50000
        assert world.plants.shown < 200 and world.plants.bodies_created < 400
