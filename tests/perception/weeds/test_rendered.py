"""The shipped models on rendered weeds from held-out seeds (never used in training: 0..39, 1000..1019)."""

from __future__ import annotations

import pytest

HELD_OUT_SEEDS = (5000, 5001, 5002)
FLOOR = 0.95
# The shipped patch model scores 0.767 on these 30 procedural patches and 0.865 on the 200 of seeds 1000–1019.
PATCH_FLOOR = 0.7


def test_shipped_patch_model_on_held_out_procedural_weeds():
    """classify_patch's model (trained on photos and procedural seedlings of seeds 0–39) on seeds it never saw."""
    from agritwin.perception.weeds.classifier import balanced_accuracy
    from agritwin.perception.weeds.photo_training import rendered_set
    from agritwin.perception.weeds.unit import WeedParams, default_classifier

    data = rendered_set(HELD_OUT_SEEDS, params=WeedParams())
    assert len(data.y) == 30 and data.y.sum() == 15
    assert balanced_accuracy(data.y, default_classifier().predict(data.x)) >= PATCH_FLOOR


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
