"""Appearance knobs, camera effects, crop models and rendered frame sets."""

import argparse

import cv2
import numpy as np
import pytest
from pydantic import ValidationError

from agritwin.camera_model import CameraModel
from agritwin.sim.appearance import KNOBS, AppearanceSpec, draw_appearance
from agritwin.sim.camera_effects import CameraEffects, EffectsState
from agritwin.sim.crop_models import crop_mesh


def test_appearance_is_drawn_by_the_seed_within_its_ranges():
    a, b, c = (draw_appearance(AppearanceSpec(), s) for s in (1, 1, 2))
    assert a == b and a != c
    for name, (_, _, (lo, hi), _) in KNOBS.items():
        assert lo <= getattr(a, name) <= hi


def test_a_given_knob_is_kept_and_leaves_the_others_unchanged():
    free = draw_appearance(AppearanceSpec(), 5)
    fixed = draw_appearance(AppearanceSpec(soil_value=60.0), 5)
    assert fixed.soil_value == 60.0
    assert fixed.plant_hue_deg == free.plant_hue_deg and fixed.jpeg_quality == free.jpeg_quality


def test_a_knob_out_of_its_bounds_is_refused():
    with pytest.raises(ValidationError, match="jpeg_quality"):
        AppearanceSpec(jpeg_quality=150)


def test_leaf_colours_vary_between_prototypes_and_stay_greenish():
    look = draw_appearance(AppearanceSpec(yellowed_fraction=0.0), 3)
    colours = np.array([look.leaf_rgba((0, v, b))[:3] for v in range(4) for b in range(6)])
    assert colours.std(axis=0).max() > 0.005
    assert (colours[:, 1] >= colours[:, 2]).all()


def _apply(effects: CameraEffects, img: np.ndarray, *, read: float = 0.0, seed: int = 0) -> np.ndarray:
    state = EffectsState(CameraModel(), effects, np.random.default_rng(seed))
    return state.apply(img, np.ones(3), np.zeros(2), read_noise_std=read)


def test_an_ideal_camera_changes_nothing():
    img = np.random.default_rng(0).integers(0, 256, (300, 400, 3)).astype(np.uint8)
    assert np.array_equal(_apply(CameraEffects(), img), img)


def test_vignetting_darkens_the_corners_not_the_centre():
    out = _apply(CameraEffects(vignetting=0.4), np.full((300, 400, 3), 200, np.uint8))
    assert out[150, 200, 0] >= 199 and out[0, 0, 0] < 140


def test_shot_noise_grows_with_the_signal():
    img = np.zeros((300, 400, 3), np.uint8)
    img[:, 200:] = 200
    out = _apply(CameraEffects(shot_noise_gain=0.5), img, read=1.0).astype(float)
    assert out[:, 220:380].std() > 3 * out[:, 20:180].std() > 0


def test_jpeg_and_motion_blur_alter_a_sharp_frame():
    img = np.zeros((300, 400, 3), np.uint8)
    img[:, ::8] = 255
    assert not np.array_equal(_apply(CameraEffects(jpeg_quality=60), img), img)
    state = EffectsState(CameraModel(), CameraEffects(exposure_time_ms=20.0), np.random.default_rng(0))
    blurred = state.apply(img, np.ones(3), np.array([30.0, 0.0]), read_noise_std=0.0)
    assert blurred[:, ::8].mean() < 200  # vertical lines smeared sideways


def test_lens_distortion_maps_round_trip_through_the_camera_model():
    model = CameraModel(distortion_k1=-0.2)
    uv = np.array([[20.0, 30.0], [380.0, 270.0], [199.5, 149.5]])
    ideal = model.undistort_pixels(uv)
    assert np.allclose(ideal[2], uv[2], atol=1e-3)
    assert np.linalg.norm(ideal[0] - (199.5, 149.5)) > np.linalg.norm(uv[0] - (199.5, 149.5))  # barrel: corners pulled in


@pytest.mark.parametrize("crop", ["maize", "soybean", "sunflower", "sugar_beet"])
def test_crop_models_fill_the_unit_envelope_and_grow(crop):
    young, old = crop_mesh(crop, 1, stage=0.0), crop_mesh(crop, 1, stage=1.0)
    for m in (young, old):
        assert np.abs(m.vertices[:, :2]).max() == pytest.approx(1.0) and m.vertices[:, 2].max() == pytest.approx(1.0)
        assert m.indices.max() < len(m.vertices)
    assert len(old.indices) > len(young.indices)


