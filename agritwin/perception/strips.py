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


def strip_projections(mask: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """v(n) of every strip (n_strips × W, int): plant pixels per column, from one integral image."""
    # Rows of the integral image at the strip boundaries hold cumulative column sums; two differences give v(n).
    cumulative = cv2.integral(mask)[bounds]
    return np.diff(np.diff(cumulative, axis=0), axis=1)


def localization_points(mask: np.ndarray, *, params: StripParams) -> LocalizationPoints:
    """Localization points of a 0/1 uint8 mask, strip by strip (stages 3–4 in one vectorised pass)."""
    height, width = mask.shape
    bounds = strip_bounds(height, n_strips=params.n_strips)
    proj = strip_projections(mask, bounds).astype(np.float32)
    box_px = int(round(params.smooth_width_frac * width))
    if box_px > 1:
        proj = cv2.blur(proj, (box_px, 1), borderType=cv2.BORDER_CONSTANT)
    strip_h = np.diff(bounds).astype(np.float32)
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
    y = (bounds[up_strip] + bounds[up_strip + 1] - 1) / 2.0
    return LocalizationPoints(x, y.astype(np.float64), up_strip, run_px)
