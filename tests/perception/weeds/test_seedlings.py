"""Cross-validated balanced accuracy on the real seedling photos (skipped when the data set is absent)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
# Nested 5-fold CV on 20 photos per species (240) reaches 0.900 (CV seed 0) and 0.928 (seed 1); on all 480
# photos 0.930 / 0.938 / 0.938 (seeds 0, 1, 2; docs/weeds.md).
FLOOR = 0.85


def _eval_module():
    spec = importlib.util.spec_from_file_location("seedlings_eval", REPO / "benchmarks" / "seedlings_eval.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_seedlings_cross_validated_balanced_accuracy():
    root = Path(os.environ.get("AGRITWIN_DATASETS", REPO.parent / "shared" / "datasets")) / "seedlings-train"
    if not root.is_dir():
        pytest.skip(f"no seedlings data set at {root}")
    result = _eval_module().evaluate(root, folds=5, seeds=(0,), per_species_n=20)
    assert result["photos"] >= 200
    assert result["balanced_accuracy_mean"] >= FLOOR
