"""A camera frame depends only on (camera, pose, stamp, noise key): skipping frames changes none of the others."""

import numpy as np
import pytest

from agritwin.camera_model import CameraModel
from agritwin.scenario import load_field_spec
from agritwin.sim.appearance import AppearanceSpec, draw_appearance
from agritwin.sim.camera import CameraParams, SimCamera, look_transform
from agritwin.sim.field import build_field
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.setup import camera_params_for
from agritwin.sim.world import World

FRAMES = 5
SKIPPED = (1, 2)  # a run that reads frames 0, 3, 4 only


def _poses() -> list[np.ndarray]:
    # Driving along a row at 0.6 m/s, 15 fps: the realistic look blurs the motion between frames.
    return [look_transform(2.0 + 0.04 * k, 0.75, 0.02 * k) for k in range(FRAMES)]


def _render(world, params, key, ks):
    cam = SimCamera(world, CameraModel(), params=params, noise_key=key)
    poses = _poses()
    fps = cam.model.fps
    return {k: cam.render(poses[k], stamp_s=k / fps, t_world_robot_before=poses[k - 1] if k else None) for k in ks}


@pytest.fixture(scope="module", params=["classic", "realistic"])
def world_and_params(request):
    spec = load_field_spec("assets/fields/demo-6rows.yaml", {"rows": {"count": 2, "length_m": 4.0}})
    field = build_field(spec, rng=np.random.default_rng(3), seed=3)
    if request.param == "classic":
        with World(field, LightingSpec()) as world:
            yield world, CameraParams()
    else:
        look = draw_appearance(AppearanceSpec(exposure_time_ms=20.0, rolling_shutter_ms=20.0), 3)
        with World(field, LightingSpec(), appearance=look) as world:
            yield world, camera_params_for(look)


def test_skipping_frames_leaves_the_rendered_ones_unchanged(world_and_params):
    world, params = world_and_params
    every = _render(world, params, (7, 11), range(FRAMES))
    some = _render(world, params, (7, 11), [k for k in range(FRAMES) if k not in SKIPPED])
    for k, img in some.items():
        assert np.array_equal(img, every[k]), f"frame {k} changed when frames {SKIPPED} were not rendered"
    # The noise is really per frame and per camera: another stamp or another key gives another frame.
    other_key = _render(world, params, (7, 12), [FRAMES - 1])[FRAMES - 1]
    assert not np.array_equal(other_key, every[FRAMES - 1])


def test_a_stamped_frame_is_the_same_in_any_order(world_and_params):
    world, params = world_and_params
    forward = _render(world, params, (1, 2), range(FRAMES))
    backward = _render(world, params, (1, 2), reversed(range(FRAMES)))
    assert all(np.array_equal(forward[k], backward[k]) for k in range(FRAMES))


def test_a_negative_stamp_is_refused(world_and_params):
    world, params = world_and_params
    with pytest.raises(ValueError, match="stamp"):
        SimCamera(world, CameraModel(), params=params).render(_poses()[0], stamp_s=-0.1)


def test_classic_noise_is_independent_gaussian_within_and_between_frames():
    """The classic look's noise bank (a window at a seeded offset) against fresh draws: per-pixel mean and spread,
    no correlation with the neighbouring pixel, none between two frames at the same pixel."""
    spec = load_field_spec("assets/fields/demo-6rows.yaml", {"rows": {"count": 1, "length_m": 2.0}})
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    params = CameraParams(noise_std=4.0, auto_exposure=False)
    with World(field, LightingSpec()) as world:
        cam = SimCamera(world, CameraModel(), params=params, noise_key=(5, 6))
        flat = np.full((300, 400, 3), 100, np.uint8)  # a flat grey scene: what is left is the noise
        gain = np.asarray(world.lighting.gain_rgb(), dtype=np.float64)
        a = cam._expose_classic(flat, cam.frame_rng(0.0)).astype(float) - np.floor(100 * gain)
        b = cam._expose_classic(flat, cam.frame_rng(1 / 15)).astype(float) - np.floor(100 * gain)
    # floor(x + N(0, 4²)) - floor(x) has mean ≈ -frac(x) + ½ ... within 0.5 of 0, and std ≈ sqrt(16 + 1/12).
    assert abs(a.mean()) < 0.6 and abs(a.std() - np.sqrt(16 + 1 / 12)) < 0.1
    ra, rb = a - a.mean(), b - b.mean()
    assert abs(float(np.mean(ra[:, 1:] * ra[:, :-1])) / ra.var()) < 0.01  # neighbours independent
    assert abs(float(np.mean(ra * rb)) / ra.var()) < 0.01  # frames independent


def test_a_frame_does_not_depend_on_what_the_world_drew_before():
    """Plant bodies are pooled and shared by every camera of a world: a frame at P must not change when other
    views (another robot's camera, say) were drawn first."""
    spec = load_field_spec("assets/fields/demo-6rows.yaml", {"rows": {"count": 3, "length_m": 8.0},
                                                           "weeds": {"density_per_m2": 6.0}})
    here, elsewhere = look_transform(5.0, 0.75, 0.0), look_transform(1.5, 0.0, 0.3)
    frames = []
    for history in ([], [elsewhere, look_transform(3.0, 1.5, -0.2)]):
        field = build_field(spec, rng=np.random.default_rng(6), seed=6)
        with World(field, LightingSpec()) as world:
            cam = SimCamera(world, CameraModel(), params=CameraParams(noise_std=0.0, auto_exposure=False))
            for k, t in enumerate(history):
                cam.render(t, stamp_s=k / 15)
            frames.append(cam.render(here, stamp_s=1.0))
    assert np.array_equal(frames[0], frames[1])
