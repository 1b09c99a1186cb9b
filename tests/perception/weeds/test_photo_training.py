"""Nested cross-validation and species-balanced weights of the patch model's training (numpy only)."""

from __future__ import annotations

import numpy as np
import pytest

from agritwin.perception.weeds.photo_training import (LabelledSet, PhotoTrainParams, group_weights, nested_cv,
                                                      train_model)


def _data(rng, n_per=30):
    """Three species: two broad (0) and one narrow (1) that is only separable on the second feature."""
    xs, ys, gs = [], [], []
    for name, label, centre in (("a", 0, (0.0, 0.0)), ("b", 0, (3.0, 0.0)), ("c", 1, (1.5, 2.5))):
        xs.append(rng.normal(centre, 0.7, (n_per, 2)))
        ys += [label] * n_per
        gs += [name] * n_per
    return LabelledSet(np.concatenate(xs), np.array(ys), np.array(gs))


def test_group_weights_give_every_species_the_same_say():
    y = np.array([0] * 10 + [0] * 30 + [1] * 20)
    g = np.array(["a"] * 10 + ["b"] * 30 + ["c"] * 20)
    w = group_weights(y, g, rendered_share=1.0)
    assert w[:10].sum() == pytest.approx(w[10:40].sum())
    assert w[y == 0].sum() == pytest.approx(w[y == 1].sum()) == pytest.approx(len(y) / 2)


def test_nested_cv_is_held_out_and_picks_from_the_grid():
    data = _data(np.random.default_rng(0))
    params = PhotoTrainParams(folds=3, inner_folds=3, l2_grid=(0.1, 100.0))
    r = nested_cv(data, names=("f0", "f1"), params=params)
    assert r["balanced_accuracy"] > 0.9 and set(r["per_species"]) == {"a", "b", "c"}
    assert len(r["l2_per_fold"]) == 3 and set(r["l2_per_fold"]) <= {0.1, 100.0}
    assert r["predictions"].shape == data.y.shape
    again = nested_cv(data, names=("f0", "f1"), params=params)
    assert np.array_equal(again["predictions"], r["predictions"])  # deterministic in the seed


def test_unknown_source_and_missing_photos_are_refused(tmp_path):
    from agritwin.perception.weeds.unit import WeedParams

    with pytest.raises(ValueError, match="source must be one of"):
        train_model("web", weed_params=WeedParams(), params=PhotoTrainParams(), photos_root=tmp_path)
    with pytest.raises(FileNotFoundError, match="no seedlings photos"):
        train_model("real", weed_params=WeedParams(), params=PhotoTrainParams(), photos_root=tmp_path / "none")
