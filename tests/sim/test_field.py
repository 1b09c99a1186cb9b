"""The procedural field model: determinism, geometry against the spec, weeds, ground truth export."""

import json

import numpy as np
import pytest

from agritwin.scenario import load_field_spec
from agritwin.sim.field import KIND_BROAD, KIND_CROP, build_field, row_pose
from agritwin.sim.field_spec import FieldSpec

DEMO = "assets/fields/demo-6rows.yaml"


def make(overrides=None, seed=1):
    return build_field(load_field_spec(DEMO, overrides or {}), rng=np.random.default_rng(seed), seed=seed)


def test_same_seed_gives_identical_field_and_other_seed_differs():
    a, b, c = make(seed=5), make(seed=5), make(seed=6)
    assert json.dumps(a.truth_dict()) == json.dumps(b.truth_dict())
    assert not np.array_equal(a.plants.xy, c.plants.xy)


@pytest.mark.parametrize("spacing", [0.5, 0.75, 0.9])
def test_row_spacing_matches_request_within_1cm(spacing):
    f = make({"rows": {"spacing_m": spacing, "count": 4}, "perimeter": [[-5, -5], [30, -5], [30, 8], [-5, 8]]})
    crop = f.plants.kind == KIND_CROP
    # Row positions measured from the plants themselves (mean lateral position per row), not from the spec.
    centres = [f.plants.xy[crop & (f.plants.row == i), 1].mean() for i in range(4)]
    assert np.allclose(np.diff(centres), spacing, atol=0.01)


@pytest.mark.parametrize("spacing", [0.15, 0.25, 0.35])
def test_plant_spacing_matches_request_within_1cm(spacing):
    f = make({"plants": {"spacing_m": spacing, "gap_fraction": 0.0}})
    x = np.sort(f.plants.xy[(f.plants.kind == KIND_CROP) & (f.plants.row == 0), 0])
    assert abs(np.mean(np.diff(x)) - spacing) < 0.01


def test_gaps_remove_about_the_requested_fraction():
    full = make({"plants": {"gap_fraction": 0.0}})
    gappy = make({"plants": {"gap_fraction": 0.3}})
    n_full = (full.plants.kind == KIND_CROP).sum()
    n_gappy = (gappy.plants.kind == KIND_CROP).sum()
    assert 0.6 < n_gappy / n_full < 0.8


def test_weed_density_and_mix_follow_the_knobs():
    f = make({"weeds": {"density_per_m2": 5.0, "broad_fraction": 0.8, "patch_fraction": 0.0}})
    spec = f.spec
    band_area = spec.rows.length_m * spec.rows.count * spec.rows.spacing_m
    weeds = f.plants.kind != KIND_CROP
    assert 0.8 * 5.0 < weeds.sum() / band_area < 1.2 * 5.0
    broad = (f.plants.kind == KIND_BROAD).sum() / weeds.sum()
    assert 0.7 < broad < 0.9
    none = make({"weeds": {"density_per_m2": 0.0}})
    assert (none.plants.kind != KIND_CROP).sum() == 0


def test_weeds_grow_in_and_between_rows():
    f = make({"weeds": {"density_per_m2": 5.0}})
    y = f.plants.xy[f.plants.kind != KIND_CROP, 1]
    off = np.abs((y / 0.75) - np.round(y / 0.75))  # 0 on a row line, 0.5 midway between rows
    assert (off < 0.15).any() and (off > 0.35).any()


def test_sine_rows_follow_their_formula():
    f = make({"rows": {"shape": "sine", "amplitude_m": 0.3, "period_m": 10.0}, "plants": {"jitter_across_m": 0}})
    line = f.planned_rows[1].centerline
    expected = 0.75 + 0.3 * np.sin(2 * np.pi * line[:, 0] / 10.0)
    assert np.allclose(line[:, 1], expected, atol=1e-9)


def test_arc_rows_are_concentric_and_keep_their_spacing():
    spec = load_field_spec(DEMO, {"rows": {"shape": "arc", "radius_m": 12.0, "count": 3, "length_m": 10.0},
                                  "perimeter": [[-5, -5], [30, -5], [30, 30], [-5, 30]]})
    f = build_field(spec, rng=np.random.default_rng(0))
    centre = np.array([0.0, 12.0])
    radii = [np.linalg.norm(r.centerline - centre, axis=1) for r in f.planned_rows]
    for i, r in enumerate(radii):
        assert np.allclose(r, 12.0 - 0.75 * i, atol=1e-9)


def test_arc_tighter_than_3m_is_rejected():
    with pytest.raises(Exception, match="radius"):
        FieldSpec(name="x", perimeter=[(0, 0), (1, 0), (1, 1)], rows={"shape": "arc", "radius_m": 5.0, "count": 4})


def test_row_pose_lies_on_the_row_and_points_along_it():
    f = make()
    pose = row_pose(f.planned_rows[2], 3.0, offset_m=0.1)
    assert pose.x_m == pytest.approx(3.0) and pose.y_m == pytest.approx(1.6) and pose.yaw_rad == pytest.approx(0.0)


def test_hectare_field_generates_quickly_enough_to_load():
    spec = load_field_spec("assets/fields/hectare.yaml")
    f = build_field(spec, rng=np.random.default_rng(0))
    assert len(f.rows) == 130 and (f.plants.kind == KIND_CROP).sum() > 45000
    near = f.index.query_radius(f.plants.xy, np.array([50.0, 50.0]), 2.0)
    brute = np.nonzero(np.linalg.norm(f.plants.xy - [50.0, 50.0], axis=1) <= 2.0)[0]
    assert set(near.tolist()) == set(brute.tolist())


NO_SOWING_ERROR = {"sowing": {"pass_offset_sd_m": 0, "pass_heading_sd_deg": 0, "wobble_amplitude_m": 0}}


def test_without_sowing_error_the_rows_are_planted_as_planned():
    f = make(NO_SOWING_ERROR)
    for planted, planned in zip(f.rows, f.planned_rows):
        assert np.array_equal(planted.centerline, planned.centerline)


def test_sowing_error_moves_the_plants_not_the_weeds():
    exact, sown = make(NO_SOWING_ERROR, seed=3), make(seed=3)
    crop = exact.plants.kind == KIND_CROP
    assert np.array_equal(exact.plants.kind, sown.plants.kind)
    assert np.array_equal(exact.plants.xy[~crop], sown.plants.xy[~crop])
    moved = np.abs(sown.plants.xy[crop, 1] - exact.plants.xy[crop, 1])
    assert moved.max() > 0.002


def test_rows_of_one_pass_share_their_errors_and_passes_differ():
    f = make({"rows": {"count": 4}, "sowing": {"rows_per_pass": 2, "wobble_amplitude_m": 0}}, seed=2)
    shift = [r.centerline[:, 1] - p.centerline[:, 1] for r, p in zip(f.rows, f.planned_rows)]
    assert np.allclose(shift[0], shift[1]) and np.allclose(shift[2], shift[3])
    assert not np.allclose(shift[0], shift[2])


def test_default_sowing_error_is_a_few_centimetres():
    # Over many fields (seeds), the rows' rms distance from their plan is what the defaults describe (~2.3 cm).
    rms = []
    for seed in range(40):
        f = make(seed=seed)
        rms.append(np.sqrt(np.mean([(r.centerline[:, 1] - p.centerline[:, 1]) ** 2
                                    for r, p in zip(f.rows, f.planned_rows)])))
    assert 0.012 < np.sqrt(np.mean(np.square(rms))) < 0.035
