"""Training data and the shipped classifier of the on-board (whole-frame) path: blobs of rendered frames.

The frames are rendered as `dataset.py` renders them (same fields, poses and sun); every vegetation blob the
detector would classify is labelled by the truth: its centroid lies in exactly one weed's projected box and in
no crop plant's box. Imports agritwin.sim (PyBullet) lazily, like dataset.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from agritwin.perception.weeds.classifier import LdaParams, LinearClassifier, balanced_accuracy, fit_lda
from agritwin.perception.weeds.dataset import DatasetParams, _boxes
from agritwin.perception.weeds.frame_features import FrameFeatureParams, frame_feature_names, frame_features
from agritwin.perception.weeds.regions import RegionParams, vegetation_mask

# Plants this far ahead / to the side (m) can show in the frame; farther ones are not projected.
VIEW_AHEAD_M = 6.0
VIEW_SIDE_M = 4.0
# A centroid this close outside a projected box still belongs to it (box edges are rounded to pixels).
BOX_MARGIN_PX = 1.0


@dataclass(frozen=True)
class FrameTrainParams:
    train_seeds: tuple[int, ...] = tuple(range(0, 40))
    test_seeds: tuple[int, ...] = tuple(range(1000, 1020))
    dataset: DatasetParams = field(default_factory=DatasetParams)
    lda: LdaParams = field(default_factory=LdaParams)


def label_blobs(img: np.ndarray, plants, pose, model, *, regions: RegionParams,
                features: FrameFeatureParams) -> tuple[np.ndarray, np.ndarray]:
    """Features and labels (0 broad, 1 narrow) of the blobs of one frame that match exactly one weed."""
    from agritwin.sim.field import KIND_BROAD, KIND_CROP, KIND_NARROW

    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    d = plants.xy - np.array([x, y])
    xy_r = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
    idx = np.flatnonzero((xy_r[:, 0] > 0) & (xy_r[:, 0] < VIEW_AHEAD_M) & (np.abs(xy_r[:, 1]) < VIEW_SIDE_M))
    mask = vegetation_mask(img, params=regions)
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if len(idx) == 0 or n < 2:
        return np.zeros((0, len(frame_feature_names(features)))), np.zeros(0, int)
    boxes, front = _boxes(xy_r[idx], plants.radius_m[idx], plants.height_m[idx], model)
    kind = plants.kind[idx]
    feats = frame_features(img, mask, labels, stats, params=features)
    m = BOX_MARGIN_PX
    rows, out = [], []
    for lab in range(1, n):
        if stats[lab, cv2.CC_STAT_AREA] < features.min_area_px:
            continue
        cx, cy = centroids[lab]
        inside = front & (boxes[:, 0] - m <= cx) & (cx <= boxes[:, 2] + m) & (boxes[:, 1] - m <= cy) & (cy <= boxes[:, 3] + m)
        hit = np.flatnonzero(inside)
        if len(hit) != 1 or kind[hit[0]] == KIND_CROP or kind[hit[0]] not in (KIND_BROAD, KIND_NARROW):
            continue
        rows.append(feats[lab])
        out.append(0 if kind[hit[0]] == KIND_BROAD else 1)
    return np.array(rows).reshape(len(rows), feats.shape[1]), np.array(out, dtype=int)


def rendered_blob_features(seeds, *, params: DatasetParams, regions: RegionParams,
                           features: FrameFeatureParams) -> tuple[np.ndarray, np.ndarray]:
    from agritwin.perception.weeds.dataset import rendered_frames

    xs, ys = [], []
    for img, plants, pose, model in rendered_frames(seeds, params=params):
        f, lab = label_blobs(img, plants, pose, model, regions=regions, features=features)
        xs.append(f)
        ys.append(lab)
    return np.concatenate(xs), np.concatenate(ys)


def train_frame_classifier(train: FrameTrainParams, *, regions: RegionParams,
                           features: FrameFeatureParams) -> tuple[LinearClassifier, dict]:
    """The whole-frame classifier on the training seeds' blobs, and its balanced accuracy on the test seeds'."""
    names = frame_feature_names(features)
    x_tr, y_tr = rendered_blob_features(train.train_seeds, params=train.dataset, regions=regions, features=features)
    x_te, y_te = rendered_blob_features(train.test_seeds, params=train.dataset, regions=regions, features=features)
    clf = fit_lda(x_tr, y_tr, feature_names=names, params=train.lda)
    return clf, {
        "train_blobs": int(len(y_tr)), "train_narrow": int(y_tr.sum()),
        "test_blobs": int(len(y_te)), "test_narrow": int(y_te.sum()),
        "train_balanced_accuracy": balanced_accuracy(y_tr, clf.predict(x_tr)),
        "test_balanced_accuracy": balanced_accuracy(y_te, clf.predict(x_te)),
        "train_seeds": [min(train.train_seeds), max(train.train_seeds)],
        "test_seeds": [min(train.test_seeds), max(train.test_seeds)],
    }
