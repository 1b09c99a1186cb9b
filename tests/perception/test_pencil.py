"""The perspective (pencil) detector on synthetic frames with what real fields have: hard shadows, straw residue,
tyre tracks, dense weeds between rows; and the camera prior."""

import cv2
import numpy as np
import pytest

from agritwin.camera_model import CameraModel
from agritwin.perception.pencil import PencilParams, prior_from_camera
from agritwin.perception.rows import RowParams, detect_rows

from .synth import SynthRows, render

PENCIL = RowParams(method="pencil")
ROWS = SynthRows(horizon_px=-150.0)
Y_CHECK = np.linspace(ROWS.height_px - 1, 0.4 * ROWS.height_px, 6)
STRAW_RGB = (205, 190, 140)
TRACK_RGB = (70, 55, 40)


def _shadow(img, rng):
    out = img.astype(np.float32)
    # A hard-edged shadow over the left 45 % and the robot's own shadow across the bottom, as in CRDLD.
    out[:, : int(0.45 * img.shape[1])] *= 0.35
    out[int(0.8 * img.shape[0]):, :] *= 0.5
    return np.clip(out, 0, 255).astype(np.uint8)


def _residue(img, rng):
    out = img.copy()
    h, w = img.shape[:2]
    for _ in range(250):
        y, x = rng.integers(0, h), rng.integers(0, w)
        length, angle = rng.uniform(5, 20), rng.uniform(0, np.pi)
        ys = np.clip(np.round(y + np.arange(int(length)) * np.sin(angle)).astype(int), 0, h - 1)
        xs = np.clip(np.round(x + np.arange(int(length)) * np.cos(angle)).astype(int), 0, w - 1)
        out[ys, xs] = STRAW_RGB
    return out


def _tracks(img, rng):
    out = img.copy()
    h = img.shape[0]
    for k in (0.5, 2.5):  # dark wheel ruts halfway between rows
        for y in range(h):
            xm = (ROWS.x_true(int(k), y) + ROWS.x_true(int(k) + 1, y)) / 2
            half = 0.15 * ROWS.spacing_px * ROWS.scale(y)
            out[y, max(0, int(xm - half)):max(0, int(xm + half))] = TRACK_RGB
    return out


def _none(img, rng):
    return img


