"""The field setting on the shared CRDLD photos: its confidence can be trusted (skipped without the data sets).

Of the photos whose confidence is ≥ 0.5, at least 95 % must have the robot's own row right (the crdld scorer's
hit: within 2° and a tenth of the row spacing). The weights come from benchmarks/nav_cv.py's procedure fitted on
these photos, so this guards the stored constants and the detector against regressions; the held-out figure that
judges the method is the benchmark's (docs/navigation.md).
"""

import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
DATASETS = Path(os.environ.get("AGRITWIN_DATASETS", REPO.parent / "shared" / "datasets"))
CRDLD = DATASETS / "crdld-shared"
TOOLS = DATASETS.parent / "tools"
RULE_PRECISION = 0.95
MIN_CONFIDENT = 10  # a rule that holds on no photo guards nothing

pytestmark = pytest.mark.skipif(not (CRDLD / "label").is_dir() or not (TOOLS / "crdld.py").is_file(),
                                reason=f"no CRDLD photos at {CRDLD}")


def _module(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_confidence_rule_on_crdld_shared():
    import cv2

    from agritwin.perception.rows import FIELD_PARAMS, detect_rows

    nav = _module("nav_cv", REPO / "benchmarks" / "nav_cv.py")
    truth = _module("crdld_tool", TOOLS / "crdld.py").truth
    confident_hits = []
    for path in sorted((CRDLD / "label").glob("*.jpg")):
        gt = truth(cv2.imread(str(path), cv2.IMREAD_GRAYSCALE))
        if gt is None:
            continue
        rgb = cv2.cvtColor(cv2.imread(str(CRDLD / "image" / path.name)), cv2.COLOR_BGR2RGB)
        det = detect_rows(rgb, FIELD_PARAMS)
        if det.confidence >= 0.5:
            confident_hits.append(nav._crdld_hit(det.center, gt))
    assert len(confident_hits) >= MIN_CONFIDENT
    assert np.mean(confident_hits) >= RULE_PRECISION
