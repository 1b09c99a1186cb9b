"""Beyond the paper: all rows at once as one perspective grid, from the regular spacing of crop rows.

Parallel rows on flat ground cross each image row at equal spacing, and that spacing shrinks linearly towards
the horizon. So row k is x_k(y) = c(y) + k·d(y) with d(y) = d_b + g·y' and c(y) = c_b + t·y' + q·y'² (+ k·q_k·y'²
for curved rows seen in perspective), y' = y − y_bottom. Given which row each localization point belongs to, that
is linear least squares in (c_b, t, q, d_b, g, q_k); given the grid, each point's row is the nearest k. Alternating
the two (starting from the Hough rows) fits every row with the support of all the others, skips weeds between
rows, and fills rows that are missing in some strips or in the whole frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agritwin.perception.strips import LocalizationPoints


@dataclass(frozen=True)
class GridParams:
    enabled: bool = True
    n_strips: int = 20  # strips for the grid's own localization points
    inlier_fracs: tuple[float, ...] = (0.35, 0.3, 0.25, 0.2, 0.2)  # of the local spacing, one per iteration
    min_spacing_px: float = 4.0
    min_inliers: int = 6
    curvature_ridge: float = 1e3  # pulls the quadratic terms to 0 unless the points demand them
    min_rows_to_start: int = 2
    samples_per_row: int = 8
    own_fit_min_points: int = 4
    min_row_points: int = 2  # a row outside the others needs this many points of its own to be reported
    own_fit_prior_weight: float = 0.3
    shear_starts: int = 0  # also start with the rows re-paired by ±1..n spacings between bottom and top
    profile_band_frac: float = 0.25  # band height (of the image) for spacing from the column profile
    profile_min_lag_frac: float = 0.04  # smallest row spacing considered, of the image width


@dataclass(frozen=True)
class RowGrid:
    coeffs: np.ndarray  # c_b, t, q, d_b, g, q_k
    y_bottom_px: float
    y_top_px: float  # highest image row with support (the fit is trusted below it)
    point_k: np.ndarray  # row index of every localization point (NaN: outlier)

    def x(self, k, y):
        c_b, t, q, d_b, g, q_k = self.coeffs
        yp = np.asarray(y, dtype=float) - self.y_bottom_px
        return c_b + t * yp + q * yp**2 + k * (d_b + g * yp + q_k * yp**2)

    def spacing(self, y):
        c_b, t, q, d_b, g, q_k = self.coeffs
        yp = np.asarray(y, dtype=float) - self.y_bottom_px
        return d_b + g * yp

    def poly(self, k: int) -> np.ndarray:
        """x_k(y) as numpy polyval coefficients in y (highest power first)."""
        c_b, t, q, d_b, g, q_k = self.coeffs
        a2, a1, a0 = q + k * q_k, t + k * g, c_b + k * d_b
        y0 = self.y_bottom_px
        # a2 (y - y0)² + a1 (y - y0) + a0
        return np.array([a2, a1 - 2 * a2 * y0, a2 * y0**2 - a1 * y0 + a0])


def _design(yp: np.ndarray, k: np.ndarray) -> np.ndarray:
    return np.stack([np.ones_like(yp), yp, yp**2, k, k * yp, k * yp**2], axis=1)


def _solve(a: np.ndarray, x: np.ndarray, ridge: float, scale: float) -> np.ndarray:
    # Ridge only on the quadratic terms, in units where y' is in image heights so the penalty is scale-free.
    s = np.array([1.0, scale, scale**2, 1.0, scale, scale**2])
    a_s = a / s
    reg = np.diag([0.0, 0.0, ridge, 0.0, 0.0, ridge])
    sol = np.linalg.solve(a_s.T @ a_s + reg + 1e-9 * np.eye(6), a_s.T @ x)
    return sol / s


def initial_assignment(row_x_bottom: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Row indices k of rows seen at the bottom (sorted x), allowing for missing rows between them."""
    xs = np.sort(row_x_bottom)
    gaps = np.diff(xs)
    if len(gaps) == 0 or np.all(gaps <= 0):
        return None
    # The smallest gap that is not a near-duplicate is one spacing; larger gaps are whole multiples of it.
    d = float(np.median(gaps))
    single = gaps[gaps < 1.5 * d]
    if len(single):
        d = float(np.median(single))
    k = np.concatenate([[0.0], np.cumsum(np.maximum(1.0, np.round(gaps / d)))])
    return k, d


