"""Feature vectors of every blob of a camera frame at once, at the frame's own resolution (the on-board path).

The per-patch features (`features.py`: each plant resized to 96 px, FFT high-pass, five scales, eight openings)
cost about 4 ms per blob. Here every stage runs once over the whole frame and the per-blob values are sums over
each blob's pixels (`np.bincount` over the label image): the paper's kernels at a few scales on the masked
greyscale, CE along the four angles, and the blob's shape (fill, thickness, elongation, solidity, log area and
the share surviving openings with discs of a few pixels). No resizing: the classifier that reads these features
is trained on blobs of rendered frames, at the sizes the camera sees them.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from agritwin.perception.weeds.continuity import ANGLES_DEG, STEPS
from agritwin.perception.weeds.filters import scale_kernels

FRAME_SHAPE_FEATURES = ("fill", "thickness", "elongation", "solidity", "log_area")


@dataclass(frozen=True)
class FrameFeatureParams:
    """scales: the paper's kernel scales whose CE values enter the vector; edge_threshold_grey: kernel mean
    difference that makes an edge; max_steps: CE look-ahead (pixels); opening_radii_px: disc radii of the
    granulometry (absolute: the blobs are not resized); min_area_px: smaller blobs are not classified."""

    scales: tuple[str, ...] = ("c",)
    edge_threshold_grey: float = 24.0
    max_steps: int = 8
    opening_radii_px: tuple[int, ...] = (1, 2, 3)
    min_area_px: int = 20


def frame_feature_names(params: FrameFeatureParams) -> tuple[str, ...]:
    ce = tuple(f"ce_{s}_{a}" for s in params.scales for a in ANGLES_DEG)
    return ce + FRAME_SHAPE_FEATURES + tuple(f"open_{r}px" for r in params.opening_radii_px)


def _per_label(labels_flat: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    return np.bincount(labels_flat, weights=values, minlength=n)[:n]


def _continuity_sums(edges: np.ndarray, lab: np.ndarray, n: int, *, max_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Per label: edge-pixel count and, per angle, the summed steps its edge pixels continue (A×n)."""
    h, w = edges.shape
    k = max_steps
    # uint8 0/1 images and OpenCV's vectorised and/add: the same shifted-AND runs as continuity.py.
    padded = np.zeros((h + 2 * k, w + 2 * k), dtype=np.uint8)
    e8 = edges.astype(np.uint8)
    padded[k:k + h, k:k + w] = e8
    ys, xs = np.nonzero(e8)
    lab_e = lab[ys, xs].astype(np.int64)
    count = np.bincount(lab_e, minlength=n)[:n].astype(float)
    sums = np.zeros((len(ANGLES_DEG), n))
    run = np.empty_like(e8)
    steps = np.empty_like(e8)
    for i, a in enumerate(ANGLES_DEG):
        dy, dx = STEPS[a]
        run[:] = e8
        steps[:] = 0
        for j in range(1, k + 1):
            r0, c0 = k + j * dy, k + j * dx
            cv2.bitwise_and(run, padded[r0:r0 + h, c0:c0 + w], dst=run)
            cv2.add(steps, run, dst=steps)
        sums[i] = _per_label(lab_e, steps[ys, xs], n)
    return count, sums


