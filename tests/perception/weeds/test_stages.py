"""The weed unit's pure stages on small synthetic arrays."""

from __future__ import annotations

import numpy as np
import pytest

from agritwin.perception.weeds.classifier import (LdaParams, balanced_accuracy, cross_validate, fit_lda,
                                                  stratified_folds)
from agritwin.perception.weeds.model import WeedModel, WeedModelError, load_model, save_model
from agritwin.perception.weeds.continuity import ContinuityParams, continuity, continuity_features
from agritwin.perception.weeds.features import granulometry, shape_features
from agritwin.perception.weeds.filters import FilterParams, edge_image, ideal_filter, scale_kernels
from agritwin.perception.weeds.regions import RegionParams, off_row, vegetation_blobs, vegetation_mask


def test_scale_kernels_have_the_papers_shapes():
    for i, s in enumerate("abcde"):
        h, v = scale_kernels(s)
        assert h.shape == (i + 2, 2) and v.shape == (2, i + 2)
        assert np.all(h[:, 0] > 0) and np.all(h[:, 1] < 0) and np.all(v[0] > 0) and np.all(v[1] < 0)
    with pytest.raises(ValueError, match="scale"):
        scale_kernels("f")


def test_ideal_filters_split_the_spectrum():
    rng = np.random.default_rng(0)
    img = rng.uniform(0, 255, (40, 60)).astype(np.float32)
    low = ideal_filter(img, kind="lowpass", cutoff_d0_cycles=5)
    high = ideal_filter(img, kind="highpass", cutoff_d0_cycles=5)
    # Both keep the mean; together they rebuild the image plus one extra mean.
    assert np.allclose(low + high - img.mean(), img, atol=1e-2)
    assert low.std() < img.std() and np.isclose(high.mean(), img.mean(), atol=1e-3)


def test_edge_image_finds_a_vertical_step_only_at_the_step():
    img = np.zeros((20, 20), dtype=np.float32)
    img[:, 10:] = 200
    e = edge_image(img, scale="c", params=FilterParams())
    cols = np.flatnonzero(e.any(axis=0))
    assert set(cols) <= {9, 10, 11} and e[:, cols].all(axis=0).any()


def test_continuity_is_high_along_a_line_and_low_across_it():
    e = np.zeros((30, 30), dtype=bool)
    e[15, 2:28] = True  # a horizontal line
    p = ContinuityParams(max_steps=8)
    assert continuity(e, angle_deg=0, params=p) > 6
    assert continuity(e, angle_deg=90, params=p) == 0
    d = np.eye(30, dtype=bool)[::-1]  # rising diagonal: 45° in image coordinates
    f = continuity_features(d, params=p)
    assert f[1] > 6 and f[3] == 0
    assert continuity(np.zeros((5, 5), bool), angle_deg=45, params=p) == 0.0
    with pytest.raises(ValueError, match="angle"):
        continuity(e, angle_deg=30, params=p)


def test_shape_features_separate_a_disc_from_lines():
    import cv2
    disc = np.zeros((60, 60), np.uint8)
    cv2.circle(disc, (30, 30), 25, 1, -1)
    star = np.zeros((60, 60), np.uint8)
    for a in range(0, 180, 30):
        t = np.radians(a)
        cv2.line(star, (int(30 - 28 * np.cos(t)), int(30 - 28 * np.sin(t))),
                 (int(30 + 28 * np.cos(t)), int(30 + 28 * np.sin(t))), 1, 1)
    sd, ss = shape_features(disc), shape_features(star)
    assert sd[0] > 0.95 and ss[0] < 0.5  # solidity
    assert sd[2] > ss[2]  # thickness
    gd, gs = granulometry(disc, radii_fraction=(0.05, 0.1)), granulometry(star, radii_fraction=(0.05, 0.1))
    assert gd.min() > 0.9 and gs.max() < 0.2


def test_vegetation_mask_and_blobs_ignore_soil_and_straw():
    img = np.empty((50, 80, 3), np.uint8)
    img[:] = (120, 92, 68)
    img[5:15, 5:60] = (186, 168, 130)  # straw: ExG 20
    img[30:40, 30:40] = (50, 140, 35)
    mask = vegetation_mask(img, params=RegionParams())
    blobs, _ = vegetation_blobs(mask, params=RegionParams())
    assert len(blobs) == 1 and (blobs[0].x_px, blobs[0].y_px, blobs[0].area_px) == (30, 30, 100)
    assert off_row(blobs, None, params=RegionParams()) == blobs
    soil = np.full((30, 30, 3), (120, 92, 68), np.uint8)
    assert vegetation_mask(soil, params=RegionParams()).sum() == 0


def test_lda_fits_and_round_trips(tmp_path):
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.normal(0, 1, (60, 3)), rng.normal(0, 1, (40, 3)) + [2.5, 0, 0]])
    y = np.array([0] * 60 + [1] * 40)
    clf = fit_lda(x, y, feature_names=("a", "b", "c"), params=LdaParams())
    assert balanced_accuracy(y, clf.predict(x)) > 0.85
    save_model(WeedModel("patch", clf, {"n": 100}), tmp_path / "c.json")
    back = load_model(tmp_path / "c.json")
    assert back.meta == {"n": 100} and np.allclose(back.classifier.decision(x), clf.decision(x))
    ba, pred = cross_validate(x, y, feature_names=("a", "b", "c"), k=5, rng=np.random.default_rng(0),
                              params=LdaParams())
    assert ba > 0.85 and pred.shape == y.shape
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(WeedModelError, match="not an agritwin weed model"):
        load_model(tmp_path / "bad.json")
    with pytest.raises(ValueError, match="both classes"):
        fit_lda(x[:60], y[:60], feature_names=("a", "b", "c"), params=LdaParams())


def test_stratified_folds_cover_everything_once_and_keep_class_shares():
    y = np.array([0] * 32 + [1] * 16)
    folds = stratified_folds(y, k=4, rng=np.random.default_rng(0))
    allidx = np.sort(np.concatenate(folds))
    assert np.array_equal(allidx, np.arange(len(y)))
    for f in folds:
        assert len(f) == 12 and y[f].sum() == 4


def test_balanced_accuracy_weighs_classes_equally():
    y = np.array([0] * 9 + [1])
    assert balanced_accuracy(y, np.zeros(10, int)) == 0.5
    assert balanced_accuracy(y, y) == 1.0
