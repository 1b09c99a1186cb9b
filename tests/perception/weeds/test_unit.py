"""classify_patch and detect_weeds: synthetic plants, edge cases and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from agritwin.perception.weeds import WeedDetection, classify_patch, detect_weeds
from tests.perception.weeds.synth_plants import SOIL_RGB, plant_image


def test_procedural_seedlings_are_told_apart():
    """A rendered-only patch model (the `--source rendered` pipeline on procedural seedlings of seeds 0–7) on
    seedlings of a seed it was not trained on. (The shipped model is trained on the photos plus an earlier version
    of the seedlings; it is scored on the photos, benchmarks/seedlings_eval.py.)"""
    from agritwin.perception.weeds.features import feature_names
    from agritwin.perception.weeds.photo_training import PhotoTrainParams, fit, rendered_set
    from agritwin.perception.weeds.unit import WeedParams
    from agritwin.sim.weed_models import weed_patch

    weed = WeedParams()
    names = feature_names(weed.features)
    model = fit(rendered_set(range(8), params=weed), l2=1.0, names=names, params=PhotoTrainParams())
    rng = np.random.default_rng(7000)
    got = {k: [classify_patch(weed_patch(k, rng=rng), model) for _ in range(10)] for k in ("broad", "narrow")}
    assert got["broad"].count("broad") >= 8 and got["narrow"].count("narrow") >= 8


def test_degenerate_images_give_no_class_and_no_detections():
    for img in (np.zeros((0, 0, 3), np.uint8), np.zeros((1, 1, 3), np.uint8), np.full((40, 50, 3), SOIL_RGB, np.uint8),
                np.zeros((300, 400, 3), np.uint8), np.full((1, 400, 3), (50, 140, 35), np.uint8)[:, :1]):
        assert classify_patch(img) is None
        assert detect_weeds(img) == []


def test_bad_input_raises_a_clear_value_error():
    with pytest.raises(ValueError, match="uint8"):
        classify_patch(np.zeros((10, 10, 3), np.float32))
    with pytest.raises(ValueError, match="H×W×3"):
        detect_weeds(np.zeros((10, 10), np.uint8))
    with pytest.raises(ValueError, match="numpy array"):
        detect_weeds([[1, 2, 3]])


def test_detect_weeds_boxes_and_classes_in_a_frame():
    rng = np.random.default_rng(4)
    frame = np.empty((300, 400, 3), np.uint8)
    frame[:] = SOIL_RGB
    frame[40:120, 40:120] = plant_image("broad", rng=rng)
    frame[150:230, 250:330] = plant_image("narrow", rng=rng)
    found = detect_weeds(frame)
    assert all(isinstance(d, WeedDetection) and 0.5 <= d.score <= 1 for d in found)
    big = sorted(found, key=lambda d: -d.area_px)[:2]
    by_x = sorted(big, key=lambda d: d.x_px)
    assert by_x[0].kind == "broad" and 40 <= by_x[0].x_px < 120
    # The tuft's blades may split into several blobs; the largest must still be narrow.
    assert by_x[1].kind == "narrow" and 250 <= by_x[1].x_px < 330
