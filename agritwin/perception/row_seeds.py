"""Beyond the paper, before the row grid: one straight row per Hough line, refitted through its own points.

Each Hough line's inlier points (one per strip) get a least-squares line x = slope·y + intercept, in closed form
from five sums per row (one compiled kernel for the fits and the untangling). Rows cannot cross in the image nor crowd a
neighbour, so of two that do, the one with fewer points goes. These straight rows only start the row grid, which
refits every row through denser points; straight seeds start it better than per-row curves (measured on CRBD).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from agritwin.perception.hough import HoughLine
from agritwin.perception.small_kernels import distinct_sorted, median_of_sorted, sorted_copy, stable_argsort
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
    counts = np.array([len(l.inliers) for l in lines], np.int64)
    idx = np.concatenate([l.inliers for l in lines])
    theta = np.array([l.theta_rad for l in lines])
    # Points at one height only give no slope: such a row keeps the Hough line's.
    hough_slope = np.cos(theta) / np.sin(theta)
    py = np.asarray(points.y_px, np.float64)
    # Heights relative to the mean height keep the normal equations well conditioned.
    y0 = float(np.mean(py[idx]))
    return StraightRows(*_seeds_kernel(np.asarray(points.x_px, np.float64), py, idx, counts, hough_slope, y0,
                                       float(params.min_spacing_frac)))


@njit(cache=True, nogil=True)
def _seeds_kernel(px, py, idx, counts, hough_slope, y0, min_spacing_frac):
    """Least-squares lines (closed form from five sums per row, heights taken from y0) and the rows kept by
    untangling, left to right at the points' distinct heights: the kept rows' slope, intercept, top, bottom,
    point count and index."""
    n_rows = len(counts)
    y = py[idx]
    slope, intercept = np.empty(n_rows), np.empty(n_rows)
    y_top, y_bottom = np.empty(n_rows), np.empty(n_rows)
    a = 0
    for r in range(n_rows):
        s_y = s_yy = s_x = s_xy = 0.0
        lo, hi = np.inf, -np.inf
        for j in range(a, a + counts[r]):
            yc = y[j] - y0
            x = px[idx[j]]
            s_y += yc
            s_yy += yc * yc
            s_x += x
            s_xy += x * yc
            lo, hi = min(lo, y[j]), max(hi, y[j])
        a += counts[r]
        n = float(counts[r])
        det = n * s_yy - s_y * s_y
        if det <= 1e-9 * max(n * n, 1.0):
            slope[r] = hough_slope[r]
        else:
            slope[r] = (n * s_xy - s_y * s_x) / det
        intercept[r] = (s_x - slope[r] * s_y) / n - slope[r] * y0
        y_top[r], y_bottom[r] = lo, hi
    keep = _untangle(slope, intercept, counts, distinct_sorted(py), min_spacing_frac)
    return slope[keep], intercept[keep], y_top[keep], y_bottom[keep], counts[keep], keep


@njit(cache=True, nogil=True)
def _untangle(slope, intercept, n_points, y_px, min_spacing_frac):
    """Indices of the rows to keep, left to right at the lowest height y_px[-1]: rows cannot cross in the image nor
    crowd a neighbour, so of two that do, the one with fewer points goes."""
    n_y = len(y_px)
    xs = np.empty((len(slope), n_y))
    for r in range(len(slope)):
        for j in range(n_y):
            xs[r, j] = slope[r] * y_px[j] + intercept[r]
    keep = stable_argsort(xs[:, -1].copy())
    while len(keep) >= 2:
        gaps = np.empty((len(keep) - 1, n_y))
        for i in range(len(keep) - 1):
            for j in range(n_y):
                gaps[i, j] = xs[keep[i + 1], j] - xs[keep[i], j]
        # Spacing shrinks towards the horizon, so each gap is judged against the median gap at its own height.
        median_gap = np.empty(n_y)
        for j in range(n_y):
            median_gap[j] = median_of_sorted(sorted_copy(gaps[:, j].copy()))
        # The pair whose weaker row is weakest loses that row (first such pair on ties).
        drop, weakest = -1, 0
        for i in range(len(keep) - 1):
            bad = False
            for j in range(n_y):
                if gaps[i, j] < min_spacing_frac * median_gap[j] or gaps[i, j] <= 0:
                    bad = True
            if bad:
                weaker = min(n_points[keep[i]], n_points[keep[i + 1]])
                if drop < 0 or weaker < weakest:
                    weakest = weaker
                    drop = i if n_points[keep[i]] <= n_points[keep[i + 1]] else i + 1
        if drop < 0:
            break
        for i in range(drop, len(keep) - 1):
            keep[i] = keep[i + 1]
        keep = keep[:-1]
    return keep
