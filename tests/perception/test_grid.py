"""The row grid's choice of lattice: spacing that closes up is rejected, a profile start repairs bad seeds."""

import dataclasses

import numpy as np

from agritwin.perception.greenness import GreennessParams, binarize, excess_green
from agritwin.perception.lattice import LatticeParams, lattice_contrasts, sample_rows
from agritwin.perception.row_grid import GridParams, fit_row_grid, profile_spacing
from agritwin.perception.row_seeds import StraightRows
from agritwin.perception.strips import StripParams, localization_point_sets

from .synth import SynthRows, render

ROWS = SynthRows(width_px=320, height_px=240, n_rows=5, spacing_px=100.0, blob_radius_px=6)


def _scene(seed=0):
    rgb = render(ROWS, rng=np.random.default_rng(seed))
    mask = binarize(excess_green(rgb), params=GreennessParams())
    points = localization_point_sets(mask, (GridParams().n_strips,), params=StripParams())[0]
    return mask, points


def _seed(xs_bottom, slopes):
    """Straight seed rows x = slope·y + intercept through the given bottom columns, over the whole height."""
    y_b = ROWS.height_px - 1
    slope = np.asarray(slopes, float)
    n = len(slope)
    return StraightRows(slope, np.asarray(xs_bottom, float) - slope * y_b, np.zeros(n), np.full(n, float(y_b)),
                        np.full(n, 10), np.arange(n))


def _true_slope(k):
    y = np.array([0.0, ROWS.height_px - 1.0])
    x = ROWS.x_true(k, y)
    return (x[1] - x[0]) / (y[1] - y[0])


def test_lattice_whose_spacing_closes_up_scores_minus_inf():
    mask, _ = _scene()
    sampled = sample_rows(mask, y_bottom_px=239.0, y_top_px=0.0, params=LatticeParams())
    true_d = ROWS.x_true(1, 239.0) - ROWS.x_true(0, 239.0)
    c = float(ROWS.x_true(2, 239.0))
    good = [c, _true_slope(2), 0.0, true_d, true_d / 239.0 * 0.4, 0.0]
    closing = [c, _true_slope(2), 0.0, true_d, true_d / 100.0, 0.0]  # spacing 0 at y = 139, negative above
    scores = lattice_contrasts(sampled, np.array([good, closing]), params=LatticeParams())
    assert np.isfinite(scores[0]) and scores[0] > 0.2
    assert scores[1] == -np.inf


def test_profile_spacing_and_its_perspective_change():
    mask = np.zeros((240, 320), np.uint8)
    mask[180:, ::40] = 1      # lowest band (rows 180–239): a row every 40 px …
    mask[120:180, ::30] = 1   # … the band above: every 30 px, as rows converge towards the horizon
    d_b, g = profile_spacing(mask, 239.0, params=GridParams())
    assert abs(g - 10 / 60) <= 0.02            # 10 px less spacing over the 60 px between the band centres
    assert abs(d_b - (40 + g * 29.5)) <= 1.0   # extrapolated from the lowest band's centre to the bottom row


def test_profile_start_repairs_seeds_at_a_false_spacing():
    # One true row and a weed line 0.6 spacings beside it: the grid refined from these seeds settles at twice the
    # true spacing (every other row missed), the column profile's spacing through the true row holds the rows.
    mask, points = _scene()
    x_row = float(ROWS.x_true(2, 239.0))
    true_d = float(ROWS.x_true(3, 239.0) - x_row)
    seeds = _seed([x_row, x_row + 60.0], [_true_slope(2), _true_slope(2)])
    grid = fit_row_grid(points, seeds, height_px=240, mask=mask, params=GridParams())
    assert grid is not None and abs(grid.spacing(239.0) - true_d) <= 0.1 * true_d
    assert abs(grid.x(np.round((x_row - grid.coeffs[0]) / grid.coeffs[3]), 239.0) - x_row) <= 5.0
    # Without the profile start the grid keeps the false spacing: the test can fail.
    no_profile = dataclasses.replace(GridParams(), profile_below_contrast=-np.inf)
    seeds_only = fit_row_grid(points, seeds, height_px=240, mask=mask, params=no_profile)
    assert seeds_only is None or abs(seeds_only.spacing(239.0) - true_d) > 0.1 * true_d
