"""The field setting's confidence on the shared CRDLD photos (skipped without the data sets).

The issue's rule: of the detections with confidence ≥ 0.5, at least 95 % are own-row hits. The stored weights
(`benchmarks/nav_confidence_cv.py --truth start0.9 --ship precision --write-weights`) put 0.5 where, on photos
not used for the fit, 95 % were hits; held out that gave 95.4 % on 35 % of the photos (docs/navigation.md,
"Confidence, round 5"). Hits are judged against the label's centre row picked at 90 % of the height
(`nav_cv.START_FRAC`): the shared scorer picks the centre run at the lowest labelled image row, where a
neighbour's label line often reaches a few pixels lower than the centre row's; against that truth even a
confidence of 1 on exactly the right rows has 75.4 % hits, so that rule cannot be guarded. What is guarded: the
rule, on a real share of the photos (not met by giving 0.5 to almost nothing), confident detections right more
often than the rest, and the ranking (AUC). In sample (the weights were fitted on these photos); every second
photo (sorted by number) keeps it short: each frame costs the detection and its stability re-detections.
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
PRECISION_RULE = 0.95
COVERAGE_FLOOR = 0.30  # measured 0.40 here (96.0 % hits, AUC 0.862); 0.35 held out
AUC_FLOOR = 0.80
PHOTO_STEP = 2

pytestmark = pytest.mark.skipif(not (CRDLD / "label").is_dir() or not (TOOLS / "crdld.py").is_file(),
                                reason=f"no CRDLD photos at {CRDLD}")


def _module(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_confident_rows_are_hits_on_crdld_shared():
    import cv2

    from agritwin.perception.rows import FIELD_PARAMS, detect_rows

    nav = _module("nav_cv", REPO / "benchmarks" / "nav_cv.py")
    truth = _module("crdld_tool", TOOLS / "crdld.py").truth
    conf, hits = [], []
    for path in sorted((CRDLD / "label").glob("*.jpg"), key=lambda f: int(f.stem))[::PHOTO_STEP]:
        label = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if truth(label) is None:
            continue  # the scorer skips it
        label[int(nav.START_FRAC * label.shape[0]) + 1:] = 0
        gt = truth(label)
        rgb = cv2.cvtColor(cv2.imread(str(CRDLD / "image" / path.name)), cv2.COLOR_BGR2RGB)
        det = detect_rows(rgb, FIELD_PARAMS)
        conf.append(det.confidence)
        hits.append(gt is not None and det.center is not None and nav._crdld_hit(det.center, gt))
    conf, hits = np.array(conf), np.array(hits)
    confident = conf >= 0.5
    print(f"{len(conf)} photos: {hits[confident].mean():.3f} hits at ≥ 0.5 on {confident.mean():.2f}")
    assert confident.mean() >= COVERAGE_FLOOR
    assert hits[confident].mean() >= PRECISION_RULE
    assert hits[confident].mean() > hits[~confident].mean()
    pos, neg = conf[hits], conf[~hits]
    auc = np.mean((pos[:, None] > neg[None, :]) + 0.5 * (pos[:, None] == neg[None, :]))
    print(f"AUC {auc:.3f}")
    assert auc >= AUC_FLOOR
