"""The realistic look's light and surface marks: shadows of the actual shapes, overcast, tyre tracks, rolling
shutter; each deterministic in the scenario and seed."""

from functools import lru_cache
from types import SimpleNamespace

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.scenario import load_field_spec
from agritwin.sim.appearance import AppearanceSpec, draw_appearance
from agritwin.sim.camera import SimCamera
from agritwin.sim.camera_effects import CameraEffects, EffectsState
from agritwin.sim.field import build_field
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.setup import camera_params_for
from agritwin.sim.sun_shadows import sun_light_share
from agritwin.sim.tyre_tracks import draw_tracks, plan_tracks
from agritwin.sim.world import World, robot_ground_transform
from agritwin.types import Pose2D

# A camera that adds nothing of its own, so frames differ only by the light.
PLAIN = dict(read_noise_std=0.0, shot_noise_gain=0.0, jpeg_quality=100.0, defocus_sigma_px=0.0,
             vignetting=0.0, exposure_time_ms=0.0, rolling_shutter_ms=0.0, tyre_tracks=0.0)


@lru_cache(maxsize=None)
def _cached(overcast: float, with_robot: bool) -> tuple[np.ndarray, ...]:
    return tuple(_frames(overcast=overcast, with_robot=with_robot, poses=2))


def _frames(*, overcast: float, with_robot: bool, seed: int = 4, poses: int = 1) -> list[np.ndarray]:
    spec = load_field_spec("assets/fields/demo-6rows.yaml")
    field = build_field(spec, rng=np.random.default_rng(seed), seed=seed)
    look = draw_appearance(AppearanceSpec(overcast=overcast, **PLAIN), seed)
    # Low sun from behind the robot (it faces +x, the sun stands in the west): its shadow falls ahead, in view.
    with World(field, LightingSpec(sun_elevation_deg=25, sun_azimuth_deg=270), appearance=look) as world:
        robot = world.add_robot("r1", Pose2D(3.0, 1.5, 0.0))
        world.step(30)
        t = robot_ground_transform(world, robot)
        if not with_robot:
            world.robots.clear()
            from agritwin.sim._pybullet import p
            p.resetBasePositionAndOrientation(robot.body_id, (500.0, 500.0, 0.0), (0, 0, 0, 1),
                                              physicsClientId=world.client)
        cam = SimCamera(world, CameraModel(), params=camera_params_for(look, auto_exposure=False),
                        rng=np.random.default_rng(seed))
        out = []
        for k in range(poses):
            t_k = t.copy()
            t_k[0, 3] += 0.03 * k
            out.append(cam.render(t_k))
        return out


def test_the_robot_casts_its_own_shadow_and_clouds_take_it_away():
    darker = {}
    for overcast in (0.0, 1.0):
        shaded = _cached(overcast, True)[0].astype(float).mean(axis=2)
        free = _cached(overcast, False)[0].astype(float).mean(axis=2)
        darker[overcast] = float(np.mean(shaded < 0.8 * free))
    assert darker[0.0] > 0.15  # a large part of the view lies in the robot's shadow under a clear sky
    assert darker[1.0] < 0.2 * darker[0.0]


def test_overcast_light_is_diffuse():
    sun = LightingSpec(sun_elevation_deg=50)
    assert sun_light_share(sun.under_clouds(1.0)) < 0.2 * sun_light_share(sun)
    assert sun.under_clouds(0.0) == sun


def test_shadowed_frames_are_deterministic():
    a = _cached(0.0, True)  # the same world built afresh gives the same frames, bit for bit
    b = _frames(overcast=0.0, with_robot=True, poses=2)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def _rows(n: int, spacing: float):
    xs = np.linspace(0.0, 10.0, 21)
    return [SimpleNamespace(index=i, centerline=np.stack([xs, np.full_like(xs, i * spacing)], 1)) for i in range(n)]


def test_tyre_tracks_run_between_rows_and_press_the_soil_darker():
    tracks = plan_tracks(_rows(6, 0.75), 0.75, 1.0, seed=3)
    assert tracks.polylines and np.array_equal(tracks.bars, plan_tracks(_rows(6, 0.75), 0.75, 1.0, seed=3).bars)
    for line in tracks.polylines:  # half a spacing left of a row: midway in an inter-row
        assert np.allclose((line[:, 1] / 0.75) % 1.0, 0.5)
    soil = np.array([120.0, 110.0, 100.0], np.float32)
    noise = np.random.default_rng(0).normal(0, 20, (500, 500, 1)).astype(np.float32)
    y_track = float(tracks.polylines[0][0, 1])
    img = soil + noise
    before = img.copy()
    draw_tracks(img, tracks, 4.0, y_track - 1.0, 0.004, soil)  # a 2 m tile with the track across its middle
    strip, loose = img[240:260], img[20:60]
    assert strip.mean() < 0.9 * before[240:260].mean()  # compacted: darker
    assert strip.std() < before[240:260].std()  # and smoother
    assert np.array_equal(loose, before[20:60])  # the loose soil away from the track is untouched


def test_rolling_shutter_skews_a_moving_scene_and_leaves_a_still_one():
    img = np.zeros((300, 400, 3), np.uint8)
    img[:, 195:205] = 255  # a vertical bar
    state = EffectsState(CameraModel(), CameraEffects(rolling_shutter_ms=30.0), np.random.default_rng(0))
    still = state.apply(img, np.ones(3), np.zeros(2), read_noise_std=0.0)
    assert np.array_equal(still, img)
    moving = state.apply(img, np.ones(3), np.array([20.0, 0.0]), read_noise_std=0.0)
    cols = lambda row: float(np.mean(np.nonzero(moving[row, :, 0] > 128)[0]))
    assert cols(299) - cols(0) > 5.0  # the bottom row was read later: the bar moved on by then
