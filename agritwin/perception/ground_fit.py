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
    pixel_stride_px: int = 2  # every 2nd pixel in each direction: a quarter of the work, the same line
    view_stride_px: int = 4  # for where the view along the row ends
    min_weight: float = 1e-6


@dataclass(frozen=True)
class GroundLine:
    """y = offset_m + slope · x in the robot frame (x forward, y left)."""

    offset_m: float
    slope: float
    coverage: float  # 0..1
    crop_ahead_m: float = float("inf")


@functools.lru_cache(maxsize=16)
def _pixel_ground(camera: CameraModel, canopy_height_m: float, stride_px: int) -> tuple[np.ndarray, ...]:
    """For every stride-th pixel in both directions: robot-frame (x, y) on the canopy plane and its footprint
    (area per pixel, m²); NaN / 0 where the ray misses the plane."""
    h, w = camera.height_px, camera.width_px
    vv, uu = np.mgrid[0:h:stride_px, 0:w:stride_px]
    uv = np.stack([uu.ravel(), vv.ravel()], axis=1).astype(float)
    lifted = CameraModel(**{**{f: getattr(camera, f) for f in (
        "width_px", "height_px", "vfov_deg", "tilt_from_vertical_deg", "forward_m", "lateral_m", "fps")},
        "height_m": camera.height_m - canopy_height_m})
    g = lifted.pixels_to_ground(uv)
    gx = g[:, 0].reshape(vv.shape)
    gy = g[:, 1].reshape(vv.shape)
    # Footprint of a pixel on the plane, from finite differences of the map (grows with range squared).
    with np.errstate(invalid="ignore"):
        area = np.abs(np.gradient(gx, axis=1) * np.gradient(gy, axis=0) - np.gradient(gy, axis=1) * np.gradient(gx, axis=0))
    ok = np.isfinite(area) & np.isfinite(gx)
    return np.where(ok, gx, np.nan).ravel(), np.where(ok, gy, np.nan).ravel(), np.where(ok, area, 0.0).ravel()


@functools.lru_cache(maxsize=16)
def _view_ground(camera: CameraModel, canopy_height_m: float, stride_px: int) -> tuple[np.ndarray, np.ndarray]:
    """The stride-th pixels' canopy-plane (x, y) where the ray meets the plane (a constant of the camera)."""
    vx, vy, _ = _pixel_ground(camera, canopy_height_m, stride_px)
    valid = np.isfinite(vx)
    out = (vx[valid], vy[valid])
    for arr in out:
        arr.flags.writeable = False
    return out


def fit_row_on_ground(exg: np.ndarray, camera: CameraModel, initial: GroundLine | list[GroundLine], *,
                      params: GroundFitParams = GroundFitParams()) -> GroundLine | None:
    """The robot's row as a ground line, started from each initial guess in turn; the fit that holds the most
    vegetation in its final band wins. None when too little vegetation is near any of them."""
    if exg.shape != (camera.height_px, camera.width_px):
        return None
    stride = params.pixel_stride_px
    gx, gy, area = _pixel_ground(camera, params.canopy_height_m, stride)
    grey = exg[::stride, ::stride].ravel().astype(np.float32)
    sel = np.nonzero(grey > params.min_excess_green)[0]
    x = gx[sel]
    keep = np.isfinite(x) & (x >= params.min_forward_m) & (x <= params.max_forward_m)
    sel = sel[keep]  # the kept pixels' indices: one gather per array
    x, y = x[keep], gy[sel]
    wt = (grey[sel] - params.min_excess_green) * area[sel]
    if len(x) < 3:
        return None
    starts = initial if isinstance(initial, list) else [initial]
    best, best_support = None, 0.0
    for start in starts:
        fit = _irls(x, y, wt, start.offset_m, start.slope, params)
        if fit is not None and fit[2] > best_support:
            best, best_support = fit, fit[2]
    if best is None:
        return None
    a, b, _ = best
    return _describe(a, b, x, y, camera, params)


def _irls(x: np.ndarray, y: np.ndarray, wt: np.ndarray, a: float, b: float,
          params: GroundFitParams) -> tuple[float, float, float] | None:
    """Weighted line fit in a shrinking band around y = a + b·x; returns (a, b, weight in the final band)."""
    for half in params.band_half_widths_m:
        inside = np.abs(y - (a + b * x)) < half
        w = wt[inside]
        sw = w.sum()
        if sw < params.min_weight or np.count_nonzero(inside) < 3:
            return None
        xi, yi = x[inside], y[inside]
        wx = w * xi  # w·x·x and w·x·y as numpy evaluates them: (w·x)·x, (w·x)·y
        sx, sy = wx.sum(), (w * yi).sum()
        sxx, sxy = (wx * xi).sum(), (wx * yi).sum()
        det = sw * sxx - sx * sx
        if det <= 1e-12:
            return None
        b = (sw * sxy - sx * sy) / det
        a = (sy - b * sx) / sw
    support = float(wt[np.abs(y - (a + b * x)) < params.band_half_widths_m[-1]].sum())
    return float(a), float(b), support


def _describe(a: float, b: float, x: np.ndarray, y: np.ndarray, camera: CameraModel,
              params: GroundFitParams) -> GroundLine | None:
    """Coverage of the seen stretch of row, and where its crop ends if that is inside the view."""
    half = params.band_half_widths_m[-1]
    xs = x[np.abs(y - (a + b * x)) < half]
    if len(xs) == 0:
        return None
    vx, vy = _view_ground(camera, params.canopy_height_m, params.view_stride_px)
    along = vx[np.abs(vy - (a + b * vx)) < half]
    if len(along) == 0:
        return None
    lo = max(params.min_forward_m, float(along.min()))
    hi = min(params.max_forward_m, float(along.max()))
    n_bins = max(1, int((hi - lo) / params.coverage_bin_m))
    # The bins holding leaf: a count of the distinct bin indices (np.unique's length, without its sort).
    seen = np.count_nonzero(np.bincount(np.clip(((xs - lo) / params.coverage_bin_m).astype(int), 0, n_bins - 1),
                                        minlength=n_bins))
    crop_far = float(np.quantile(xs, params.end_quantile))
    ahead = crop_far if crop_far < hi - params.end_margin_m else float("inf")
    return GroundLine(offset_m=a, slope=b, coverage=float(seen / n_bins), crop_ahead_m=ahead)
