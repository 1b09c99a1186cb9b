"""Beyond the paper: follow rows that bend, reject weeds, and fill gaps from the row spacing.

The Hough lines only seed the rows. Each localization point is handed to the nearest row (if it is close compared
with the local row spacing), each row is fitted as a low-order polynomial x(y) through its points with a robust
refit that drops outliers (weeds between rows), and the points are handed out again along the curves so a bending
row keeps its points far from its straight seed. Strips where a row has no point borrow its position from its
neighbours, as rows are evenly spaced across a strip.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agritwin.perception.hough import HoughLine
from agritwin.perception.strips import LocalizationPoints


@dataclass(frozen=True)
class FitParams:
    """max_degree: highest power of y in a row's x(y) (2 follows a steady bend).
    curve_rms_ratio: the bend term is kept only when it shrinks the straight fit's RMS residual below this ratio.
    min_points_curve: fewest points for a curved fit; min_points_strip_frac: fewest (fraction of strips) for a row.
    assoc_spacing_frac: a point joins its nearest row when closer than this fraction of the local row spacing.
    assoc_max_width_frac: … and closer than this fraction of the image width.
    outlier_width_frac / outlier_mad_scale: a point is an outlier beyond max(this fraction of the width,
    this many median absolute residuals).
    n_passes: association ↔ fit rounds. merge_width_frac: rows closer than this (fraction of width) are one row.
    min_spacing_frac: a row nearer its neighbour than this fraction of the median spacing is a weed line.
    fill_weight: weight of a gap point borrowed from neighbours, against 1 for a seen point.
    """

    max_degree: int = 2
    curve_rms_ratio: float = 0.7
    min_points_curve: int = 5
    min_points_strip_frac: float = 0.4
    assoc_spacing_frac: float = 0.4
    assoc_max_width_frac: float = 0.04
    outlier_width_frac: float = 0.01
    outlier_mad_scale: float = 3.0
    n_passes: int = 2
    merge_width_frac: float = 0.01
    min_spacing_frac: float = 0.3
    fill_weight: float = 0.5


@dataclass(frozen=True)
class RowCurve:
    """A fitted row: polynomial coefficients of x(y) (np.polyval order) valid over y_range_px (straight tangents
    beyond), its own points and its gap fills."""

    coeffs: np.ndarray
    y_range_px: tuple[float, float]
    point_index: np.ndarray
    fill_y_px: np.ndarray
    fill_x_px: np.ndarray
    line: HoughLine


def eval_curve(coeffs: np.ndarray, y, y_range_px: tuple[float, float]):
    """x(y) of a row: the polynomial inside the fitted y range, its end tangents outside (no wild extrapolation)."""
    y = np.asarray(y, dtype=float)
    inside = np.clip(y, *y_range_px)
    return np.polyval(coeffs, inside) + (y - inside) * np.polyval(np.polyder(coeffs), inside)


def _untangle(curves, indices, y_px: np.ndarray, *, params: FitParams) -> list[int]:
    """Indices of the rows to keep, left to right: rows cannot cross in the image nor crowd a neighbour, so of
    two that do, the one with fewer points goes."""
    keep = list(np.argsort([np.polyval(c, y_px[-1]) for c in curves]))
    while len(keep) >= 2:
        xs = np.stack([np.polyval(curves[j], y_px) for j in keep], axis=1)
        gaps = np.diff(xs, axis=1)
        # Spacing shrinks towards the horizon, so each gap is judged against the median gap at its own height.
        median_gap = np.median(gaps, axis=1, keepdims=True)
        crowded = (gaps < params.min_spacing_frac * median_gap).any(axis=0)
        bad = crowded | (gaps <= 0).any(axis=0)
        if not bad.any():
            break
        pairs = np.flatnonzero(bad)
        weakest = min(((keep[i], keep[i + 1]) for i in pairs),
                      key=lambda ab: min(len(indices[ab[0]]), len(indices[ab[1]])))
        keep.remove(min(weakest, key=lambda j: len(indices[j])))
    return keep


def _lstsq_poly(y: np.ndarray, x: np.ndarray, w: np.ndarray, degree: int) -> np.ndarray:
    """Weighted least-squares polynomial (np.polyval order) by the normal equations: a few points, so this is
    much cheaper than np.polyfit. y is scaled to about ±1 first, which keeps the equations well conditioned."""
    scale = max(float(np.abs(y).max()), 1.0)
    vander = (y / scale)[:, None] ** np.arange(degree, -1, -1)[None, :]
    weighted = vander * w[:, None]
    coeffs = np.linalg.solve(weighted.T @ vander, weighted.T @ x)
    return coeffs / scale ** np.arange(degree, -1, -1)


def _polyfit(y: np.ndarray, x: np.ndarray, w: np.ndarray, *, params: FitParams) -> np.ndarray:
    """Weighted fit, straight unless the bend term clearly explains the data."""
    n_heights = len(np.unique(y))
    if n_heights < 2:
        return np.array([0.0, float(np.average(x, weights=w))])
    line = _lstsq_poly(y, x, w, 1)
    if params.max_degree < 2 or n_heights < params.min_points_curve:
        return line
    curve = _lstsq_poly(y, x, w, params.max_degree)
    sq_line = float(w @ (np.polyval(line, y) - x) ** 2)
    sq_curve = float(w @ (np.polyval(curve, y) - x) ** 2)
    return curve if sq_curve < params.curve_rms_ratio**2 * sq_line else line


def _robust_fit(y, x, w, *, tol_px: float, params: FitParams):
    """Fit, drop points beyond the outlier threshold, refit. Returns (coeffs, kept mask)."""
    keep = np.ones(len(y), bool)
    coeffs = _polyfit(y, x, w, params=params)
    for _ in range(params.n_passes):
        resid = np.abs(np.polyval(coeffs, y) - x)
        limit = max(tol_px, params.outlier_mad_scale * float(np.median(resid[keep])))
        new_keep = resid <= limit
        if new_keep.sum() < 2 or np.array_equal(new_keep, keep):
            break
        keep = new_keep
        coeffs = _polyfit(y[keep], x[keep], w[keep], params=params)
    return coeffs, keep


def _associate(points: LocalizationPoints, curves: list[np.ndarray], *, width_px: int,
               params: FitParams) -> np.ndarray:
    """Row index of every point (−1: none), at most one point per row and strip (the closest)."""
    xs = np.stack([np.polyval(c, points.y_px) for c in curves], axis=1)  # points × rows
    order = np.argsort(xs, axis=1)
    sorted_x = np.take_along_axis(xs, order, axis=1)
    gaps = np.diff(sorted_x, axis=1)
    # Local spacing at a point: the gap between the rows either side of its nearest row.
    dist = np.abs(sorted_x - points.x_px[:, None])
    nearest = dist.argmin(axis=1)
    big = np.full((len(points), 1), np.inf)
    left_gap = np.concatenate([big, gaps], axis=1)
    right_gap = np.concatenate([gaps, big], axis=1)
    rows = np.arange(len(points))
    spacing = np.minimum(left_gap[rows, nearest], right_gap[rows, nearest])
    tol = np.minimum(params.assoc_spacing_frac * spacing, params.assoc_max_width_frac * width_px)
    best = dist[rows, nearest]
    label = np.where(best <= tol, order[rows, nearest], -1)
    # One point per row and strip: sort by distance and keep the first of each (row, strip) pair.
    by_dist = np.argsort(best, kind="stable")
    key = label[by_dist] * (int(points.strip.max()) + 1) + points.strip[by_dist]
    _, first = np.unique(key, return_index=True)
    single = np.full(len(points), -1)
    chosen = by_dist[first]
    single[chosen] = label[chosen]
    return single


def fill_from_spacing(x_by_strip: np.ndarray) -> np.ndarray:
    """Fill NaN entries of a strips × rows table (rows left to right) from neighbouring rows in the same strip:
    midway between the rows either side, else one spacing beyond the two nearest rows on one side."""
    filled = x_by_strip.copy()
    n_rows = x_by_strip.shape[1]
    for j in range(n_rows):
        gap = np.isnan(x_by_strip[:, j])
        if not gap.any():
            continue
        left = x_by_strip[:, j - 1] if j >= 1 else np.full(len(gap), np.nan)
        right = x_by_strip[:, j + 1] if j + 1 < n_rows else np.full(len(gap), np.nan)
        left2 = 2 * left - x_by_strip[:, j - 2] if j >= 2 else np.full(len(gap), np.nan)
        right2 = 2 * right - x_by_strip[:, j + 2] if j + 2 < n_rows else np.full(len(gap), np.nan)
        guess = np.where(np.isnan(left) | np.isnan(right), np.nan, (left + right) / 2)
        guess = np.where(np.isnan(guess), left2, guess)
        guess = np.where(np.isnan(guess), right2, guess)
        filled[gap, j] = guess[gap]
    return filled


def fit_rows(points: LocalizationPoints, lines: list[HoughLine], *, n_strips: int, width_px: int,
             params: FitParams) -> list[RowCurve]:
    """Curves through the points seeded by the Hough lines, ordered left to right at the image bottom."""
    if not lines:
        return []
    min_points = max(2, int(np.ceil(params.min_points_strip_frac * n_strips)))
    tol_px = params.outlier_width_frac * width_px
    curves = [np.array([np.cos(l.theta_rad) / np.sin(l.theta_rad), l.rho_px / np.sin(l.theta_rad)]) for l in lines]
    seeds = list(lines)
    ones = np.ones(len(points))
    for _ in range(params.n_passes):
        label = _associate(points, curves, width_px=width_px, params=params)
        kept_curves, kept_seeds, kept_index = [], [], []
        for j, coeffs in enumerate(curves):
            idx = np.flatnonzero(label == j)
            if len(idx) < min_points:
                continue
            coeffs, keep = _robust_fit(points.y_px[idx], points.x_px[idx], ones[idx], tol_px=tol_px, params=params)
            if keep.sum() < min_points:
                continue
            kept_curves.append(coeffs)
            kept_seeds.append(seeds[j])
            kept_index.append(idx[keep])
        curves, seeds = kept_curves, kept_seeds
        if not curves:
            return []
    strip_y = np.unique(points.y_px)
    keep = _untangle(curves, kept_index, strip_y, params=params)
    return _fill_gaps(points, [curves[j] for j in keep], [seeds[j] for j in keep],
                      [kept_index[j] for j in keep], n_strips=n_strips, tol_px=tol_px, params=params)


def _fill_gaps(points, curves, seeds, indices, *, n_strips, tol_px, params) -> list[RowCurve]:
    """Refit every row that misses strips, with gap points placed from its neighbours' spacing."""
    n_rows = len(curves)
    strip_y = np.full(n_strips, np.nan)
    strip_y[points.strip] = points.y_px
    table = np.full((n_strips, n_rows), np.nan)
    for j, idx in enumerate(indices):
        table[points.strip[idx], j] = points.x_px[idx]
    filled = fill_from_spacing(table)
    rows = []
    for j, idx in enumerate(indices):
        gap = np.isnan(table[:, j]) & ~np.isnan(filled[:, j]) & ~np.isnan(strip_y)
        fy, fx = strip_y[gap], filled[gap, j]
        coeffs = curves[j]
        if gap.any():
            y = np.concatenate([points.y_px[idx], fy])
            x = np.concatenate([points.x_px[idx], fx])
            w = np.concatenate([np.ones(len(idx)), np.full(len(fy), params.fill_weight)])
            coeffs = _polyfit(y, x, w, params=params)
        y_all = np.concatenate([points.y_px[idx], fy])
        rows.append(RowCurve(coeffs, (float(y_all.min()), float(y_all.max())), idx, fy, fx, seeds[j]))
    return rows