def test_render_sets_are_deterministic_and_spread_along_the_rows(tmp_path):
    from agritwin.commands.render import run

    dirs = []
    for k in range(2):
        out = tmp_path / f"set{k}"
        run(argparse.Namespace(scenario="scenarios/quickstart.yaml", robot=None, out=out, frames=3,
                               camera="oblique", seed=None, look=None))
        dirs.append(sorted(out.iterdir()))
    assert len(dirs[0]) == 3
    frames = [[cv2.imread(str(p)) for p in d] for d in dirs]
    for a, b in zip(*frames):
        assert np.array_equal(a, b)
    assert not np.array_equal(frames[0][0], frames[0][1])


def test_the_realistic_look_is_opt_in(tmp_path):
    """Without an appearance section a scenario keeps the classic look (the closed-loop baselines'); --look
    realistic (the default of --frames sets) turns the seeded realistic look on."""
    from agritwin.commands.render import run
    from agritwin.scenario import load_scenario

    scenario, _ = load_scenario("scenarios/quickstart.yaml")
    assert scenario.appearance is None
    frames = {}
    for look in ("scenario", "realistic"):
        out = tmp_path / f"{look}.png"
        run(argparse.Namespace(scenario="scenarios/quickstart.yaml", robot=None, out=out, frames=None,
                               camera="scenario", seed=None, look=look))
        frames[look] = cv2.imread(str(out))
    assert frames["scenario"].shape == frames["realistic"].shape
    assert np.abs(frames["scenario"].astype(int) - frames["realistic"].astype(int)).mean() > 5


def test_white_balance_moves_colour_not_brightness():
    from agritwin.sim.camera_effects import LUMA_RGB, white_balance_gains

    assert np.allclose(white_balance_gains(0.0), 1.0)
    cold, warm = white_balance_gains(-0.1), white_balance_gains(0.1)
    assert cold[2] > cold[0] and warm[0] > warm[2]
    for g in (cold, warm):
        assert abs(float(np.dot(LUMA_RGB, g)) - 1.0) < 1e-6
    grey = np.full((300, 400, 3), 120, np.uint8)
    out = _apply(CameraEffects(white_balance_shift=-0.1), grey).astype(float).mean(axis=(0, 1))
    assert out[2] > out[0] + 15  # a cold cast: blue above red
    green, magenta = white_balance_gains(0.0, 0.1), white_balance_gains(0.0, -0.1)
    assert green[1] > green[0] == green[2] and magenta[1] < magenta[0] == magenta[2]
    assert abs(float(np.dot(LUMA_RGB, green)) - 1.0) < 1e-6


def test_fast_soil_noise_is_the_classic_noise():
    from agritwin.sim.ground import _value_noise, _value_noise_fast

    for lattice_m in (0.016, 0.1, 0.5, 1.6):
        for x0, y0 in ((-0.004, -0.004), (3.996, -6.004)):
            a = _value_noise(7, x0, y0, 300, 0.004, lattice_m, 3)
            b = _value_noise_fast(7, x0, y0, 300, 0.004, lattice_m, 3)
            assert np.abs(a - b).max() < 1e-5


def test_soil_tiles_are_deterministic_and_seamless_enough():
    from agritwin.scenario import load_field_spec
    from agritwin.sim.field import build_field
    from agritwin.sim.ground import GroundRenderer
    from agritwin.sim.lighting import LightingSpec

    spec = load_field_spec("assets/fields/demo-6rows.yaml", {"soil": {"residue_fraction": 0.2}})
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    look = draw_appearance(AppearanceSpec(stone_density_per_m2=100, clod_density_per_m2=800), 3)
    tiles = [GroundRenderer(field, LightingSpec(), look)._make_tile(2, 1) for _ in range(2)]
    assert np.array_equal(tiles[0], tiles[1])
    right = GroundRenderer(field, LightingSpec(), look)._make_tile(3, 1)
    # Neighbouring tiles overlap by two pixels (the pad): objects drawn across the border match there.
    assert np.abs(tiles[0][:, -2:].astype(int) - right[:, :2].astype(int)).mean() < 12


def test_camera_sharpening_steepens_edges_and_leaves_flat_areas_alone():
    img = np.full((300, 400, 3), 100, np.uint8)
    img[:, 200:] = 160
    img = cv2.GaussianBlur(img, (0, 0), 0.8)
    soft, sharp = _apply(CameraEffects(), img), _apply(CameraEffects(sharpening=1.0), img)
    step = lambda a: float(np.abs(np.diff(a[150, 190:210, 1].astype(float))).max())
    assert step(sharp) > 1.2 * step(soft)
    assert sharp[150, 198, 1] < soft[150, 198, 1] and sharp[150, 201, 1] > soft[150, 201, 1]  # over/undershoot
    assert np.array_equal(sharp[:, :150], soft[:, :150]) and np.array_equal(sharp[:, 260:], soft[:, 260:])
