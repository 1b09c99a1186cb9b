"""VisionCorrection holds the last correction on a frame whose confidence is below ControlParams.min_confidence
(a wrong row reported with low confidence, as the calibrated confidence does, is not followed)."""

import numpy as np
import pytest

from agritwin.robot.control import ControlParams
from agritwin.robot.vision_correction import VisionCorrection
from agritwin.types import RowGuidance

EXPECTED = RowGuidance(lateral_offset_m=0.0, heading_error_rad=0.0, confidence=1.0)
WINDOW_X = np.array([0.5, 2.5])


def _frame(offset_m, confidence):
    return RowGuidance(lateral_offset_m=offset_m, heading_error_rad=0.0, confidence=confidence)


def test_low_confidence_holds_the_last_correction():
    p = ControlParams()
    v = VisionCorrection(p, WINDOW_X, start_s_m=0.0)
    v.update(_frame(0.05, 0.9), 1.0, EXPECTED, row_length_m=20.0)
    assert v.valid and v.bias_m == 0.05
    # A neighbour-ish row within the gate but below the confidence threshold: ignored, counted as lost.
    v.update(_frame(0.2, p.min_confidence - 0.01), 1.5, EXPECTED, row_length_m=20.0)
    assert v.bias_m == 0.05 and v.lost_frames == 1 and v.last_good_s == 1.0
    v.update(_frame(0.07, p.min_confidence), 2.0, EXPECTED, row_length_m=20.0)
    assert v.bias_m == pytest.approx(0.05 + p.vision_smoothing * 0.02) and v.lost_frames == 0


def test_nothing_is_acquired_from_unconfident_frames():
    v = VisionCorrection(ControlParams(), WINDOW_X, start_s_m=0.0)
    for s in (1.0, 1.5, 2.0):
        v.update(_frame(0.1, 0.3), s, EXPECTED, row_length_m=20.0)
    assert not v.valid and v.lost_frames == 3 and v.prior(EXPECTED).lateral_offset_m == 0.0
