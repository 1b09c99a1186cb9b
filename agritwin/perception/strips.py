"""Stages 3–4: horizontal strips, vertical projection v(n), edges D(n) and the localization points.

Each strip's column sums v(n) are thresholded at G_T; where the thresholded projection steps up is a crop's left
edge, where it steps down its right edge. A pair narrower than D_T is noise and is dropped; the middle of each
remaining pair, at the strip's middle height, is a localization point (the paper's y = (m − 1/2)·h).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class StripParams:
    """n_strips: the paper's strip count (10: 30 px strips on 300 px frames).
    G_T_strip_frac: the paper's projection threshold G_T, as a fraction of the strip height (v(n) counts pixels).
    D_T_width_frac: the paper's distance threshold D_T, the narrowest crop run kept, as a fraction of image width.
    max_run_width_frac: widest run kept (fraction of width): wider runs are merged rows or a green-filled frame.
    smooth_width_frac: width of the box filter on v(n) (fraction of width), so leaves of one plant form one run.
    """

    n_strips: int = 10
    G_T_strip_frac: float = 0.2
    D_T_width_frac: float = 0.01
    max_run_width_frac: float = 0.25
    smooth_width_frac: float = 0.01


@dataclass(frozen=True)
class LocalizationPoints:
    """Localization points: centre column x_px and height y_px (image pixels), their strip index and run width."""

    x_px: np.ndarray
    y_px: np.ndarray
    strip: np.ndarray
    width_px: np.ndarray

    def __len__(self) -> int:
        return len(self.x_px)

    def subset(self, index: np.ndarray) -> "LocalizationPoints":
        return LocalizationPoints(self.x_px[index], self.y_px[index], self.strip[index], self.width_px[index])


def strip_bounds(height_px: int, *, n_strips: int) -> np.ndarray:
    """Row boundaries (n+1 ints) of n near-equal strips; fewer strips when the image has fewer rows."""
    n = max(1, min(int(n_strips), int(height_px)))
    return np.round(np.linspace(0, height_px, n + 1)).astype(np.int64)


def localization_points(mask: np.ndarray, *, params: StripParams) -> LocalizationPoints:
    """Localization points of a 0/1 uint8 mask, strip by strip (stages 3–4 in one vectorised pass)."""
    return localization_point_sets(mask, (params.n_strips,), params=params)[0]


def localization_point_sets(mask: np.ndarray, strip_counts: tuple[int, ...], *,
                            params: StripParams) -> list[LocalizationPoints]:
    """Localization points of a 0/1 uint8 mask for several strip counts at once (`params.n_strips` is ignored):
    one integral image and one pass over the projections of all strips of all counts together."""
    height, width = mask.shape
    all_bounds = [strip_bounds(height, n_strips=n) for n in strip_counts]
    integral = cv2.integral(mask)
    # Strips of every count side by side: the boundary rows of each count, and where each count's strips start.
    top = np.concatenate([b[:-1] for b in all_bounds])
    bottom = np.concatenate([b[1:] for b in all_bounds])
    first_strip = np.cumsum([0] + [len(b) - 1 for b in all_bounds])
    proj = np.diff(integral[bottom] - integral[top], axis=1).astype(np.float32)
    box_px = int(round(params.smooth_width_frac * width))
    if box_px > 1:
        proj = cv2.blur(proj, (box_px, 1), borderType=cv2.BORDER_CONSTANT)
    strip_h = (bottom - top).astype(np.float32)
    on = proj > (params.G_T_strip_frac * strip_h)[:, None]
    # Zero columns either side make every run start with an up-point and end with a down-point in its own strip,
    # so in row-major order the k-th up-point and the k-th down-point belong to the same run.
    padded = np.zeros((len(strip_h), width + 2), np.int8)
    padded[:, 1:-1] = on
    edges = np.diff(padded, axis=1)
    up_strip, up_col = np.nonzero(edges == 1)
    _, down_col = np.nonzero(edges == -1)
    run_px = (down_col - up_col).astype(np.float64)
    keep = (run_px >= max(1.0, params.D_T_width_frac * width)) & (run_px <= params.max_run_width_frac * width)
    up_strip, up_col, down_col, run_px = up_strip[keep], up_col[keep], down_col[keep], run_px[keep]
    x = (up_col + down_col - 1) / 2.0
    y = (top[up_strip] + bottom[up_strip] - 1) / 2.0
    # Points are in row-major order, so each count's points are one contiguous slice.
    cuts = np.searchsorted(up_strip, first_strip)
    return [LocalizationPoints(x[a:b], y[a:b], up_strip[a:b] - first_strip[i], run_px[a:b])
            for i, (a, b) in enumerate(zip(cuts[:-1], cuts[1:]))]
