import numpy as np

from agritwin.perception.greenness import GreennessParams, binarize, excess_green
from agritwin.perception.hough import HoughParams, hough_lines
from agritwin.perception.rowfit import fill_from_spacing
from agritwin.perception.strips import StripParams, localization_points, strip_bounds


def test_excess_green_is_eq_1():
    rgb = np.array([[[10, 10, 10], [0, 200, 0], [100, 120, 50], [200, 100, 50]]], np.uint8)
    r, g, b = (rgb[..., i].astype(int) for i in range(3))
    expected = np.clip(2 * g - r - b, 0, 255)
    assert (excess_green(rgb) == expected).all()
    assert excess_green(rgb)[0, 1] == 255 and excess_green(rgb)[0, 3] == 0


def test_excess_green_is_eq_1_for_every_red_green_pair():
    # All 65 536 (R, G) pairs with blue at its extremes, at the saturation edges and mid-range: the one-pass
    # fixed-point transform must agree with the integer formula everywhere.
    rg = np.stack(np.meshgrid(np.arange(256), np.arange(256), indexing="ij"), axis=-1).reshape(-1, 2)
    for blue in (0, 1, 2, 127, 128, 129, 253, 254, 255):
        rgb = np.concatenate([rg, np.full((len(rg), 1), blue)], axis=1).astype(np.uint8).reshape(256, 256, 3)
        r, g, b = (rgb[..., i].astype(int) for i in range(3))
        assert (excess_green(rgb) == np.clip(2 * g - r - b, 0, 255)).all()


def test_excess_green_of_a_view_and_a_single_pixel():
    rgb = np.random.default_rng(0).integers(0, 256, (7, 9, 3), dtype=np.uint8)
    view = rgb[:, ::-2]
    r, g, b = (view[..., i].astype(int) for i in range(3))
    assert (excess_green(view) == np.clip(2 * g - r - b, 0, 255)).all()
    assert excess_green(np.array([[[0, 255, 0]]], np.uint8)).shape == (1, 1)


def test_binarize_mean_and_otsu():
    grey = np.zeros((10, 10), np.uint8)
    grey[:, 3:5] = 200
    for method in ("mean", "otsu"):
        mask = binarize(grey, params=GreennessParams(threshold=method))
        assert mask.dtype == np.uint8 and (mask[:, 3:5] == 1).all() and mask.sum() == 20


def test_strip_bounds_any_height():
    assert list(strip_bounds(300, n_strips=10)) == list(range(0, 301, 30))
    b = strip_bounds(7, n_strips=10)
    assert b[0] == 0 and b[-1] == 7 and len(b) == 8


def test_localization_points_mid_points_and_D_T():
    mask = np.zeros((30, 100), np.uint8)
    mask[:, 20:30] = 1      # a crop run: kept, mid-point 24.5
    mask[:, 60:61] = 1      # one column: narrower than D_T, dropped
    pts = localization_points(mask, params=StripParams(n_strips=3, D_T_width_frac=0.03, smooth_width_frac=0.0))
    assert np.allclose(pts.x_px, 24.5) and list(pts.y_px) == [4.5, 14.5, 24.5]


def test_hough_finds_a_known_line():
    y = np.arange(10) * 30 + 14.5
    x = 100 + 0.5 * y
    lines = hough_lines(x, y, np.arange(10), n_strips=10, width_px=400, params=HoughParams())
    assert len(lines) == 1
    assert abs(np.degrees(lines[0].theta_rad) - np.degrees(np.arctan2(1, 0.5))) <= 1.0
    assert np.abs(lines[0].x_at(y) - x).max() <= 3.0


def test_fill_from_spacing():
    table = np.array([[10.0, 20.0, np.nan, 40.0], [10.0, 20.0, 30.0, np.nan]])
    filled = fill_from_spacing(table)
    assert filled[0, 2] == 30.0 and filled[1, 3] == 40.0
