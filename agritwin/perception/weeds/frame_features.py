"""Feature vectors of every blob of a camera frame at once, at the frame's own resolution (the on-board path).

The per-patch features (`features.py`: each plant resized to 96 px, FFT high-pass, five scales, eight openings)
cost about 4 ms per blob. Here every stage runs once over the whole frame and the per-blob values are sums over
each blob's pixels (numba loops over the label image, frame_kernels.py): the paper's kernels at a few scales on
the masked greyscale, CE along the four angles, and the blob's shape (fill, thickness, elongation, solidity, log
area and the share surviving openings with discs of a few pixels). No resizing: the classifier that reads these features
is trained on blobs of rendered frames, at the sizes the camera sees them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from agritwin.perception.weeds.continuity import ANGLES_DEG
from agritwin.perception.weeds.filters import kernel_px
from agritwin.perception.weeds.frame_kernels import edge_continuity, enclosed, vegetation_sums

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


def _want(n: int, only) -> np.ndarray:
    want = np.zeros(n, dtype=np.bool_)
    if only is None:
        want[1:] = True
    else:
        want[np.asarray(only, dtype=np.int64)] = True
    want[0] = False
    return want


def frame_features(rgb: np.ndarray, mask: np.ndarray, labels: np.ndarray, stats: np.ndarray,
                   *, params: FrameFeatureParams, changed: np.ndarray | None = None,
                   only: np.ndarray | None = None, opened: np.ndarray | None = None) -> np.ndarray:
    """Feature matrix (n_labels × F, row 0 = background, unused) of the blobs of a frame: rgb H×W×3 uint8,
    mask H×W uint8 (1 = vegetation), labels/stats as from cv2.connectedComponentsWithStats on the mask, or as
    regions.split_thin_parts leaves them (`changed`: the labels that are no longer whole connected blobs).
    only: the labels whose rows are wanted (None: all); the other rows are left zero. opened: the mask's
    openings with the discs of params.opening_radii_px (R × H × W uint8), when the caller has them already."""
    n = len(stats)
    labels = np.ascontiguousarray(labels, dtype=np.int32)
    want = _want(n, only)
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)  # masked inside the kernel pass
    parts = []
    for scale in params.scales:
        n_px = kernel_px(scale)
        count, sums = edge_continuity(grey, mask, labels, want, n_px,
                                      int(math.floor(params.edge_threshold_grey * n_px)), params.max_steps)
        parts.append((sums / np.maximum(count, 1.0)).T)
    area = stats[:, cv2.CC_STAT_AREA].astype(float)
    safe_area = np.maximum(area, 1.0)
    box = np.maximum(stats[:, cv2.CC_STAT_WIDTH] * stats[:, cv2.CC_STAT_HEIGHT], 1).astype(float)
    # Distance to soil with soil all round the frame (one pixel of border), read at an offset of one pixel.
    dist = cv2.distanceTransform(cv2.copyMakeBorder(mask, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0), cv2.DIST_L2, 3)
    if opened is None:
        opened = opening_stack(mask, params.opening_radii_px)
    dsum, mom, kept, hull2 = vegetation_sums(labels, want, dist, opened, stats, safe_area)
    thickness = dsum / safe_area / np.sqrt(safe_area)
    cxx, cyy, cxy = mom[0] / safe_area, mom[1] / safe_area, mom[2] / safe_area
    half_trace, det_root = (cxx + cyy) / 2, np.sqrt(np.maximum(((cxx - cyy) / 2) ** 2 + cxy ** 2, 0.0))
    major, minor = half_trace + det_root, np.maximum(half_trace - det_root, 0.0)
    elongation = np.where(major > 0, np.sqrt(minor / np.where(major > 0, major, 1.0)), 1.0)
    solidity = np.minimum(area / np.maximum(hull2 / 2.0, 1.0), 1.0)
    nested = _maybe_nested(labels, stats, want, changed)
    if nested.any():
        # A blob in another's hole has no outer contour: the former contour-based solidity left it at 1.
        solidity[nested] = _solidity(mask, labels, area, nested)[nested]
    parts.append(np.stack([area / box, thickness, elongation, solidity, np.log(safe_area)], axis=1))
    parts.append((kept / safe_area).T)
    out = np.concatenate(parts, axis=1)
    out[~want] = 0.0
    return out


def opening_stack(mask: np.ndarray, radii_px: tuple[int, ...]) -> np.ndarray:
    """The mask opened with a disc of each radius (R × H × W uint8)."""
    out = np.empty((len(radii_px),) + mask.shape, dtype=np.uint8)
    for i, r in enumerate(radii_px):
        disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        cv2.morphologyEx(mask, cv2.MORPH_OPEN, disc, dst=out[i])
    return out


def _maybe_nested(labels: np.ndarray, stats: np.ndarray, want: np.ndarray, changed: np.ndarray | None) -> np.ndarray:
    """The wanted labels, not changed by a split, that may lie in another blob's hole (frame_kernels.enclosed:
    another blob on all four rays from their first pixel); the others' solidity is that of their own pixels' hull.
    The labels a split changed count as one blob: together they hold every split blob's former pixels."""
    group = np.arange(len(stats), dtype=np.int64)
    cand = want.copy()
    if changed is not None and len(changed):
        group[changed] = len(stats)
        cand[changed] = False
    return enclosed(labels, cand, group, stats)


def _solidity(mask: np.ndarray, labels: np.ndarray, area: np.ndarray, want: np.ndarray | None = None) -> np.ndarray:
    """Area over convex-hull area per label (the wanted ones, default all), from the outer contours (one per
    blob)."""
    out = np.ones(len(area))
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    for c in contours:
        x, y = c[0, 0]
        lab = labels[y, x]
        if want is not None and not want[lab]:
            continue
        hull = cv2.contourArea(cv2.convexHull(c))
        out[lab] = min(area[lab] / max(hull, 1.0), 1.0)
    return out
