"""Stability of a detection under perturbed inputs, the stored field weights, and method "auto" by confidence."""

import json
from dataclasses import replace

import numpy as np
import pytest

from agritwin.perception.confidence import (FEATURE_NAMES, ConfidenceParams, confidence_dict, load_confidence)
from agritwin.perception.row_fallback import PERTURBATIONS, StabilityParams, agrees, stability
from agritwin.perception.rows import FIELD_PARAMS, RowParams, detect_rows

from .synth import SynthRows, render

PENCIL = RowParams(method="pencil")
ROWS = SynthRows(horizon_px=-150.0)
Y = np.linspace(ROWS.height_px - 1, 0.4 * (ROWS.height_px - 1), 12)


def _frame(seed=0):
    return render(ROWS, rng=np.random.default_rng(seed))


def test_every_perturbation_finds_the_centre_row_of_a_clean_field():
    rgb = _frame()
    det = detect_rows(rgb, PENCIL)
    assert det.center is not None
    assert stability(rgb, det, PENCIL, detect_rows, names=tuple(PERTURBATIONS)) == 1.0


def test_a_row_one_spacing_off_does_not_agree():
    rgb = _frame(1)
    det = detect_rows(rgb, PENCIL)
    shifted = detect_rows(render(replace(ROWS, shift_px=ROWS.spacing_px / 2), rng=np.random.default_rng(1)), PENCIL)
    assert agrees(det, det, y=Y)
    # Half a spacing off at the bottom: no row of the shifted field lies on det's centre row.
    assert not agrees(det, shifted, y=Y)


def test_mirrored_frame_maps_back():
    rgb = _frame(2)
    det = detect_rows(rgb, PENCIL)
    rgb2, p2, xmap, ymap = PERTURBATIONS["flip"](rgb, PENCIL, StabilityParams())
    assert xmap is not None and ymap is None
    assert agrees(det, detect_rows(rgb2, p2), y=Y, xmap=xmap, ymap=ymap)


def test_unknown_perturbation_is_one_clear_error():
    rgb = _frame()
    det = detect_rows(rgb, PENCIL)
    with pytest.raises(ValueError, match="unknown stability perturbation"):
        stability(rgb, det, PENCIL, detect_rows, names=("rotate",))


def test_weights_round_trip_and_bad_file(tmp_path):
    grid = ConfidenceParams(bias=0.5, weights=tuple(float(i) for i in range(len(FEATURE_NAMES))))
    p = ConfidenceParams(bias=-1.0, weights=(0.25,) * len(FEATURE_NAMES), perturbations=("nexg", "paper"), grid=grid)
    path = tmp_path / "w.json"
    path.write_text(json.dumps(confidence_dict(p)))
    assert load_confidence(path) == p
    path.write_text(json.dumps({"bias": 0.0, "weights": [1.0, 2.0]}))
    with pytest.raises(ValueError, match=f"needs {len(FEATURE_NAMES)} weights"):
        load_confidence(path)
    with pytest.raises(ValueError, match="confidence weights"):
        load_confidence(tmp_path / "missing.json")


def test_field_weights_load():
    assert isinstance(FIELD_PARAMS.confidence, ConfidenceParams)
    assert set(FIELD_PARAMS.confidence.perturbations) <= set(PERTURBATIONS)


def _auto(grid_bias):
    # All weights 0 but the bias: each detector's confidence is then fixed, so the choice is known.
    zero = (0.0,) * len(FEATURE_NAMES)
    pencil_model = ConfidenceParams(bias=0.0, weights=zero[:-1] + (1e-9,),
                                    grid=ConfidenceParams(bias=grid_bias, weights=zero[:-1] + (1e-9,)))
    return replace(PENCIL, method="auto", confidence=pencil_model)


def test_auto_keeps_the_more_confident_detector():
    rgb = _frame(3)
    pencil, grid = detect_rows(rgb, PENCIL), detect_rows(rgb, RowParams(method="grid"))
    to_pencil, to_grid = detect_rows(rgb, _auto(-2.0)), detect_rows(rgb, _auto(2.0))
    assert to_pencil.confidence == pytest.approx(0.5) and to_grid.confidence == pytest.approx(1 / (1 + np.exp(-2)))
    assert len(to_pencil.rows) == len(pencil.rows) and to_pencil.center.x_at(Y[0]) == pencil.center.x_at(Y[0])
    assert len(to_grid.rows) == len(grid.rows) and to_grid.center.x_at(Y[0]) == grid.center.x_at(Y[0])


def test_consensus_outvotes_a_lone_wrong_row():
    from agritwin.perception.row_fallback import consensus

    rgb = _frame(4)
    wrong = detect_rows(render(replace(ROWS, shift_px=ROWS.spacing_px / 2), rng=np.random.default_rng(4)), PENCIL)
    right = detect_rows(rgb, PENCIL)
    # Every re-detection finds the true rows; the first detection alone was half a spacing off.
    chosen = consensus(rgb, wrong, PENCIL, lambda rgb2, p2: right, names=("nexg", "exgr", "band0.15"))
    assert chosen is right
    # When the re-detections agree with the detection, it is kept as it is.
    assert consensus(rgb, right, PENCIL, detect_rows, names=("nexg", "exgr")) is right
    assert consensus(rgb, wrong, PENCIL, detect_rows, names=()) is wrong


def test_consensus_takes_only_settings_of_the_same_frame():
    from agritwin.perception.row_fallback import consensus

    rgb = _frame()
    det = detect_rows(rgb, PENCIL)
    with pytest.raises(ValueError, match="changes the frame"):
        consensus(rgb, det, PENCIL, detect_rows, names=("flip",))
    with pytest.raises(ValueError, match="unknown consensus perturbation"):
        consensus(rgb, det, PENCIL, detect_rows, names=("rotate",))


def test_consensus_setting_runs_through_detect_rows():
    rgb = _frame(6)
    det = detect_rows(rgb, replace(FIELD_PARAMS, consensus=("nexg", "exgr", "band0.15", "paper")))
    assert det.center is not None and 0.0 <= det.confidence <= 1.0
