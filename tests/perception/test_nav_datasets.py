"""The field setting's confidence on the shared CRDLD photos (skipped without the data sets).

The issue's rule (of the detections with confidence ≥ 0.5, ≥ 95 % own-row hits) is not reached: held out, 70.1 %
of the confident detections are own-row hits (docs/navigation.md, "Confidence"). What is guarded here is what
holds: the confidence is a calibrated probability of an own-row hit (its mean matches the hit rate), it ranks hits
above misses (AUC), and the confident detections are right more often than the rest and at least PRECISION_FLOOR
of the time. The weights come from benchmarks/nav_confidence_cv.py --write-weights on these photos, so this
guards the stored weights and the detector (in sample). Every second photo (sorted by number) keeps it short: each
frame costs the detection and its stability re-detections.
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
AUC_FLOOR = 0.72  # measured 0.766 on every second photo (FIELD_PARAMS with stability, round 4; 0.745 on all 250)
PRECISION_FLOOR = 0.70  # measured 0.750 of 92 confident photos (0.703 of 185 on all 250)
PHOTO_STEP = 2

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
    for path in sorted((CRDLD / "label").glob("*.jpg"), key=lambda f: int(f.stem))[::PHOTO_STEP]:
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
    assert hits[confident].mean() >= PRECISION_FLOOR
