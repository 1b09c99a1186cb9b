import numpy as np
import pytest

from agritwin.perception.rows import RowParams, detect_rows

from .synth import SynthRows, max_row_error_px, render

TOLERANCE_PX = 3.0

CASES = {
    "straight": SynthRows(),
    "slanted": SynthRows(slant_px=60.0, shift_px=-20.0),
    "curved": SynthRows(bend_px=70.0),
    "small_image": SynthRows(width_px=320, height_px=240, spacing_px=64, blob_radius_px=6),
    "large_image": SynthRows(width_px=800, height_px=600, spacing_px=160, blob_radius_px=14, blob_step_px=10),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_rows_within_tolerance(name):
    rows = CASES[name]
    det = detect_rows(render(rows, rng=np.random.default_rng(1)))
    assert len(det.rows) >= rows.n_rows - 1
    assert max_row_error_px(det, rows) <= TOLERANCE_PX
    assert det.center is not None and 0 < det.confidence <= 1


def test_rows_ordered_left_to_right_and_centre_is_middle():
    rows = SynthRows()
    det = detect_rows(render(rows, rng=np.random.default_rng(2)))
    bottom = [r.x_at(rows.height_px - 1) for r in det.rows]
    assert bottom == sorted(bottom)
    assert abs(det.center.x_at(rows.height_px - 1) - rows.x_true(2, rows.height_px - 1)) <= TOLERANCE_PX


def test_gap_filled_from_spacing():
    rows = SynthRows()
    img = render(rows, rng=np.random.default_rng(3), gaps={1: (0, 130), 3: (150, 300)})
    det = detect_rows(img)
    assert max_row_error_px(det, rows) <= TOLERANCE_PX


def test_weeds_between_rows_rejected():
    rows = SynthRows()
    det = detect_rows(render(rows, rng=np.random.default_rng(4), n_weeds=12))
    assert max_row_error_px(det, rows) <= TOLERANCE_PX


def test_row_api_shapes():
    det = detect_rows(render(SynthRows(), rng=np.random.default_rng(5)))
    row = det.rows[0]
    assert isinstance(row.x_at(10.0), float)
    assert row.x_at(np.arange(4)).shape == (4,)
    rho, theta = row.line
    assert np.radians(30) <= theta <= np.radians(150)
    assert row.points_xy.shape[1] == 2
    cols = det.columns_around_center(np.arange(300), count=3)
    assert cols.shape == (300, 3) and np.isfinite(cols).all()


@pytest.mark.parametrize("frame", [
    np.full((300, 400, 3), (125, 95, 65), np.uint8),   # bare soil
    np.full((300, 400, 3), (40, 200, 40), np.uint8),   # all green
    np.zeros((300, 400, 3), np.uint8),                 # black
    np.zeros((1, 1, 3), np.uint8),                     # 1×1
    np.full((1, 1, 3), (0, 255, 0), np.uint8),
    np.zeros((2, 500, 3), np.uint8),
])
def test_degenerate_frames_give_no_rows(frame):
    det = detect_rows(frame)
    assert det.rows == [] and det.center is None and det.confidence == 0.0


@pytest.mark.parametrize("bad", [
    np.zeros((30, 40, 3), np.float32),
    np.zeros((30, 40), np.uint8),
    np.zeros((30, 40, 4), np.uint8),
    np.zeros((0, 40, 3), np.uint8),
    [[1, 2, 3]],
])
def test_bad_input_raises_value_error(bad):
    with pytest.raises(ValueError):
        detect_rows(bad)


def test_params_carry_paper_names():
    p = RowParams()
    assert p.strips.n_strips == 10
    assert (p.hough.theta_min_deg, p.hough.theta_max_deg, p.hough.theta_step_deg) == (30.0, 150.0, 1.0)
    for name in ("G_T_strip_frac", "D_T_width_frac"):
        assert hasattr(p.strips, name)
    assert hasattr(p.greenness, "k_scale")
