"""The whole-frame features: one pass over the frame gives every blob's values, as the per-blob definitions."""

from __future__ import annotations

import cv2
import numpy as np

from agritwin.perception.weeds.continuity import ContinuityParams, continuity_features
from agritwin.perception.weeds.frame_features import FrameFeatureParams, frame_feature_names, frame_features
from agritwin.perception.weeds.regions import RegionParams, vegetation_mask
from tests.perception.weeds.synth_plants import SOIL_RGB, plant_image


def _frame():
    rng = np.random.default_rng(7)
    frame = np.empty((120, 200, 3), np.uint8)
    frame[:] = SOIL_RGB
    frame[10:50, 10:50] = plant_image("broad", size_px=40, rng=rng)
    frame[60:110, 120:170] = plant_image("narrow", size_px=50, rng=rng)
    return frame


def test_one_row_per_label_and_named_columns():
    frame = _frame()
    mask = vegetation_mask(frame, params=RegionParams())
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    p = FrameFeatureParams()
    f = frame_features(frame, mask, labels, stats, params=p)
    assert f.shape == (n, len(frame_feature_names(p))) and np.isfinite(f).all()


def test_blob_shape_features_match_their_definitions():
    mask = np.zeros((60, 100), np.uint8)
    cv2.circle(mask, (25, 30), 15, 1, -1)
    cv2.line(mask, (60, 10), (95, 10), 1, 1)  # a thin horizontal line
    rgb = np.where(mask[..., None] > 0, np.array([50, 140, 35]), np.array(SOIL_RGB)).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    p = FrameFeatureParams()
    names = frame_feature_names(p)
    f = frame_features(rgb, mask, labels, stats, params=p)
    disc, line = (1, 2) if stats[1, cv2.CC_STAT_WIDTH] < 35 else (2, 1)
    col = {k: names.index(k) for k in names}
    assert f[disc, col["solidity"]] > 0.95 and f[disc, col["fill"]] > 0.7 and f[line, col["elongation"]] < 0.05
    assert f[disc, col["open_3px"]] > 0.9 and f[line, col["open_1px"]] == 0.0
    assert f[disc, col["log_area"]] == np.log(stats[disc, cv2.CC_STAT_AREA])


def test_frame_continuity_equals_the_per_region_definition():
    """CE of the line alone (per-region function) equals its column in the whole-frame matrix."""
    from agritwin.perception.weeds.filters import FilterParams, edge_image

    frame = _frame()
    mask = vegetation_mask(frame, params=RegionParams())
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    p = FrameFeatureParams(scales=("b",))
    f = frame_features(frame, mask, labels, stats, params=p)
    big = int(np.argmax(stats[1:, cv2.CC_STAT_AREA])) + 1
    grey = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY).astype(np.float32) * mask
    near = cv2.dilate(labels.astype(np.uint16), np.ones((3, 3), np.uint8)) == big
    edges = edge_image(grey, scale="b", params=FilterParams(edge_threshold_grey=p.edge_threshold_grey)) & near
    # The per-region CE pads with zeros; the frame version sees other blobs' edges only beyond this blob.
    expect = continuity_features(edges, params=ContinuityParams(max_steps=p.max_steps))
    assert np.allclose(f[big, :4], expect, atol=0.05)
