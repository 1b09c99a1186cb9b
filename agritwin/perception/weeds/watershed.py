"""Blob splitting by a marker watershed on the distance transform and excess green (the issue's first idea), the
alternative to regions.split_thin_parts' opening; unit.detect_weeds uses it when SplitParams.method is
"watershed". Markers are the local maxima of dist + exg_weight·ExG inside the weed blobs: a rosette's leaves are
thick and a grass tuft beside it has its own ridge and its own colour. The basins are flooded on that same relief;
within each blob the largest basin is the plant, and every other basin whose mean excess green differs from the
largest one's by min_exg_contrast_grey (as in the opening method) is cut off; touching cut-off basins form one
new blob."""

from __future__ import annotations

import cv2
import numpy as np

from agritwin.perception.weeds.regions import restat_split


def split_watershed(mask: np.ndarray, exg: np.ndarray, labels: np.ndarray, stats: np.ndarray,
                    centroids: np.ndarray, *, params, only: np.ndarray | None = None):
    """Same contract as regions.split_thin_parts (params: SplitParams): labels, stats, centroids with the cut-off
    parts of the blobs `only` relabelled n, n+1, …, and the labels whose pixels changed."""
    n = len(stats)
    none = np.zeros(0, dtype=np.int64)
    if not params.enabled or n < 2:
        return labels, stats, centroids, none
    cand = np.zeros(n, dtype=bool)
    cand[np.arange(1, n) if only is None else only] = True
    cand &= stats[:, cv2.CC_STAT_AREA] >= params.min_thick_px + params.min_thin_px
    region = cand[labels] & (mask > 0)
    if not region.any():
        return labels, stats, centroids, none
    dist = cv2.distanceTransform(mask, cv2.DIST_L2, 3)
    relief = cv2.GaussianBlur(dist + params.watershed_exg_weight * exg.astype(np.float32), (0, 0),
                              params.watershed_smooth_px)
    k = 2 * params.watershed_peak_radius_px + 1
    peak = (relief >= cv2.dilate(relief, np.ones((k, k), np.uint8))) & region & (dist >= params.watershed_min_dist_px)
    nm, markers = cv2.connectedComponents(peak.astype(np.uint8), connectivity=8)
    if nm <= 2:
        return labels, stats, centroids, none
    markers = markers.astype(np.int32)
    markers[~region] = nm  # everything outside the candidate blobs is one basin that cannot grow into them
    lo, hi = float(relief[region].min()), float(relief[region].max())
    grey = np.clip(255.0 * (hi - relief) / max(hi - lo, 1e-6), 0, 255).astype(np.uint8)
    cv2.watershed(cv2.merge([grey, grey, grey]), markers)
    basin = np.where(region & (markers > 0) & (markers < nm), markers, 0)
    sel = basin > 0
    area = np.bincount(basin[sel], minlength=nm).astype(float)
    exg_sum = np.bincount(basin[sel], weights=exg[sel].astype(float), minlength=nm)
    mean = exg_sum / np.maximum(area, 1)
    parent = np.zeros(nm, dtype=np.int64)
    parent[basin[sel]] = labels[sel]
    # The largest basin of each blob is the plant the others are compared with.
    core = np.zeros(n, dtype=np.int64)
    best = np.zeros(n)
    for b in np.flatnonzero(area > 0):
        if area[b] > best[parent[b]]:
            best[parent[b]], core[parent[b]] = area[b], b
    cut = (area >= params.min_thin_px) & (np.abs(mean - mean[core[parent]]) >= params.min_exg_contrast_grey)
    cut[core] = False
    cut[0] = False
    if not cut.any():
        return labels, stats, centroids, none
    pieces_mask = cut[basin] & sel
    m, piece_lab = cv2.connectedComponents(pieces_mask.astype(np.uint8), connectivity=8)
    piece_parent = np.zeros(m, dtype=np.int64)
    piece_parent[piece_lab[pieces_mask]] = labels[pieces_mask]
    out = labels.copy()
    new = np.arange(n, n + m - 1, dtype=np.int32)
    out[pieces_mask] = new[piece_lab[pieces_mask] - 1]
    return restat_split(out, stats, centroids, piece_parent[1:])
