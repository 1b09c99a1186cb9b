"""Regions of interest: the vegetation mask (excess green) and the vegetation blobs that are not on a crop row."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from agritwin.perception.greenness import excess_green
from agritwin.perception.rows import RowDetection


@dataclass(frozen=True)
class RegionParams:
    """min_exg_grey: excess-green floor of the Otsu threshold, so soil, gravel and straw (ExG ≲ 20 grey levels)
    never pass even in a frame without plants. min_area_px: smaller blobs are noise. row_band_fraction: a blob
    whose centroid lies within this share of the local row spacing of a detected row is crop (row_band_min_px
    when the spacing is unknown, i.e. only one row was found)."""

    min_exg_grey: float = 28.0
    min_area_px: int = 12
    row_band_fraction: float = 0.18
    row_band_min_px: float = 12.0


@dataclass(frozen=True)
class Blob:
    """One connected vegetation region: its bounding box (x, y, width, height in pixels), area, centroid, label."""

    x_px: int
    y_px: int
    width_px: int
    height_px: int
    area_px: int
    centroid_xy: tuple[float, float]
    label: int


def vegetation_mask(rgb: np.ndarray, *, params: RegionParams) -> np.ndarray:
    """uint8 mask (1 = plant) of an RGB image: excess green above Otsu's threshold, but never below the floor."""
    if rgb.shape[0] == 0 or rgb.shape[1] == 0:
        return np.zeros(rgb.shape[:2], dtype=np.uint8)
    exg = excess_green(rgb)
    k, _ = cv2.threshold(exg, 0, 1, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    k = max(float(k), params.min_exg_grey)
    _, mask = cv2.threshold(exg, k, 1, cv2.THRESH_BINARY)
    return mask


def vegetation_blobs(mask: np.ndarray, *, params: RegionParams) -> tuple[list[Blob], np.ndarray]:
    """Connected blobs (8-neighbour) of at least min_area_px, and the label image they index."""
    if mask.size == 0:
        return [], np.zeros(mask.shape, dtype=np.int32)
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    blobs = [
        Blob(int(s[0]), int(s[1]), int(s[2]), int(s[3]), int(s[4]), (float(c[0]), float(c[1])), i)
        for i, (s, c) in enumerate(zip(stats, centroids)) if i > 0 and s[4] >= params.min_area_px
    ]
    return blobs, labels


def off_row(blobs: list[Blob], rows: RowDetection | None, *, params: RegionParams) -> list[Blob]:
    """The blobs whose centroid is not on a detected crop-row line (all of them without rows)."""
    if rows is None or not rows.rows:
        return list(blobs)
    keep = []
    for b in blobs:
        cx, cy = b.centroid_xy
        xs = np.array([r.x_at(cy) for r in rows.rows])
        dist = np.abs(xs - cx)
        nearest = int(np.argmin(dist))
        if len(xs) >= 2:
            band = params.row_band_fraction * float(np.median(np.abs(np.diff(np.sort(xs)))))
            band = max(band, params.row_band_min_px)
        else:
            band = params.row_band_min_px
        if dist[nearest] > band:
            keep.append(b)
    return keep
