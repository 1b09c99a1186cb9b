"""Features of one real plant photo beyond CE: colour, shape, skeleton (leaf width), texture and leaf-edge statistics.

Every value is computed on the vegetation mask (and the plant's own pixels) only, so gravel, pot rims and ruler
labels, which make strong straight edges, never enter. Scale-free where possible (widths over the square root of
the area, lengths over the perimeter), because photos and camera frames show plants at different sizes.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

COLOUR_FEATURES = ("lab_l_mean", "lab_a_mean", "lab_b_mean", "lab_l_std", "lab_a_std", "lab_b_std",
                   "hue_mean", "sat_mean", "exg_norm_mean", "exg_norm_std")
SHAPE_FEATURES = tuple(f"hu_{i}" for i in range(7)) + (
    "n_parts_log", "largest_share", "compactness", "defect_depth_mean", "defect_depth_max", "defect_count_log",
    "hull_fill_largest", "ellipse_axis_ratio_largest")
SKELETON_FEATURES = ("width_over_sqrt_area", "skeleton_len_over_sqrt_area", "ridge_width_p10", "ridge_width_p50",
                     "ridge_width_p90", "ridge_width_cv", "branch_share", "end_share")
TEXTURE_FEATURES = tuple(f"orient_{i}" for i in range(8)) + (
    "coherence_fine", "coherence_coarse", "grad_mag_mean", "laplacian_std", "inner_edge_share")
EDGE_FEATURES = tuple(f"turn_{i}" for i in range(6)) + ("straight_share", "tip_count_log", "turn_mean_abs")

ORIENT_BINS = 8
TURN_BINS_DEG = (0.0, 5.0, 12.0, 25.0, 45.0, 90.0, 181.0)


@dataclass(frozen=True)
class PlantFeatureParams:
    """target_size_px: the plant's longer side after resizing (the skeleton and edge statistics want plants of
    comparable pixel size); turn_step_px: the contour look-ahead for the turning angle; straight_deg: a contour
    step turning less than this is straight; fine/coarse_sigma_px: structure-tensor smoothing."""

    target_size_px: int = 128
    turn_step_px: int = 4
    straight_deg: float = 8.0
    fine_sigma_px: float = 1.5
    coarse_sigma_px: float = 4.0


def plant_feature_names() -> tuple[str, ...]:
    return COLOUR_FEATURES + SHAPE_FEATURES + SKELETON_FEATURES + TEXTURE_FEATURES + EDGE_FEATURES


def colour_features(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Mean and spread of the plant's pixels in CIE Lab, hue and saturation, and normalised excess green."""
    sel = mask > 0
    if not sel.any():
        return np.zeros(len(COLOUR_FEATURES))
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)[sel].astype(float)
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)[sel].astype(float)
    px = rgb[sel].astype(float)
    total = px.sum(axis=1) + 1.0
    exg = (2 * px[:, 1] - px[:, 0] - px[:, 2]) / total
    return np.array([*lab.mean(axis=0), *lab.std(axis=0), hsv[:, 0].mean(), hsv[:, 1].mean(), exg.mean(), exg.std()])


def _largest_contour(m: np.ndarray):
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None, []
    return max(contours, key=cv2.contourArea), contours


