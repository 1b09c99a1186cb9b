"""The confidence features of a detection on synthetic perspective frames, where lean and convergence are known."""

import numpy as np
import pytest

from agritwin.perception.confidence import FEATURE_NAMES, ConfidenceParams, calibrated, confidence_features
from agritwin.perception.rows import RowParams, detect_rows

from .synth import SynthRows, render

PENCIL = RowParams(method="pencil")
LEAN = FEATURE_NAMES.index("lean")
CONVERGE = FEATURE_NAMES.index("converge")


def _features(rows: SynthRows, seed: int = 0):
    det = detect_rows(render(rows, rng=np.random.default_rng(seed)), PENCIL)
    assert det.center is not None
    return confidence_features(det)


def test_convergence_is_frame_height_over_vanishing_height():
    rows = SynthRows(horizon_px=-150.0)
    # Rows of SynthRows meet at y = horizon_px, (H − 1 − horizon) above the bottom row.
    expected = rows.height_px / (rows.height_px - 1 - rows.horizon_px)
    assert _features(rows)[CONVERGE] == pytest.approx(expected, abs=0.12)


def test_parallel_rows_do_not_converge():
    assert abs(_features(SynthRows(horizon_px=-1e6))[CONVERGE]) < 0.1


def test_lean_of_the_centre_row():
    upright = _features(SynthRows(horizon_px=-150.0))[LEAN]
    rows = SynthRows(horizon_px=-150.0, shift_px=35.0)
    # Shifted 35 px right, the centre row is a straight line towards the vanishing point (H − 1 − horizon) above
    # the bottom row: |dx/dy| = shift / that height.
    assert upright < 0.03
    assert _features(rows)[LEAN] == pytest.approx(35.0 / (rows.height_px - 1 - rows.horizon_px), abs=0.03)


def test_no_rows_gives_fixed_features_and_low_confidence():
    soil = render(SynthRows(n_rows=0), rng=np.random.default_rng(1))
    det = detect_rows(soil, RowParams(method="pencil"))
    if det.center is None:
        f = confidence_features(det)
        assert f[LEAN] == 0.0 and f[CONVERGE] == 0.0
    weights = tuple(0.5 for _ in FEATURE_NAMES)
    p = calibrated(confidence_features(det), ConfidenceParams(bias=-20.0, weights=weights))
    assert 0.0 <= p < 0.01


def test_slant_penalty_keeps_upright_rows():
    from dataclasses import replace

    rows = SynthRows(horizon_px=-150.0)
    img = render(rows, rng=np.random.default_rng(2))
    plain = detect_rows(img, PENCIL)
    penalised = detect_rows(img, replace(PENCIL, pencil=replace(PENCIL.pencil, slant_penalty=2.0)))
    y = np.linspace(rows.height_px - 1, 0.4 * rows.height_px, 6)
    assert np.max(np.abs(penalised.center.x_at(y) - plain.center.x_at(y))) < 0.05 * rows.spacing_px


def test_weights_for_another_feature_list_are_rejected():
    with pytest.raises(ValueError, match="weights"):
        ConfidenceParams(bias=0.0, weights=(1.0,) * (len(FEATURE_NAMES) - 2))


def _synthetic(n, rng, *, informative=True):
    x = rng.normal(size=(n, 2))
    p_hit = 1.0 / (1.0 + np.exp(-3.0 * x[:, 0])) if informative else np.full(n, 0.6)
    return x, rng.random(n) < p_hit


def test_precision_fit_holds_its_precision_on_new_photos():
    from agritwin.perception.confidence import fit_for_precision

    rng = np.random.default_rng(7)
    x, y = _synthetic(400, rng)
    w = fit_for_precision(x, y, precision=0.95, seed=1)
    xt, yt = _synthetic(4000, rng)
    sure = w[0] + xt @ w[1:] >= 0.0  # probability ≥ 0.5
    assert 0.1 <= sure.mean() <= 0.6  # a real share of the photos, not the top few
    assert yt[sure].mean() >= 0.93


def test_precision_fit_gives_nothing_confident_without_signal():
    from agritwin.perception.confidence import fit_for_precision

    rng = np.random.default_rng(8)
    x, y = _synthetic(400, rng, informative=False)
    w = fit_for_precision(x, y, precision=0.95, seed=1)
    xt, _ = _synthetic(4000, rng, informative=False)
    assert np.mean(w[0] + xt @ w[1:] >= 0.0) < 0.01


def test_on_green_is_high_on_the_row_and_low_between_rows():
    from dataclasses import replace

    from agritwin.perception.confidence import on_green

    det = detect_rows(render(SynthRows(horizon_px=-150.0), rng=np.random.default_rng(3)), PENCIL)
    assert det.center is not None
    assert on_green(det) >= 0.8
    # The same frame with the centre row moved half a spacing sideways (a row traced through the soil between).
    c, h = det.center, det.height_px
    half = 0.5 * (det.rows[det.center_index + 1].x_at(h - 1.0) - c.x_at(h - 1.0))
    between = replace(c, coeffs=np.asarray(c.coeffs, float) + np.r_[np.zeros(len(c.coeffs) - 1), half])
    assert on_green(replace(det, center=between)) <= 0.2
