"""Regions of interest: the vegetation mask (excess green) and the vegetation blobs that are not on a crop row."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from agritwin.perception.greenness import excess_green
from agritwin.perception.rows import RowDetection
from agritwin.perception.weeds.frame_kernels import label_points, piece_sums, thin_candidates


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


SPLIT_METHODS = ("opening", "watershed")


@dataclass(frozen=True)
class SplitParams:
    """Splitting touching plants of different kinds (a grass tuft inside or against a rosette) before they are
    classified. The thick part of a blob is what survives an opening with a disc of thick_radius_px; what the
    opening removes is thin (grass blades, one to three pixels wide in the camera). A blob with at least
    min_thick_px of thick part gives each thin piece of at least min_thin_px (8-connected) its own label, when the
    piece's mean excess green differs from the thick part's by at least min_exg_contrast_grey (a leaf's own tip or
    serrated edge has the leaf's colour; another plant rarely has) and when at most max_near_thick_share of it lies
    within near_thick_px of the thick part (a blade sticks out of the rosette; the slivers between a rosette's own
    leaves, cut off by its veins, lie wholly between thick leaves). enabled=False keeps blobs whole.
    method "watershed" splits by weeds/watershed.py instead: markers at the local maxima (within
    watershed_peak_radius_px) of distance-to-soil + watershed_exg_weight·ExG (px per grey level), smoothed at
    watershed_smooth_px, where the distance is at least watershed_min_dist_px; same area and colour rules."""

    enabled: bool = True
    method: str = "opening"
    thick_radius_px: int = 2
    min_thick_px: int = 40
    min_thin_px: int = 25
    min_exg_contrast_grey: float = 15.0
    near_thick_px: int = 2
    max_near_thick_share: float = 0.5
    watershed_exg_weight: float = 0.05
    watershed_smooth_px: float = 1.0
    watershed_peak_radius_px: int = 3
    watershed_min_dist_px: float = 1.0

    def __post_init__(self) -> None:
        if self.method not in SPLIT_METHODS:
            raise ValueError(f"SplitParams.method must be one of {', '.join(SPLIT_METHODS)}, got {self.method!r}")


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
    return mask_from_exg(excess_green(rgb), params=params)


def mask_from_exg(exg: np.ndarray, *, params: RegionParams) -> np.ndarray:
    """vegetation_mask from an excess-green image already computed (detect_weeds reuses it for splitting)."""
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
    """The blobs whose centroid is not on a detected crop-row line (all of them without rows). All blobs at once:
    every row's centre column at every blob's centroid row, the local spacing the median gap between them."""
    if rows is None or not rows.rows or not blobs:
        return list(blobs)
    cx = np.array([b.centroid_xy[0] for b in blobs])
    cy = np.array([b.centroid_xy[1] for b in blobs])
    xs = np.stack([np.atleast_1d(r.x_at(cy)) for r in rows.rows])  # rows × blobs
    dist = np.abs(xs - cx).min(axis=0)
    if len(rows.rows) >= 2:
        band = params.row_band_fraction * np.median(np.abs(np.diff(np.sort(xs, axis=0), axis=0)), axis=0)
        band = np.maximum(band, params.row_band_min_px)
    else:
        band = np.full(len(blobs), params.row_band_min_px)
    return [b for b, d, k in zip(blobs, dist, band) if d > k]


def split_thin_parts(mask: np.ndarray, exg: np.ndarray, labels: np.ndarray, stats: np.ndarray,
                     centroids: np.ndarray, *, params: SplitParams, only: np.ndarray | None = None,
                     thick: np.ndarray | None = None):
    """Labels, stats and centroids (as cv2.connectedComponentsWithStats gives them) with the thin pieces of thick
    blobs (of the labels `only`, default all) relabelled n, n+1, …; and the labels whose pixels changed (the
    pieces and the blobs they left). thick: the mask opened with the disc of params.thick_radius_px, when the
    caller has it (detect_weeds' features open the mask with the same disc). One opening, one pass over the
    frame (frame_kernels.thin_candidates), then the labelling of the few thin pixels (frame_kernels.label_points)."""
    n = len(stats)
    none = np.zeros(0, dtype=np.int64)
    if not params.enabled or n < 2:
        return labels, stats, centroids, none
    if thick is None:
        r = params.thick_radius_px
        disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        thick = cv2.morphologyEx(mask, cv2.MORPH_OPEN, disc)
    labels = np.ascontiguousarray(labels, dtype=np.int32)
    allowed = np.ones(n, dtype=np.bool_)
    if only is not None:
        allowed[:] = False
        allowed[np.asarray(only, dtype=np.int64)] = True
    thick_area, thick_exg, ys, xs = thin_candidates(labels, thick, exg, allowed, params.min_thick_px)
    if len(ys) == 0:
        return labels, stats, centroids, none
    piece, piece_area = label_points(ys, xs, *labels.shape)
    m = len(piece_area)
    parent, near_count, exg_sum = piece_sums(ys, xs, piece, labels, thick, exg, m, params.near_thick_px)
    big = np.flatnonzero(piece_area >= params.min_thin_px)
    big = big[big > 0]
    big = big[near_count[big] <= params.max_near_thick_share * piece_area[big]]
    if len(big) and params.min_exg_contrast_grey > 0:
        thick_mean = thick_exg / np.maximum(thick_area, 1)
        piece_mean = exg_sum / np.maximum(piece_area, 1)
        big = big[np.abs(piece_mean[big] - thick_mean[parent[big]]) >= params.min_exg_contrast_grey]
    if len(big) == 0:
        return labels, stats, centroids, none
    remap = np.zeros(m, dtype=np.int32)
    remap[big] = np.arange(n, n + len(big), dtype=np.int32)
    out = labels.copy()
    moved = remap[piece]
    sel = moved > 0
    out[ys[sel], xs[sel]] = moved[sel]
    return restat_split(out, stats, centroids, parent[big])


def restat_split(out: np.ndarray, stats: np.ndarray, centroids: np.ndarray, piece_parents: np.ndarray):
    """Stats and centroids after a split: `out` holds new labels n, n+1, … (one per piece, in order) cut out of
    the blobs `piece_parents`; only those parents and the pieces are recounted, inside each parent's old box.
    Returns (out, stats, centroids, changed labels)."""
    n, k = len(stats), len(piece_parents)
    parents = np.unique(piece_parents)
    stats = np.concatenate([stats, np.zeros((k, stats.shape[1]), stats.dtype)])
    centroids = np.concatenate([centroids, np.zeros((k, 2))])
    changed = np.concatenate([parents, np.arange(n, n + k)])
    boxes = {int(q): stats[q].copy() for q in parents}
    for lab, owner in zip(changed.tolist(), np.concatenate([parents, piece_parents]).tolist()):
        x, y, w, h = (int(v) for v in boxes[owner][:4])
        ys, xs = np.nonzero(out[y:y + h, x:x + w] == lab)
        if len(ys) == 0:
            stats[lab] = 0
            continue
        stats[lab] = (x + xs.min(), y + ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1, len(ys))
        centroids[lab] = (x + xs.mean(), y + ys.mean())
    return out, stats, centroids, changed
