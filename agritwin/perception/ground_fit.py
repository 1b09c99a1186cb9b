"""Refining the robot's own row on the ground plane, beyond the paper.

The localization points give one point per strip, and with young plants 0.25 m apart a 30 px strip often holds
only a leaf of the next plant: a line through those few points tilts by degrees. Here every vegetation pixel
near the detected row counts instead: the excess-green image is cast onto a plane at canopy height (robot frame),
each pixel weighted by its greenness and its ground footprint, and a line y = a + b·x is fitted by iteratively
re-weighted least squares within a band around the row that shrinks as the fit converges. Plants grow in all
directions around their stem, so the weighted centre-line is the line of stems.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from agritwin.camera_model import CameraModel


@dataclass(frozen=True)
class GroundFitParams:
    canopy_height_m: float = 0.10  # plane the pixels are cast onto: the mean height of leaves seen from above
    min_excess_green: float = 30.0  # greyscale below this is soil or residue, not leaf
    band_half_widths_m: tuple[float, ...] = (0.25, 0.18, 0.13, 0.10)
    min_forward_m: float = 0.0
    max_forward_m: float = 3.0
    coverage_bin_m: float = 0.1  # confidence: share of bins along the seen stretch of row that hold leaf
    end_quantile: float = 0.99  # of the in-band leaf pixels' forward distance: where the crop ends
    end_margin_m: float = 0.15  # crop ending this close to the far edge of the view is not a row end
    min_weight: float = 1e-6


@dataclass(frozen=True)
class GroundLine:
    """y = offset_m + slope · x in the robot frame (x forward, y left)."""

    offset_m: float
    slope: float
    coverage: float  # 0..1
    crop_ahead_m: float = float("inf")


@functools.lru_cache(maxsize=8)
def _pixel_ground(camera: CameraModel, canopy_height_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per pixel: robot-frame (x, y) on the canopy plane and the footprint weight (area per pixel, m²)."""
    h, w = camera.height_px, camera.width_px
    vv, uu = np.mgrid[0:h, 0:w]
    uv = np.stack([uu.ravel(), vv.ravel()], axis=1).astype(float)
    lifted = CameraModel(**{**{f: getattr(camera, f) for f in (
        "width_px", "height_px", "vfov_deg", "tilt_from_vertical_deg", "forward_m", "lateral_m", "fps")},
        "height_m": camera.height_m - canopy_height_m})
    g = lifted.pixels_to_ground(uv)
    # Footprint of a pixel on the plane: range² / (f² · cos(incidence)); from finite differences of the map.
    gx = g[:, 0].reshape(h, w)
    gy = g[:, 1].reshape(h, w)
    with np.errstate(invalid="ignore"):
        dxdu = np.gradient(gx, axis=1)
        dydu = np.gradient(gy, axis=1)
        dxdv = np.gradient(gx, axis=0)
        dydv = np.gradient(gy, axis=0)
        area = np.abs(dxdu * dydv - dydu * dxdv)
    ok = np.isfinite(area) & np.isfinite(gx)
    return np.where(ok, gx, np.nan).ravel(), np.where(ok, gy, np.nan).ravel(), np.where(ok, area, 0.0).ravel()


def fit_row_on_ground(exg: np.ndarray, camera: CameraModel, initial: GroundLine | list[GroundLine], *,
                      params: GroundFitParams = GroundFitParams()) -> GroundLine | None:
    """The robot's row as a ground line, started from each initial guess in turn; the fit that holds the most
    vegetation in its final band wins. None when too little vegetation is near any of them."""
    if exg.shape != (camera.height_px, camera.width_px):
        return None
    starts = initial if isinstance(initial, list) else [initial]
    best, best_support = None, 0.0
    for start in starts:
        fit = _fit_from(exg, camera, start, params)
        if fit is not None and fit[1] > best_support:
            best, best_support = fit[0], fit[1]
    return best


def _fit_from(exg: np.ndarray, camera: CameraModel, initial: GroundLine,
              params: GroundFitParams) -> tuple[GroundLine, float] | None:
    gx, gy, area = _pixel_ground(camera, params.canopy_height_m)
    grey = exg.ravel().astype(np.float32)
    sel = np.nonzero(grey > params.min_excess_green)[0]
    if len(sel) == 0:
        return None
    x, y = gx[sel], gy[sel]
    keep = np.isfinite(x) & (x >= params.min_forward_m) & (x <= params.max_forward_m)
    x, y = x[keep], y[keep]
    wt = (grey[sel][keep] - params.min_excess_green) * area[sel][keep]
    a, b = initial.offset_m, initial.slope
    for half in params.band_half_widths_m:
        r = y - (a + b * x)
        inside = np.abs(r) < half
        w = wt[inside]
        if w.sum() < params.min_weight or inside.sum() < 3:
            return None
        xi, yi = x[inside], y[inside]
        sw, sx, sy = w.sum(), (w * xi).sum(), (w * yi).sum()
        sxx, sxy = (w * xi * xi).sum(), (w * xi * yi).sum()
        det = sw * sxx - sx * sx
        if det <= 1e-12:
            return None
        b = (sw * sxy - sx * sy) / det
        a = (sy - b * sx) / sw
    r = y - (a + b * x)
    inside = np.abs(r) < params.band_half_widths_m[-1]
    support = float(wt[inside].sum())
    xs = x[inside]
    if len(xs) == 0:
        return None
    seen = np.nanmax(gx) if np.isfinite(gx).any() else params.max_forward_m
    lo = max(params.min_forward_m, float(np.nanmin(gx)))
    hi = min(params.max_forward_m, float(seen))
    n_bins = max(1, int((hi - lo) / params.coverage_bin_m))
    bins = np.unique(np.clip(((xs - lo) / params.coverage_bin_m).astype(int), 0, n_bins - 1))
    # Where the view along this line ends, from every pixel's ground point (leaf or not) inside the band.
    valid = np.isfinite(gx) & np.isfinite(gy)
    in_band = valid & (np.abs(np.where(valid, gy, 0.0) - (a + b * np.where(valid, gx, 0.0))) < params.band_half_widths_m[-1])
    view_far = float(np.nanmax(np.where(in_band, gx, np.nan))) if in_band.any() else float("inf")
    crop_far = float(np.quantile(xs, params.end_quantile))
    ahead = crop_far if crop_far < min(view_far, params.max_forward_m) - params.end_margin_m else float("inf")
    return GroundLine(offset_m=float(a), slope=float(b), coverage=float(len(bins) / n_bins), crop_ahead_m=ahead), support
