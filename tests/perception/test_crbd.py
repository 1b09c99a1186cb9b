"""Regression floor of the mean CRDA on the CRBD training photos (skipped when the data set is absent)."""

import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
DATASETS = Path(os.environ.get("AGRITWIN_DATASETS", REPO.parent / "shared" / "datasets"))
CRBD = DATASETS / "crbd-train"
CRDA_FLOOR = 0.75  # measured 0.754 (benchmarks/crbd_eval.py); fails on a real regression
# Photos the grid once got wrong (spacing at a false multiple from the seeds; measured 0.605 and 0.596, were
# 0.081 and 0.263): the column-profile start must keep them right.
REPAIRED = {"crop_row_134.JPG": 0.5, "crop_row_214.JPG": 0.5}

pytestmark = pytest.mark.skipif(not (CRBD / "split.txt").is_file(), reason=f"no CRBD at {CRBD}")


def _eval_module():
    spec = importlib.util.spec_from_file_location("crbd_eval", REPO / "benchmarks" / "crbd_eval.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def result():
    return _eval_module().evaluate(DATASETS)


def test_mean_crda_above_floor(result):
    assert len(result["images"]) == 56
    assert result["means"]["overall"] >= CRDA_FLOOR


def test_repaired_photos_stay_repaired(result):
    for name, floor in REPAIRED.items():
        assert result["images"][name] >= floor, name


def test_crda_matches_the_shared_tool():
    tool_path = DATASETS.parent / "tools" / "crda.py"
    if not tool_path.is_file():
        pytest.skip("shared tools/crda.py not present")
    spec = importlib.util.spec_from_file_location("crda_tool", tool_path)
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    gt = tool.load_crp(next((CRBD / "gt").glob("*.crp")))
    rng = np.random.default_rng(0)
    v = np.arange(240)[:, None]
    det = 160 + gt[-1, 0] + np.array([-1, 0, 1])[None, :] * gt[-1, 1] + rng.normal(0, 2, (240, 3)) + 0 * v
    assert _eval_module().crda(det, gt, width_px=320, height_px=240) == pytest.approx(tool.crda(det, gt))
