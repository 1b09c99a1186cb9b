"""The weed unit composed: classify one plant's patch, or detect and classify the weeds of a camera frame."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from agritwin.perception.rows import RowDetection
from agritwin.perception.weeds.classifier import CLASSES, LinearClassifier
from agritwin.perception.weeds.features import FeatureParams, feature_names, region_features
from agritwin.perception.weeds.frame_features import (FrameFeatureParams, frame_feature_names, frame_features,
                                                     opening_stack)
from agritwin.perception.weeds.model import WeedModel, load_model, resolve
from agritwin.perception.greenness import excess_green
from agritwin.perception.weeds.watershed import split_watershed
from agritwin.perception.weeds.regions import (Blob, RegionParams, SplitParams, mask_from_exg, off_row,
                                               split_thin_parts, vegetation_mask)

PARAMS_FILE = Path(__file__).with_name("weed_classifier.json")
FRAME_PARAMS_FILE = Path(__file__).with_name("weed_frame_classifier.json")


@dataclass(frozen=True)
class WeedParams:
    """All parameters of the weed unit: the regions (vegetation mask, blobs, row band), the per-patch features
    (classify_patch: one plant of any size) and the whole-frame features (detect_weeds: the on-board path)."""

    regions: RegionParams = field(default_factory=RegionParams)
    features: FeatureParams = field(default_factory=FeatureParams)
    frame: FrameFeatureParams = field(default_factory=FrameFeatureParams)
    split: SplitParams = field(default_factory=SplitParams)


@dataclass(frozen=True)
class WeedDetection:
    """A weed in the image: its pixel box (x, y = top-left corner), class ("broad" or "narrow"), and score in
    (0.5, 1]: the logistic of the classifier's margin, how sure it is of that class."""

    x_px: int
    y_px: int
    width_px: int
    height_px: int
    kind: str
    score: float
    area_px: int


@functools.lru_cache(maxsize=1)
def default_model() -> WeedModel:
    """The shipped patch model (`agritwin weeds train --source both --install`)."""
    return load_model(PARAMS_FILE)


@functools.lru_cache(maxsize=1)
def default_frame_model() -> WeedModel:
    """The shipped whole-frame model of detect_weeds (trained on blobs of rendered frames)."""
    return load_model(FRAME_PARAMS_FILE)


def default_classifier() -> LinearClassifier:
    return default_model().classifier


def default_frame_classifier() -> LinearClassifier:
    return default_frame_model().classifier


def check_rgb(rgb, *, who: str) -> np.ndarray:
    if not isinstance(rgb, np.ndarray):
        raise ValueError(f"{who} needs a numpy array, got {type(rgb).__name__}")
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"{who} needs an H×W×3 RGB image, got shape {rgb.shape}")
    if rgb.dtype != np.uint8:
        raise ValueError(f"{who} needs a uint8 image, got dtype {rgb.dtype}")
    return np.ascontiguousarray(rgb)


def _score(margin: float) -> float:
    return 1.0 / (1.0 + math.exp(-abs(margin)))


def classify_region(rgb: np.ndarray, mask: np.ndarray, *, params: WeedParams,
                    classifier: LinearClassifier) -> tuple[str, float]:
    """Class and score of one plant region (RGB patch + its vegetation mask)."""
    margin = float(classifier.decision(region_features(rgb, mask, params=params.features)))
    return CLASSES[int(margin > 0)], _score(margin)


ModelLike = WeedModel | LinearClassifier | str | Path | None


def patch_classifier(model: ModelLike, params: WeedParams) -> LinearClassifier:
    return resolve(model, kind="patch", default=default_model, feature_names=feature_names(params.features))


def frame_classifier(model: ModelLike, params: WeedParams) -> LinearClassifier:
    return resolve(model, kind="frame", default=default_frame_model, feature_names=frame_feature_names(params.frame))