def shape_features(mask: np.ndarray) -> np.ndarray:
    """Hu moments (log), the number of parts, the largest part's share, compactness (perimeter² / area), convexity
    defects (depth over the square root of the area) and the largest part's hull fill and ellipse axis ratio."""
    m = (mask > 0).astype(np.uint8)
    area = float(m.sum())
    if area == 0:
        return np.zeros(len(SHAPE_FEATURES))
    hu = cv2.HuMoments(cv2.moments(m, binaryImage=True)).ravel()
    hu = -np.sign(hu) * np.log10(np.abs(hu) + 1e-30)
    hu = np.clip(hu, -40, 40)
    big, contours = _largest_contour(m)
    perimeter = sum(cv2.arcLength(c, True) for c in contours)
    big_area = max(cv2.contourArea(big), 1.0)
    root = np.sqrt(area)
    depths = np.zeros(0)
    if len(big) >= 5:
        hull_idx = cv2.convexHull(big, returnPoints=False)
        if hull_idx is not None and len(hull_idx) >= 4:
            try:
                d = cv2.convexityDefects(big, np.sort(hull_idx, axis=0))
            except cv2.error:
                d = None
            if d is not None:
                depths = d.reshape(-1, 4)[:, 3] / 256.0 / root
    deep = depths[depths > 0.05]
    hull_area = max(cv2.contourArea(cv2.convexHull(big)), 1.0)
    if len(big) >= 5:
        (_, _), (a1, a2), _ = cv2.fitEllipse(big)
        axis_ratio = min(a1, a2) / max(a1, a2, 1e-6)
    else:
        axis_ratio = 1.0
    return np.array([*hu, np.log1p(len(contours)), big_area / area, perimeter ** 2 / area / (4 * np.pi),
                     float(deep.mean()) if len(deep) else 0.0, float(depths.max()) if len(depths) else 0.0,
                     np.log1p(len(deep)), big_area / hull_area, axis_ratio])


def skeleton(mask: np.ndarray) -> np.ndarray:
    """Morphological skeleton (Lantuéjoul: union of each erosion minus its opening), bool."""
    m = (mask > 0).astype(np.uint8)
    kernel = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    skel = np.zeros_like(m)
    while m.any():
        eroded = cv2.erode(m, kernel)
        skel |= m & ~cv2.dilate(eroded, kernel) & 1
        m = eroded
    return skel > 0


def skeleton_features(mask: np.ndarray) -> np.ndarray:
    """Leaf width from the skeleton: mean width (area / skeleton length) and the distance to the background at the
    ridge (10/50/90th percentile, spread), both over the square root of the area; the skeleton's length and its
    shares of branch and end points. Grass blades are long and uniformly thin; rosette leaves wide and varying."""
    m = (mask > 0).astype(np.uint8)
    area = float(m.sum())
    if area == 0:
        return np.zeros(len(SKELETON_FEATURES))
    root = np.sqrt(area)
    sk = skeleton(m)
    n = int(sk.sum())
    if n == 0:
        return np.zeros(len(SKELETON_FEATURES))
    dist = cv2.distanceTransform(np.pad(m, 1), cv2.DIST_L2, 5)[1:-1, 1:-1]
    ridge = dist[sk]
    neighbours = cv2.filter2D(sk.astype(np.uint8), cv2.CV_16S, np.ones((3, 3), np.float32)) - 1
    nb = neighbours[sk]
    p10, p50, p90 = np.percentile(ridge, [10, 50, 90])
    return np.array([area / n / root, n / root, p10 / root, p50 / root, p90 / root,
                     float(ridge.std() / max(ridge.mean(), 1e-6)), float(np.mean(nb >= 3)), float(np.mean(nb == 1))])


def _structure_coherence(gx: np.ndarray, gy: np.ndarray, sel: np.ndarray, sigma: float) -> float:
    jxx = cv2.GaussianBlur(gx * gx, (0, 0), sigma)
    jyy = cv2.GaussianBlur(gy * gy, (0, 0), sigma)
    jxy = cv2.GaussianBlur(gx * gy, (0, 0), sigma)
    num = np.sqrt((jxx - jyy) ** 2 + 4 * jxy ** 2)[sel]
    den = (jxx + jyy)[sel] + 1e-6
    return float(np.sum(num) / np.sum(den))


