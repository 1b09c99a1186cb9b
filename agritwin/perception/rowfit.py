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
    """x(y) of a row: the polynomial inside the fitted y range, its end tangents outside (no wild extrapolation).
    Value and slope by one Horner pass (np.polyval + np.polyder cost more than the arithmetic)."""
    lo, hi = y_range_px
    # np.ndim costs more than the arithmetic on the many scalar calls; lists and tuples are arrays.
    if isinstance(y, np.ndarray):
        scalar = y.ndim == 0
    else:
        scalar = not isinstance(y, (list, tuple))
    if scalar:
        yf = float(y)
        inside = min(max(yf, lo), hi)
    else:
        yf = np.asarray(y, dtype=float)
        inside = np.clip(yf, lo, hi)
    value, slope = 0.0, 0.0
    for c in coeffs:
        slope = slope * inside + value
        value = value * inside + float(c)
    return value + (yf - inside) * slope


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


def _vander(y_px: np.ndarray, degree: int) -> tuple[np.ndarray, float]:
    """Vandermonde matrix (points × degree+1, np.polyval order) of y scaled to about ±1 (well-conditioned normal
    equations), and the scale."""
    scale = max(float(np.abs(y_px).max()), 1.0) if len(y_px) else 1.0
    return (y_px / scale)[:, None] ** np.arange(degree, -1, -1)[None, :], scale


def _solve_batch(vander: np.ndarray, x: np.ndarray, weight: np.ndarray, *, params: FitParams) -> np.ndarray:
    """Weighted least-squares polynomials of every row at once (rows × degree+1, scaled y, np.polyval order).

    weight is points × rows (0: not the row's point). All rows' normal equations are built in one einsum and
    solved in one batched np.linalg.solve; each row is straight unless its bend term shrinks the straight fit's
    squared residual below curve_rms_ratio² (and it has min_points_curve heights); a row seen at one height only
    is a vertical line through its weighted mean."""
    n_coef = vander.shape[1]
    n_rows = weight.shape[1]
    normal = np.einsum("pr,pi,pj->rij", weight, vander, vander)
    rhs = np.einsum("pr,pi,p->ri", weight, vander, x)
    n_heights = np.count_nonzero(weight > 0, axis=0)
    eye = np.eye(n_coef)
    out = np.zeros((n_rows, n_coef))
    # Straight fits: the last two columns (y¹, y⁰). Rows with fewer than two heights get a ridge, then a constant.
    lin = normal[:, -2:, -2:] + (n_heights < 2)[:, None, None] * eye[:2, :2]
    out[:, -2:] = np.linalg.solve(lin, rhs[:, -2:, None])[..., 0]
    total_w = weight.sum(axis=0)
    flat = n_heights < 2
    if flat.any():
        out[flat, -2] = 0.0
        out[flat, -1] = rhs[flat, -1] / np.maximum(total_w[flat], 1e-12)
    if n_coef > 2:
        bend = n_heights >= max(params.min_points_curve, n_coef)
        if bend.any():
            curve = np.zeros((n_rows, n_coef))
            full = normal + (~bend)[:, None, None] * eye
            curve = np.linalg.solve(full, rhs[..., None])[..., 0]
            res_line = vander @ out.T - x[:, None]
            res_curve = vander @ curve.T - x[:, None]
            sq_line = np.einsum("pr,pr->r", weight, res_line**2)
            sq_curve = np.einsum("pr,pr->r", weight, res_curve**2)
            better = bend & (sq_curve < params.curve_rms_ratio**2 * sq_line)
            out[better] = curve[better]
    return out


def _robust_batch(vander, x, member, *, tol_px: float, params: FitParams):
    """Fit every row through its member points (points × rows, bool), drop points beyond the outlier threshold
    max(tol_px, outlier_mad_scale · median residual) and refit, all rows at once. Returns (coeffs, kept)."""
    keep = member.copy()
    coeffs = _solve_batch(vander, x, keep.astype(float), params=params)
    active = np.ones(member.shape[1], bool)
    for _ in range(params.n_passes):
        resid = np.abs(vander @ coeffs.T - x[:, None])
        limit = np.maximum(tol_px, params.outlier_mad_scale * _masked_median(resid, keep))
        new_keep = member & (resid <= limit[None, :])
        changed = active & (new_keep.sum(axis=0) >= 2) & (new_keep != keep).any(axis=0)
        if not changed.any():
            break
        active = changed
        keep[:, changed] = new_keep[:, changed]
        refit = _solve_batch(vander, x, keep.astype(float), params=params)
        coeffs[changed] = refit[changed]
    return coeffs, keep


