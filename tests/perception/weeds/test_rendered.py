"""The shipped classifier on rendered weeds from held-out field seeds (never used in training: 0..39, 1000..1019)."""

from __future__ import annotations

import pytest

HELD_OUT_SEEDS = (5000, 5001, 5002)
FLOOR = 0.95


def test_shipped_classifier_on_held_out_rendered_weeds():
    pytest.importorskip("pybullet")
    from agritwin.perception.weeds.classifier import balanced_accuracy
    from agritwin.perception.weeds.dataset import DatasetParams, render_patches
    from agritwin.perception.weeds.training import patch_features
    from agritwin.perception.weeds.unit import WeedParams, default_classifier

    data = render_patches(HELD_OUT_SEEDS, params=DatasetParams(frames_per_seed=8))
    assert len(data.labels) >= 20 and 0 < data.labels.sum() < len(data.labels)
    x = patch_features(data.patches, params=WeedParams())
    assert balanced_accuracy(data.labels, default_classifier().predict(x)) >= FLOOR


def test_shipped_frame_classifier_on_held_out_rendered_frames():
    """detect_weeds' own classifier on the blobs of rendered frames from the same held-out seeds."""
    pytest.importorskip("pybullet")
    from agritwin.perception.weeds.classifier import balanced_accuracy
    from agritwin.perception.weeds.dataset import DatasetParams
    from agritwin.perception.weeds.frame_training import rendered_blob_features
    from agritwin.perception.weeds.unit import WeedParams, default_frame_classifier

    p = WeedParams()
    x, y = rendered_blob_features(HELD_OUT_SEEDS, params=DatasetParams(frames_per_seed=8), regions=p.regions,
                                  features=p.frame)
    assert len(y) >= 40 and 0 < y.sum() < len(y)
    assert balanced_accuracy(y, default_frame_classifier().predict(x)) >= FLOOR
