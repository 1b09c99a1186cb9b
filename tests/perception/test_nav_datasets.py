"""The field setting's confidence on the shared CRDLD photos (skipped without the data sets).

The issue's rule (of the detections with confidence ≥ 0.5, ≥ 95 % own-row hits) is not reached: no confidence
built from these features ranks well enough (held out: docs/navigation.md). What is guarded here is what holds:
the confidence is a calibrated probability of an own-row hit (its mean matches the hit rate) and it ranks hits
above misses (AUC), and the confident detections are right more often than the rest. The weights come from
benchmarks/nav_cv.py --fit-confidence on these photos, so this guards the stored constants and the detector.
"""

import importlib.util
import os
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
DATASETS = Path(os.environ.get("AGRITWIN_DATASETS", REPO.parent / "shared" / "datasets"))
CRDLD = DATASETS / "crdld-shared"
TOOLS = DATASETS.parent / "tools"
CALIBRATION_TOLERANCE = 0.05
AUC_FLOOR = 0.65  # measured 0.683 (this photo set, FIELD_PARAMS of round 2; 0.70 in round 1)

pytestmark = pytest.mark.skipif(not (CRDLD / "label").is_dir() or not (TOOLS / "crdld.py").is_file(),
                                reason=f"no CRDLD photos at {CRDLD}")


def _module(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_confidence_is_calibrated_on_crdld_shared():
    import cv2

    from agritwin.perception.rows import FIELD_PARAMS, detect_rows

    nav = _module("nav_cv", REPO / "benchmarks" / "nav_cv.py")
    truth = _module("crdld_tool", TOOLS / "crdld.py").truth
    conf, hits = [], []
    for path in sorted((CRDLD / "label").glob("*.jpg")):
        gt = truth(cv2.imread(str(path), cv2.IMREAD_GRAYSCALE))
        if gt is None:
            continue
        rgb = cv2.cvtColor(cv2.imread(str(CRDLD / "image" / path.name)), cv2.COLOR_BGR2RGB)
        det = detect_rows(rgb, FIELD_PARAMS)
        conf.append(det.confidence)
        hits.append(det.center is not None and nav._crdld_hit(det.center, gt))
    conf, hits = np.array(conf), np.array(hits)
    assert abs(conf.mean() - hits.mean()) <= CALIBRATION_TOLERANCE
    pos, neg = conf[hits], conf[~hits]
    auc = np.mean((pos[:, None] > neg[None, :]) + 0.5 * (pos[:, None] == neg[None, :]))
    assert auc >= AUC_FLOOR
    confident = conf >= 0.5
    assert hits[confident].mean() > hits[~confident].mean()
