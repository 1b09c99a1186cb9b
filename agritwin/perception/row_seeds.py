"""Beyond the paper, before the row grid: one straight row per Hough line, refitted through its own points.

Each Hough line's inlier points (one per strip) get a least-squares line x = slope·y + intercept, in closed form
from five sums per row (one bincount each, all rows at once). Rows cannot cross in the image nor crowd a
neighbour, so of two that do, the one with fewer points goes. These straight rows only start the row grid, which
refits every row through denser points; straight seeds start it better than per-row curves (measured on CRBD).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agritwin.perception.hough import HoughLine
from agritwin.perception.strips import LocalizationPoints


@dataclass(frozen=True)
class SeedParams:
    """min_spacing_frac: a row nearer its neighbour than this fraction of the median spacing (at the same height)
    is a weed line or a ghost of its neighbour."""

    min_spacing_frac: float = 0.3


@dataclass(frozen=True)
class StraightRows:
    """Rows x = slope·y + intercept (pixels), left to right at the image bottom, each over the heights
    y_top_px..y_bottom_px of its points; hough_index: the Hough line each came from."""

    slope: np.ndarray
    intercept: np.ndarray
    y_top_px: np.ndarray
    y_bottom_px: np.ndarray
    n_points: np.ndarray
    hough_index: np.ndarray

    def __len__(self) -> int:
        return len(self.slope)

    def x_at(self, y_px) -> np.ndarray:
        """Columns of every row (rows × len(y)) at heights y_px."""
        return self.slope[:, None] * np.atleast_1d(y_px)[None, :] + self.intercept[:, None]


def straight_rows(points: LocalizationPoints, lines: list[HoughLine], *, params: SeedParams) -> StraightRows:
    """Least-squares lines through each Hough line's inliers, untangled, left to right."""
    n_rows = len(lines)
    if n_rows == 0:
        return StraightRows(*(np.zeros(0) for _ in range(5)), np.zeros(0, np.intp))
    counts = np.array([len(l.inliers) for l in lines])
    idx = np.concatenate([l.inliers for l in lines])
    label = np.repeat(np.arange(n_rows), counts)
    y, x = points.y_px[idx], points.x_px[idx]
    # Heights relative to the mean height keep the normal equations well conditioned.
    y0 = float(y.mean())
    yc = y - y0
    n = counts.astype(float)
    s_y = np.bincount(label, yc, n_rows)
    s_yy = np.bincount(label, yc * yc, n_rows)
    s_x = np.bincount(label, x, n_rows)
    s_xy = np.bincount(label, x * yc, n_rows)
    det = n * s_yy - s_y * s_y
    theta = np.array([l.theta_rad for l in lines])
    hough_slope = np.cos(theta) / np.sin(theta)
    # Points at one height only give no slope: keep the Hough line's.
    flat = det <= 1e-9 * np.maximum(n * n, 1.0)
    slope = np.where(flat, hough_slope, (n * s_xy - s_y * s_x) / np.where(flat, 1.0, det))
    intercept = (s_x - slope * s_y) / n - slope * y0
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    y_top = np.minimum.reduceat(y, starts)
    y_bottom = np.maximum.reduceat(y, starts)
    rows = StraightRows(slope, intercept, y_top, y_bottom, counts, np.arange(n_rows))
    keep = _untangle(rows, np.unique(points.y_px), params=params)
    return StraightRows(slope[keep], intercept[keep], y_top[keep], y_bottom[keep], counts[keep], keep)


def _untangle(rows: StraightRows, y_px: np.ndarray, *, params: SeedParams) -> np.ndarray:
    """Indices of the rows to keep, left to right at the lowest height y_px[-1]."""
    xs = rows.x_at(y_px)  # rows × heights
    keep = np.argsort(xs[:, -1], kind="stable")
    while len(keep) >= 2:
        gaps = np.diff(xs[keep], axis=0)
        # Spacing shrinks towards the horizon, so each gap is judged against the median gap at its own height.
        median_gap = np.median(gaps, axis=0, keepdims=True)
        bad = ((gaps < params.min_spacing_frac * median_gap) | (gaps <= 0)).any(axis=1)
        if not bad.any():
            break
        pairs = np.flatnonzero(bad)
        n_left, n_right = rows.n_points[keep[pairs]], rows.n_points[keep[pairs + 1]]
        # The pair whose weaker row is weakest loses that row (first such pair on ties).
        weaker = np.minimum(n_left, n_right)
        i = int(np.argmin(weaker))
        drop = pairs[i] if n_left[i] <= n_right[i] else pairs[i] + 1
        keep = np.delete(keep, drop)
    return keep