def _centre_error_px(det) -> float:
    true = ROWS.x_true((ROWS.n_rows - 1) // 2, Y_CHECK)
    return float(np.max(np.abs(det.center.x_at(Y_CHECK) - true)))


@pytest.mark.parametrize("effect", [_none, _shadow, _residue, _tracks])
def test_centre_row_through_field_effects(effect):
    rng = np.random.default_rng(3)
    img = effect(render(ROWS, rng=rng), rng)
    det = detect_rows(img, PENCIL)
    assert det.center is not None
    assert _centre_error_px(det) < 0.1 * ROWS.spacing_px


def test_dense_weeds_between_rows():
    """Weeds everywhere (small plants scattered uniformly, about as much green again as a sparse crop)."""
    rng = np.random.default_rng(4)
    img = render(ROWS, rng=rng)
    for _ in range(300):
        x, y = rng.uniform(0, ROWS.width_px), rng.uniform(0, ROWS.height_px)
        cv2.circle(img, (int(x), int(y)), int(rng.integers(2, 5)), (60, 140, 50), -1)
    det = detect_rows(img, PENCIL)
    assert _centre_error_px(det) < 0.1 * ROWS.spacing_px


def test_neighbours_evenly_spaced():
    det = detect_rows(render(ROWS, rng=np.random.default_rng(5)), PENCIL)
    cols = det.columns_around_center(np.array([ROWS.height_px - 1.0]), count=3)[0]
    truth = [ROWS.x_true(k, ROWS.height_px - 1) for k in (1, 2, 3)]
    assert np.max(np.abs(cols - truth)) < 0.1 * ROWS.spacing_px


def test_bare_soil_gives_no_rows_or_low_support():
    soil = render(SynthRows(n_rows=0), rng=np.random.default_rng(6))
    det = detect_rows(soil, PENCIL)
    assert det.center is None or det.support < 0.5


def test_prior_finds_own_row_off_centre():
    """The robot 0.2 m to the right of its row: the centre-line is nearer a neighbour's inter-row than the row the
    prior says it follows, and the prior's own row is the one reported."""
    camera = CameraModel()
    spacing_m = 0.5
    prior = prior_from_camera(camera, row_spacing_m=spacing_m, lateral_offset_m=0.2)
    # Plant the rows on the ground through the camera model so the prior and the frame agree.
    img = np.empty((camera.height_px, camera.width_px, 3), np.uint8)
    img[:] = (125, 95, 65)
    near = camera.pixels_to_ground(np.array([[camera.cx, camera.height_px - 1.0]]))[0][0]
    xg = np.arange(near - 0.2, 8.0, 0.04)
    for j in range(-3, 4):
        ground = np.stack([xg, np.full_like(xg, 0.2 + j * spacing_m)], axis=1)
        pix, ok = camera.ground_to_pixels(ground)
        for (u, v), front in zip(pix, ok):
            if front and 0 <= u < camera.width_px and 0 <= v < camera.height_px:
                cv2.circle(img, (int(u), int(v)), 4, (55, 150, 45), -1)
    det = detect_rows(img, PENCIL, prior=prior)
    assert det.center is not None
    assert abs(det.center.x_at(camera.height_px - 1.0) - prior.own_row_px) < 0.1 * prior.spacing_px


def test_pencil_params_reject_unknown_index():
    with pytest.raises(ValueError, match="index"):
        detect_rows(render(ROWS, rng=np.random.default_rng(0)), RowParams(method="pencil",
                                                                          pencil=PencilParams(index="ndvi")))


def test_paper_mode_gives_straight_hough_rows():
    rows = SynthRows()
    det = detect_rows(render(rows, rng=np.random.default_rng(7)), RowParams(method="paper"))
    assert len(det.rows) >= 3
    assert all(len(r.coeffs) == 2 for r in det.rows)  # one straight line per Hough peak, no curve fitting
    y = np.array([rows.height_px - 1.0, rows.height_px / 2])
    true = rows.x_true((rows.n_rows - 1) // 2, y)
    assert np.max(np.abs(det.center.x_at(y) - true)) < 0.1 * rows.spacing_px


def test_unknown_method_is_a_value_error():
    with pytest.raises(ValueError, match="method"):
        detect_rows(render(ROWS, rng=np.random.default_rng(0)), RowParams(method="magic"))


def _leaf_pulled_fit(tukey: bool) -> float:
    """The own-row fit of a straight row x = 60 + 0.1·u with a leaf (a pixel clump) 0.18 spacing to its right
    near the bottom, inside the fit's band: the largest error of the fitted row along the height, in pixels."""
    from agritwin.perception.pencil_rows import own_rows

    spacing = 30.0
    u_row = np.repeat(np.arange(0.0, 90.0), 2)
    x_row = 60.0 + 0.1 * u_row + np.tile([-0.5, 0.5], 90)
    u_leaf = np.repeat(np.arange(0.0, 15.0), 6)
    x_leaf = 60.0 + 0.1 * u_leaf + 0.18 * spacing + np.tile(np.linspace(-1.0, 1.0, 6), 15)
    x, u = np.concatenate([x_row, x_leaf]), np.concatenate([u_row, u_leaf])
    model = np.array([60.0, spacing, 0.1, 0.0, 0.0])  # one lattice row at k = 0, parallel rows
    coef = own_rows(x, u, model, np.array([0.0]), 89.0, 0.2, 1, 4, 30, 0.0, 0.0, tukey)[0]
    uu = np.arange(0.0, 90.0)
    return float(np.max(np.abs(coef[0] + coef[1] * uu - (60.0 + 0.1 * uu))))


def test_tukey_own_fit_resists_a_leaf_in_the_band():
    plain, robust = _leaf_pulled_fit(False), _leaf_pulled_fit(True)
    # At 0.9 of the band the leaf's pixels weigh (1 − 0.9²)² ≈ 0.04 of a row pixel; with the hard band, as much.
    assert robust < 0.6 * plain


@pytest.mark.parametrize("effect", [_none, _shadow, _residue, _tracks])
def test_tukey_box_linear_setting_through_field_effects(effect):
    """The round-3 options (Tukey own rows in a 0.3 band, the box-blur shrink) on the same synthetic fields."""
    rng = np.random.default_rng(3)
    img = effect(render(ROWS, rng=rng), rng)
    params = RowParams(method="pencil", pencil=PencilParams(own_tukey=True, band_frac=0.3, shrink="box_linear"))
    det = detect_rows(img, params)
    assert det.center is not None
    assert _centre_error_px(det) < 0.1 * ROWS.spacing_px


def test_box_linear_shrink_is_close_to_the_area_average():
    from agritwin.perception.pencil import shrink_frame

    img = render(ROWS, rng=np.random.default_rng(8))
    size = (128, int(round(img.shape[0] * 128 / img.shape[1])))
    area = shrink_frame(img, size, method="area").astype(float)
    fast = shrink_frame(img, size, method="box_linear").astype(float)
    assert fast.shape == area.shape
    assert np.mean(np.abs(fast - area)) < 3.0
    with pytest.raises(ValueError, match="shrink"):
        shrink_frame(img, size, method="nearest")


def test_stage_fields_cover_every_pencil_param():
    """A new PencilParams field must say which stage reads it, or re-detections would share a stale search."""
    from dataclasses import fields

    from agritwin.perception.pencil import FIT_FIELDS, SEARCH_FIELDS

    names = {f.name for f in fields(PencilParams)}
    assert set(SEARCH_FIELDS) | set(FIT_FIELDS) == names
    assert not set(SEARCH_FIELDS) & set(FIT_FIELDS)


def test_shared_stage_cache_gives_the_same_pencils():
    from dataclasses import replace

    from agritwin.perception.pencil import detect_pencil

    img = _shadow(render(ROWS, rng=np.random.default_rng(5)), None)
    base = PencilParams(index="exg", own_tukey=True, band_frac=0.3, slant_penalty=1.0)
    settings = [base, replace(base, band_frac=0.15), replace(base, index="nexg"), replace(base, own_degree=2), base]
    cache: dict = {}
    for s in settings:
        shared, alone = detect_pencil(img, params=s, cache=cache), detect_pencil(img, params=s)
        np.testing.assert_array_equal(shared.rows_u, alone.rows_u)
        np.testing.assert_array_equal(shared.model, alone.model)
        assert (shared.center, shared.support, shared.contrast) == (alone.center, alone.support, alone.contrast)
    assert sum(k[0] == "search" for k in cache) == 2  # exg and nexg: the band and degree changes reused a search


def test_bend_threshold_picks_the_quadratic_or_the_straight_own_fit():
    """bend_min_frac keeps a row's quadratic fit only where it bends more than the threshold: near 0 every row is
    the quadratic (own_degree 2), huge none is (own_degree 1)."""
    from dataclasses import replace

    from agritwin.perception.pencil import detect_pencil

    img = render(replace(ROWS, bend_px=30.0), rng=np.random.default_rng(9))
    base = PencilParams(index="exg", own_tukey=True, band_frac=0.3, slant_penalty=1.0, bend_prior_weight=0.1)
    straight = detect_pencil(img, params=base).rows_u
    quadratic = detect_pencil(img, params=replace(base, own_degree=2)).rows_u
    assert np.any(quadratic[:, 2] != 0.0)
    np.testing.assert_array_equal(detect_pencil(img, params=replace(base, bend_min_frac=1e6)).rows_u, straight)
    bent = detect_pencil(img, params=replace(base, bend_min_frac=1e-12)).rows_u
    np.testing.assert_array_equal(bent[bent[:, 2] != 0.0], quadratic[quadratic[:, 2] != 0.0])