def spacing_from_profile(mask: np.ndarray, y0: int, y1: int, *, params: GridParams) -> float | None:
    """Row spacing (px) in image rows y0..y1 from the autocorrelation of the vegetation's column profile."""
    prof = mask[y0:y1].sum(axis=0).astype(np.float64)
    prof -= prof.mean()
    if not np.any(prof):
        return None
    n = len(prof)
    ac = np.fft.irfft(np.abs(np.fft.rfft(prof, 2 * n)) ** 2)[:n]
    lo = max(2, int(params.profile_min_lag_frac * n))
    if lo >= n // 2:
        return None
    seg = ac[lo:n // 2]
    # First local maximum past the smallest lag: the fundamental, not a multiple.
    peaks = np.nonzero((seg[1:-1] > seg[:-2]) & (seg[1:-1] >= seg[2:]) & (seg[1:-1] > 0))[0]
    if len(peaks) == 0:
        return None
    best = peaks[np.argmax(seg[peaks + 1])]
    return float(lo + best + 1)


def _starts_from_rows(row_polys, row_ranges, y_b: float, params: GridParams):
    order = np.argsort([np.polyval(pl, y_b) for pl in row_polys])
    start = initial_assignment(np.array([np.polyval(row_polys[i], y_b) for i in order]))
    if start is None:
        return None
    ks, _ = start
    ys, xs, kk = [], [], []
    for k, i in zip(ks, order):
        lo, hi = row_ranges[i]
        y = np.linspace(lo, hi, params.samples_per_row)
        ys.append(y)
        xs.append(np.polyval(row_polys[i], y))
        kk.append(np.full(len(y), k))
    return np.concatenate(ys), np.concatenate(xs), np.concatenate(kk)


def _start_from_one_row(row_poly, row_range, mask: np.ndarray, y_b: float, params: GridParams) -> np.ndarray | None:
    """Grid coefficients from one row and the spacing of the vegetation's column profile in two bands."""
    h = mask.shape[0]
    band = max(2, int(params.profile_band_frac * h))
    d_b = spacing_from_profile(mask, h - band, h, params=params)
    d_m = spacing_from_profile(mask, h - 2 * band, h - band, params=params)
    if d_b is None:
        return None
    y_mid_b, y_mid_m = h - band / 2, h - 1.5 * band
    g = (d_b - d_m) / (y_mid_b - y_mid_m) if d_m is not None else 0.0
    x_b = float(np.polyval(row_poly, y_b))
    lo, hi = row_range
    t = (np.polyval(row_poly, hi) - np.polyval(row_poly, lo)) / max(hi - lo, 1e-9)
    d_at_b = d_b + g * (y_b - y_mid_b)
    return np.array([x_b, t, 0.0, d_at_b, g, 0.0])


def fit_row_grid(points: LocalizationPoints, row_polys: list[np.ndarray], row_ranges: list[tuple[float, float]], *,
                 height_px: int, mask: np.ndarray | None = None, params: GridParams = GridParams()) -> RowGrid | None:
    """The grid through the localization points, started from the fitted rows (polynomials in y); with a single
    row, the spacing comes from the mask's column profile. Several starts, the best supported grid wins."""
    if not row_polys or len(points) < params.min_inliers:
        return None
    y_b = float(height_px - 1)
    scale = float(height_px)
    if len(row_polys) >= params.min_rows_to_start:
        samples = _starts_from_rows(row_polys, row_ranges, y_b, params)
        if samples is None:
            return None
        y, x, k = samples
        coeffs0 = _solve(_design(y - y_b, k), x, params.curvature_ridge, scale)
    elif mask is not None:
        coeffs0 = _start_from_one_row(row_polys[0], row_ranges[0], mask, y_b, params)
        if coeffs0 is None:
            return None
    else:
        return None
    best, best_support = None, -1.0
    y_top = float(points.y_px.min())
    for j in range(-params.shear_starts, params.shear_starts + 1):
        c = coeffs0.copy()
        # Re-pair rows by j spacings between the bottom and the top of the points: the one ambiguity of the grid.
        d_top = c[3] + c[4] * (y_top - y_b)
        if abs(y_top - y_b) > 1e-9:
            c[1] += j * d_top / (y_top - y_b)
        fit = _icp(points, c, y_b, scale, params)
        if fit is not None and fit[1] > best_support:
            best, best_support = fit
    return best


def _icp(points: LocalizationPoints, coeffs: np.ndarray, y_b: float, scale: float,
         params: GridParams) -> tuple[RowGrid, float] | None:
    grid = RowGrid(coeffs, y_b, 0.0, np.full(len(points), np.nan))
    px, py = points.x_px, points.y_px
    support = 0.0
    for frac in params.inlier_fracs:
        d = grid.spacing(py)
        valid = d > params.min_spacing_px
        base = grid.x(0, py)
        kp = np.round((px - base) / np.where(valid, d, 1.0))
        resid = px - (base + kp * d)
        inl = valid & (np.abs(resid) < frac * np.abs(d))
        if inl.sum() < params.min_inliers:
            return None
        coeffs = _solve(_design(py[inl] - y_b, kp[inl]), px[inl], params.curvature_ridge, scale)
        grid = RowGrid(coeffs, y_b, float(py[inl].min()), np.where(inl, kp, np.nan))
        support = float(np.sum(1.0 - (resid[inl] / (frac * np.abs(d[inl]))) ** 2))
    return grid, support