def classify_patch(rgb: np.ndarray, model: ModelLike = None, *, params: WeedParams | None = None) -> str | None:
    """"broad" or "narrow" for an RGB uint8 image of one plant (any size); None when it shows no vegetation.
    model: a "patch" model file path, a loaded WeedModel or LinearClassifier (None: the shipped model)."""
    p = params or WeedParams()
    rgb = check_rgb(rgb, who="classify_patch")
    clf = patch_classifier(model, p)
    mask = vegetation_mask(rgb, params=p.regions)
    if int(mask.sum()) < p.regions.min_area_px:
        return None
    return classify_region(rgb, mask, params=p, classifier=clf)[0]


def _blobs(stats: np.ndarray, centroids: np.ndarray, labels, min_area: int) -> list[Blob]:
    # tolist() converts every entry at once (to the same Python ints and floats as int() and float() do).
    st, ce = stats.tolist(), centroids.tolist()
    return [Blob(st[i][0], st[i][1], st[i][2], st[i][3], st[i][4], (ce[i][0], ce[i][1]), int(i))
            for i in labels if st[i][4] >= min_area]


def detect_weeds(rgb: np.ndarray, rows: RowDetection | None = None, *, params: WeedParams | None = None,
                 model: ModelLike = None) -> list[WeedDetection]:
    """Weeds of a camera frame: vegetation blobs of at least params.frame.min_area_px off the crop-row lines of
    `rows` (every blob without rows), classified from whole-frame features at the frame's resolution.
    model: a "frame" model file path, a loaded WeedModel or LinearClassifier (None: the shipped model)."""
    p = params or WeedParams()
    rgb = check_rgb(rgb, who="detect_weeds")
    clf = frame_classifier(model, p)
    if rgb.shape[0] == 0 or rgb.shape[1] == 0:
        return []
    exg = excess_green(rgb)
    mask = mask_from_exg(exg, params=p.regions)
    # BBDT: the same block-based labelling as the default (Spaghetti), so the same numbering and stats, but its
    # stats pass costs about half as much in this OpenCV build.
    n, labels, stats, centroids = cv2.connectedComponentsWithStatsWithAlgorithm(mask, 8, cv2.CV_32S, cv2.CCL_BBDT)
    min_area = max(p.regions.min_area_px, p.frame.min_area_px)
    keep = off_row(_blobs(stats, centroids, range(1, n), min_area), rows, params=p.regions)
    changed = None
    if not keep:
        return []
    # The features' openings, made once: the splitting's thick part is the opening with its disc when that radius
    # is among them.
    opened = opening_stack(mask, p.frame.opening_radii_px)
    if p.split.enabled:
        # Touching plants of different kinds: a grass tuft's blades off a rosette become their own blob. Only weed
        # blobs (off the rows) are split: a crop leaf's thin tip would otherwise become a "weed" beside the row.
        only = np.array([b.label for b in keep])
        if p.split.method == "watershed":
            labels, stats, centroids, changed = split_watershed(mask, exg, labels, stats, centroids,
                                                                params=p.split, only=only)
        else:
            radii = p.frame.opening_radii_px
            thick = opened[radii.index(p.split.thick_radius_px)] if p.split.thick_radius_px in radii else None
            labels, stats, centroids, changed = split_thin_parts(mask, exg, labels, stats, centroids,
                                                                 params=p.split, only=only, thick=thick)
        if len(changed):
            # Whether a blob is off the rows depends on its own centroid only: the blobs the split left alone keep
            # their verdict, the changed ones and the new pieces are tested.
            moved = set(changed.tolist())
            again = sorted(({b.label for b in keep} & moved) | set(range(n, len(stats))))
            tested = off_row(_blobs(stats, centroids, again, min_area), rows, params=p.regions)
            keep = sorted([b for b in keep if b.label not in moved] + tested, key=lambda b: b.label)
    if not keep:
        return []
    wanted = [b.label for b in keep]
    feats = frame_features(rgb, mask, labels, stats, params=p.frame, changed=changed, only=np.array(wanted),
                           opened=opened)
    margins = clf.decision(feats[wanted])
    return [WeedDetection(b.x_px, b.y_px, b.width_px, b.height_px, CLASSES[int(m > 0)], _score(float(m)), b.area_px)
            for b, m in zip(keep, np.atleast_1d(margins))]