def frame_features(rgb: np.ndarray, mask: np.ndarray, labels: np.ndarray, stats: np.ndarray,
                   *, params: FrameFeatureParams, changed: np.ndarray | None = None) -> np.ndarray:
    """Feature matrix (n_labels × F, row 0 = background, unused) of the blobs of a frame: rgb H×W×3 uint8,
    mask H×W uint8 (1 = vegetation), labels/stats as from cv2.connectedComponentsWithStats on the mask, or as
    regions.split_thin_parts leaves them (`changed`: the labels that are no longer whole connected blobs)."""
    n = len(stats)
    grey = cv2.multiply(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), mask)
    # Edges may sit one pixel off the vegetation (the kernels straddle the outline): give them the blob's label.
    lab_near = cv2.dilate(labels.astype(np.uint16), np.ones((3, 3), np.uint8))
    near = lab_near > 0
    parts = []
    for scale in params.scales:
        horizontal, vertical = scale_kernels(scale)
        gx = cv2.filter2D(grey, cv2.CV_32F, horizontal, borderType=cv2.BORDER_REPLICATE)
        gy = cv2.filter2D(grey, cv2.CV_32F, vertical, borderType=cv2.BORDER_REPLICATE)
        edges = (cv2.max(cv2.absdiff(gx, 0.0), cv2.absdiff(gy, 0.0)) > params.edge_threshold_grey) & near
        count, sums = _continuity_sums(edges, lab_near, n, max_steps=params.max_steps)
        parts.append((sums / np.maximum(count, 1.0)).T)
    area = stats[:, cv2.CC_STAT_AREA].astype(float)
    safe_area = np.maximum(area, 1.0)
    box = np.maximum(stats[:, cv2.CC_STAT_WIDTH] * stats[:, cv2.CC_STAT_HEIGHT], 1).astype(float)
    # Sums over the vegetation pixels only (a frame is mostly soil).
    veg = np.flatnonzero(mask.ravel())
    lab_v = labels.ravel()[veg].astype(np.int64)
    dist = cv2.distanceTransform(np.pad(mask, 1), cv2.DIST_L2, 3)[1:-1, 1:-1].ravel()[veg]
    thickness = _per_label(lab_v, dist, n) / safe_area / np.sqrt(safe_area)
    y, x = np.divmod(veg, labels.shape[1])
    x, y = x.astype(float), y.astype(float)
    mx, my = _per_label(lab_v, x, n) / safe_area, _per_label(lab_v, y, n) / safe_area
    dx, dy = x - mx[lab_v], y - my[lab_v]
    cxx = _per_label(lab_v, dx * dx, n) / safe_area
    cyy = _per_label(lab_v, dy * dy, n) / safe_area
    cxy = _per_label(lab_v, dx * dy, n) / safe_area
    half_trace, det_root = (cxx + cyy) / 2, np.sqrt(np.maximum(((cxx - cyy) / 2) ** 2 + cxy ** 2, 0.0))
    major, minor = half_trace + det_root, np.maximum(half_trace - det_root, 0.0)
    elongation = np.where(major > 0, np.sqrt(minor / np.where(major > 0, major, 1.0)), 1.0)
    solidity = _solidity(mask, labels, area)
    if changed is not None:
        for lab in changed.tolist():
            solidity[lab] = _label_solidity(labels, stats[lab], lab, area[lab])
    parts.append(np.stack([area / box, thickness, elongation, solidity, np.log(safe_area)], axis=1))
    opened = []
    for r in params.opening_radii_px:
        disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        kept = cv2.morphologyEx(mask, cv2.MORPH_OPEN, disc).ravel()[veg].astype(float)
        opened.append(_per_label(lab_v, kept, n) / safe_area)
    parts.append(np.stack(opened, axis=1))
    return np.concatenate(parts, axis=1)


def _solidity(mask: np.ndarray, labels: np.ndarray, area: np.ndarray) -> np.ndarray:
    """Area over convex-hull area per label, from the outer contours (one per blob)."""
    out = np.ones(len(area))
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    for c in contours:
        x, y = c[0, 0]
        lab = labels[y, x]
        hull = cv2.contourArea(cv2.convexHull(c))
        out[lab] = min(area[lab] / max(hull, 1.0), 1.0)
    return out


def _label_solidity(labels: np.ndarray, stat: np.ndarray, lab: int, area: float) -> float:
    """Area over convex-hull area of one label's pixels, inside its box (a split piece has no outer contour)."""
    x, y, w, h = (int(v) for v in stat[:4])
    pts = cv2.findNonZero((labels[y:y + h, x:x + w] == lab).astype(np.uint8))
    if pts is None:
        return 1.0
    return min(area / max(cv2.contourArea(cv2.convexHull(pts)), 1.0), 1.0)
