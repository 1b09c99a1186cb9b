"""Weed model files: round trip, and every kind of broken file is one WeedModelError naming the file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agritwin.perception.weeds.classifier import LinearClassifier, LogisticParams, fit_logistic
from agritwin.perception.weeds.model import WeedModel, WeedModelError, load_model, resolve, save_model


def _model(kind="patch", names=("a", "b")):
    clf = LinearClassifier(tuple(names), np.zeros(len(names)), np.ones(len(names)), np.arange(len(names)) + 1.0, 0.5)
    return WeedModel(kind, clf, {"source": "real", "held_out": {"balanced_accuracy": 0.9}})


def test_round_trip_keeps_weights_and_provenance(tmp_path):
    path = tmp_path / "m.json"
    save_model(_model(), path)
    back = load_model(path)
    assert back.kind == "patch" and back.meta["source"] == "real"
    assert np.array_equal(back.classifier.weights, [1.0, 2.0]) and back.classifier.bias == 0.5


@pytest.mark.parametrize("edit, words", [
    (lambda d: "not json at all", "not JSON"),
    (lambda d: {**d, "format": "something-else"}, "not an agritwin weed model"),
    (lambda d: {**d, "version": 1}, "version 1"),
    (lambda d: {**d, "kind": "tree"}, "kind"),
    (lambda d: {**d, "weights": [1.0]}, "'weights' must hold 2"),
    (lambda d: {**d, "mean": [1.0, "x"]}, "'mean'"),
    (lambda d: {**d, "scale": [1.0, 0.0]}, "'scale' must be positive"),
    (lambda d: {**d, "bias": None}, "'bias'"),
    (lambda d: {**d, "feature_names": []}, "feature_names"),
    (lambda d: [1, 2], "not an agritwin weed model"),
])
def test_broken_files_are_one_clear_error(tmp_path, edit, words):
    good = tmp_path / "good.json"
    save_model(_model(), good)
    data = edit(json.loads(good.read_text()))
    bad = tmp_path / "bad.json"
    bad.write_text(data if isinstance(data, str) else json.dumps(data))
    with pytest.raises(WeedModelError, match=words) as info:
        load_model(bad)
    assert str(bad) in str(info.value) and "\n" not in str(info.value)


def test_nan_weights_are_refused(tmp_path):
    path = tmp_path / "nan.json"
    save_model(_model(), path)
    path.write_text(path.read_text().replace("2.0", "NaN"))
    with pytest.raises(WeedModelError, match="finite"):
        load_model(path)


def test_missing_file_is_a_weed_model_error(tmp_path):
    with pytest.raises(WeedModelError, match="cannot read"):
        load_model(tmp_path / "nope.json")


def test_resolve_checks_kind_and_features(tmp_path):
    path = tmp_path / "m.json"
    save_model(_model("frame"), path)
    with pytest.raises(WeedModelError, match="'frame' weed model"):
        resolve(path, kind="patch", default=lambda: None, feature_names=("a", "b"))
    assert resolve(str(path), kind="frame", default=lambda: None, feature_names=("a", "b")).bias == 0.5
    with pytest.raises(WeedModelError, match="other features"):
        resolve(path, kind="frame", default=lambda: None, feature_names=("a", "c"))
    with pytest.raises(WeedModelError, match="must be a path"):
        resolve(3, kind="frame", default=lambda: None, feature_names=("a", "b"))


def test_logistic_regression_finds_the_separating_direction():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(400, 3))
    y = (x[:, 1] - 0.5 * x[:, 2] > 0.2).astype(int)
    clf = fit_logistic(x, y, feature_names=("a", "b", "c"), params=LogisticParams(l2_penalty=0.1))
    assert np.mean(clf.predict(x) == y) > 0.97
    assert abs(clf.weights[1]) > 5 * abs(clf.weights[0])
    with pytest.raises(ValueError, match="both classes"):
        fit_logistic(x, np.zeros(400, int), feature_names=("a", "b", "c"), params=LogisticParams())
