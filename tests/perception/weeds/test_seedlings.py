"""Cross-validated balanced accuracy on the real seedling photos (skipped when the data set is absent)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
# benchmarks/seedlings_eval.py reaches 0.855 (5-fold, seed 0) and 0.842 (seed 1).
FLOOR = 0.82


def _eval_module():
    spec = importlib.util.spec_from_file_location("seedlings_eval", REPO / "benchmarks" / "seedlings_eval.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_seedlings_cross_validated_balanced_accuracy():
    root = Path(os.environ.get("AGRITWIN_DATASETS", REPO.parent / "shared" / "datasets")) / "seedlings-train"
    if not root.is_dir():
        pytest.skip(f"no seedlings data set at {root}")
    result = _eval_module().evaluate(root, folds=5, seed=0)
    assert result["photos"] >= 400
    assert result["ce_shape"] >= FLOOR