def texture_features(rgb: np.ndarray, mask: np.ndarray, *, params: PlantFeatureParams) -> np.ndarray:
    """Gradient-orientation histogram of the plant's pixels (aligned to the dominant orientation, so rotation does
    not matter), structure-tensor coherence at two scales (parallel veins and blade edges are coherent), gradient
    strength, Laplacian spread and the share of strong gradients inside the leaf rather than at its outline."""
    sel = mask > 0
    if not sel.any():
        return np.zeros(len(TEXTURE_FEATURES))
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32)
    gx = cv2.Sobel(grey, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(grey, cv2.CV_32F, 0, 1, ksize=3)
    mag = np.hypot(gx, gy)
    ang = np.mod(np.arctan2(gy, gx), np.pi)
    near = cv2.dilate(sel.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    w, a = mag[near], ang[near]
    hist, _ = np.histogram(a, bins=ORIENT_BINS * 4, range=(0, np.pi), weights=w)
    hist = hist.reshape(ORIENT_BINS, 4).sum(axis=1)
    hist = np.roll(hist, -int(np.argmax(hist))) / max(hist.sum(), 1e-6)
    coh_f = _structure_coherence(gx, gy, near, params.fine_sigma_px)
    coh_c = _structure_coherence(gx, gy, near, params.coarse_sigma_px)
    lap = cv2.Laplacian(grey, cv2.CV_32F)[sel]
    inner = cv2.erode(sel.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    strong = mag > np.percentile(mag[near], 75)
    inner_share = float(np.sum(strong & inner) / max(np.sum(strong & near), 1))
    return np.array([*hist, coh_f, coh_c, float(mag[sel].mean()), float(lap.std()), inner_share])


def edge_features(mask: np.ndarray, *, params: PlantFeatureParams) -> np.ndarray:
    """Leaf-edge statistics along every outline: histogram of the turning angle over turn_step_px, the share of
    straight steps, the number of sharp tips (turning > 90°) and the mean absolute turning."""
    m = (mask > 0).astype(np.uint8)
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    k = params.turn_step_px
    turns = []
    for c in contours:
        p = c[:, 0, :].astype(float)
        if len(p) < 3 * k:
            continue
        d1 = p - np.roll(p, k, axis=0)
        d2 = np.roll(p, -k, axis=0) - p
        a = np.degrees(np.arctan2(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0], (d1 * d2).sum(axis=1)))
        turns.append(a)
    if not turns:
        return np.zeros(len(EDGE_FEATURES))
    t = np.abs(np.concatenate(turns))
    hist, _ = np.histogram(t, bins=TURN_BINS_DEG)
    hist = hist / max(len(t), 1)
    # A tip is a run of sharply turning points; count runs, not points.
    sharp = t > 90.0
    tips = int(np.sum(sharp & ~np.roll(sharp, 1)))
    return np.array([*hist, float(np.mean(t < params.straight_deg)), np.log1p(tips), float(t.mean())])


def normalise_patch(rgb: np.ndarray, mask: np.ndarray, *, target_size_px: int,
                    margin_px: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Crop to the mask's bounding box (with a margin of margin_px) and resize its longer side to target_size_px."""
    pts = cv2.findNonZero(mask)
    if pts is None:
        return rgb, mask
    x, y, w, h = cv2.boundingRect(pts)
    y0, y1 = max(y - margin_px, 0), min(y + h + margin_px, mask.shape[0])
    x0, x1 = max(x - margin_px, 0), min(x + w + margin_px, mask.shape[1])
    rgb, mask = rgb[y0:y1, x0:x1], mask[y0:y1, x0:x1]
    if target_size_px <= 0:
        return rgb, mask
    f = target_size_px / max(mask.shape)
    size = (max(1, round(mask.shape[1] * f)), max(1, round(mask.shape[0] * f)))
    interp = cv2.INTER_AREA if f < 1 else cv2.INTER_LINEAR
    rgb = cv2.resize(np.ascontiguousarray(rgb), size, interpolation=interp)
    mask = (cv2.resize(mask.astype(np.float32), size, interpolation=interp) >= 0.5).astype(np.uint8)
    return rgb, mask


def plant_features(rgb: np.ndarray, mask: np.ndarray, *, params: PlantFeatureParams) -> np.ndarray:
    """The vector (plant_feature_names order) of one plant: RGB uint8 patch and its uint8 vegetation mask."""
    colour = colour_features(rgb, mask)
    rgb_n, mask_n = normalise_patch(rgb, mask, target_size_px=params.target_size_px, margin_px=2)
    return np.concatenate([colour, shape_features(mask_n), skeleton_features(mask_n),
                           texture_features(rgb_n, mask_n, params=params), edge_features(mask_n, params=params)])