def _masked_median(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Median of each column of values over its masked entries (0 for an empty column), by one sort."""
    ordered = np.sort(np.where(mask, values, np.inf), axis=0)
    n = mask.sum(axis=0)
    cols = np.arange(values.shape[1])
    lo = ordered[np.maximum((n - 1) // 2, 0), cols]
    hi = ordered[np.maximum(n // 2, 0), cols]
    return np.where(n > 0, 0.5 * (lo + hi), 0.0)


def _unscale(coeffs: np.ndarray, scale: float) -> np.ndarray:
    """Coefficients in scaled y back to pixels, trailing to a straight 2-vector when the bend term is zero."""
    c = coeffs / scale ** np.arange(len(coeffs) - 1, -1, -1)
    nz = np.flatnonzero(c[:-2] != 0)
    return c[nz[0]:] if len(nz) else c[-2:]


def _associate(points: LocalizationPoints, xs: np.ndarray, *, width_px: int, params: FitParams) -> np.ndarray:
    """Row index of every point (−1: none), at most one point per row and strip (the closest); xs (points × rows)
    holds every row's column at every point's height."""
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
    """Curves through the points seeded by the Hough lines, ordered left to right at the image bottom.
    All rows are fitted together (one batched solve per round), no per-row Python loop."""
    if not lines or len(points) == 0:
        return []
    min_points = max(2, int(np.ceil(params.min_points_strip_frac * n_strips)))
    tol_px = params.outlier_width_frac * width_px
    vander, scale = _vander(points.y_px, max(1, params.max_degree))
    n_coef = vander.shape[1]
    theta = np.array([l.theta_rad for l in lines])
    rho = np.array([l.rho_px for l in lines])
    coeffs = np.zeros((len(lines), n_coef))
    coeffs[:, -2] = np.cos(theta) / np.sin(theta) * scale
    coeffs[:, -1] = rho / np.sin(theta)
    seeds = np.arange(len(lines))
    rows_idx = np.arange(len(points))
    keep = None
    for _ in range(params.n_passes):
        label = _associate(points, vander @ coeffs.T, width_px=width_px, params=params)
        member = label[:, None] == np.arange(len(coeffs))[None, :]
        enough = member.sum(axis=0) >= min_points
        coeffs, seeds, member = coeffs[enough], seeds[enough], member[:, enough]
        if not len(coeffs):
            return []
        coeffs, keep = _robust_batch(vander, points.x_px, member, tol_px=tol_px, params=params)
        enough = keep.sum(axis=0) >= min_points
        coeffs, seeds, keep = coeffs[enough], seeds[enough], keep[:, enough]
        if not len(coeffs):
            return []
    curves = [_unscale(c, scale) for c in coeffs]
    indices = [rows_idx[keep[:, j]] for j in range(keep.shape[1])]
    strip_y = np.unique(points.y_px)
    order = _untangle(curves, indices, strip_y, params=params)
    return _fill_gaps(points, vander, scale, coeffs[order], [lines[seeds[j]] for j in order],
                      [indices[j] for j in order], n_strips=n_strips, params=params)


def _fill_gaps(points, vander, scale, coeffs, seeds, indices, *, n_strips, params) -> list[RowCurve]:
    """Refit (all at once) every row that misses strips, with gap points placed from its neighbours' spacing."""
    n_rows = len(indices)
    strip_y = np.full(n_strips, np.nan)
    strip_y[points.strip] = points.y_px
    table = np.full((n_strips, n_rows), np.nan)
    for j, idx in enumerate(indices):
        table[points.strip[idx], j] = points.x_px[idx]
    filled = fill_from_spacing(table)
    gap = np.isnan(table) & ~np.isnan(filled) & ~np.isnan(strip_y)[:, None]
    has_gap = gap.any(axis=0)
    if has_gap.any():
        # Gap points are extra rows of the same least-squares system: their own Vandermonde rows, fill_weight each.
        g_strip, g_row = np.nonzero(gap)
        fy = strip_y[g_strip]
        fill_v = (fy / scale)[:, None] ** np.arange(vander.shape[1] - 1, -1, -1)[None, :]
        n_pts = len(points)
        weight = np.zeros((n_pts + len(fy), n_rows))
        for j, idx in enumerate(indices):
            weight[idx, j] = 1.0
        weight[n_pts + np.arange(len(fy)), g_row] = params.fill_weight
        refit = _solve_batch(np.vstack([vander, fill_v]), np.concatenate([points.x_px, filled[g_strip, g_row]]),
                             weight, params=params)
        coeffs = np.where(has_gap[:, None], refit, coeffs)
    rows = []
    for j, idx in enumerate(indices):
        fy, fx = strip_y[gap[:, j]], filled[gap[:, j], j]
        y_all = np.concatenate([points.y_px[idx], fy])
        rows.append(RowCurve(_unscale(coeffs[j], scale), (float(y_all.min()), float(y_all.max())), idx, fy, fx,
                             seeds[j]))
    return rows
