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

from agritwin.perception.lattice import LatticeParams, choose_lattice
from agritwin.perception.row_seeds import StraightRows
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
    prior_samples: int = 5  # heights at which the grid row is a prior for a row's own fit
    own_fit_max_dev_frac: float = 0.5  # an own fit may leave the grid's row by this much of the spacing
    profile_band_frac: float = 0.25  # band height (of the image) for spacing from the column profile
    profile_min_lag_frac: float = 0.04  # smallest row spacing considered, of the image width
    lattice: LatticeParams = LatticeParams()  # which multiple of the start's spacing the grid uses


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

    def polys(self, ks: np.ndarray) -> np.ndarray:
        """x_k(y) of rows ks as numpy polyval coefficients in y (rows × 3, highest power first)."""
        c_b, t, q, d_b, g, q_k = self.coeffs
        ks = np.asarray(ks, dtype=float)
        a2, a1, a0 = q + ks * q_k, t + ks * g, c_b + ks * d_b
        y0 = self.y_bottom_px
        # a2 (y - y0)² + a1 (y - y0) + a0
        return np.stack([a2, a1 - 2 * a2 * y0, a2 * y0**2 - a1 * y0 + a0], axis=1)


def own_fits(grid: RowGrid, points: LocalizationPoints, ks: np.ndarray, *, params: "GridParams") -> np.ndarray:
    """Rows ks of the grid (rows × 3 polyval coefficients), each row with at least own_fit_min_points points
    refitted as a quadratic through its own points, pulled towards the grid's row where the points are few.

    Lens distortion bends outer rows away from the ideal grid: such a row keeps the grid's assignment and outlier
    rejection but follows its own points. The prior is the grid row sampled at five heights over the row's points,
    weighted own_fit_prior_weight each, so that a handful of points already dominate it. All rows in one batched
    solve of their 3×3 normal equations, built from per-row sums (bincount)."""
    prior = grid.polys(ks)
    finite = np.isfinite(grid.point_k)
    label = np.full(len(points), -1, np.intp)
    label[finite] = grid.point_k[finite].astype(np.intp) - int(ks[0])  # ks: consecutive, ascending
    mine = (label >= 0) & (label < len(ks))
    lab, y, x = label[mine], points.y_px[mine], points.x_px[mine]
    n_rows = len(ks)
    counts = np.bincount(lab, minlength=n_rows)
    y_lo = np.full(n_rows, np.inf)
    y_hi = np.full(n_rows, -np.inf)
    np.minimum.at(y_lo, lab, y)
    np.maximum.at(y_hi, lab, y)
    own = (counts >= params.own_fit_min_points) & (y_hi > y_lo)
    if not own.any():
        return prior
    scale = max(float(np.abs(points.y_px).max()), 1.0)
    ys = y / scale
    # Sums of y^0..y^4 and x·y^0..2 per row: the normal equations of the own points.
    pw = ys[:, None] ** np.arange(5)[None, :]
    s_y = np.stack([np.bincount(lab, pw[:, j], n_rows) for j in range(5)], axis=1)
    s_xy = np.stack([np.bincount(lab, x * pw[:, j], n_rows) for j in range(3)], axis=1)
    t = np.linspace(0.0, 1.0, params.prior_samples)[None, :]
    yp = (y_lo[own, None] + (y_hi - y_lo)[own, None] * t)  # own rows × samples
    xp = prior[own, 0, None] * yp**2 + prior[own, 1, None] * yp + prior[own, 2, None]
    ppw = (yp / scale)[..., None] ** np.arange(5)
    w2 = params.own_fit_prior_weight**2
    s_y_own = s_y[own] + w2 * ppw.sum(axis=1)
    s_xy_own = s_xy[own] + w2 * (xp[..., None] * ppw[..., :3]).sum(axis=1)
    # Normal matrix in the powers (y², y, 1): entry (i, j) is the sum of y^(4 − i − j).
    power = 4 - np.arange(3)[:, None] - np.arange(3)[None, :]
    normal = s_y_own[:, power]
    rhs = s_xy_own[:, ::-1]
    sol = np.linalg.solve(normal, rhs[..., None])[..., 0]
    fitted = sol / np.array([scale**2, scale, 1.0])
    # Own points in one part of the frame let a quadratic swing wildly elsewhere: a fit that leaves the grid's
    # row by more than own_fit_max_dev_frac of the spacing anywhere between the grid's top and bottom is dropped.
    y_chk = np.linspace(grid.y_top_px, grid.y_bottom_px, params.prior_samples)
    powers = y_chk[None, :] ** np.arange(2, -1, -1)[:, None]  # 3 × heights
    dev = np.abs((fitted - prior[own]) @ powers)
    ok = (dev <= params.own_fit_max_dev_frac * np.abs(grid.spacing(y_chk))[None, :]).all(axis=1)
    out = prior.copy()
    out[np.flatnonzero(own)[ok]] = fitted[ok]
    return out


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


def _starts_from_rows(seeds: StraightRows, y_b: float, params: GridParams):
    """Samples (y, x, k) along the seed rows, k their grid indices from the spacing at the bottom."""
    x_b = seeds.slope * y_b + seeds.intercept
    order = np.argsort(x_b, kind="stable")
    start = initial_assignment(x_b[order])
    if start is None:
        return None
    ks, _ = start
    t = np.linspace(0.0, 1.0, params.samples_per_row)[None, :]
    lo, hi = seeds.y_top_px[order, None], seeds.y_bottom_px[order, None]
    y = lo + (hi - lo) * t
    x = seeds.slope[order, None] * y + seeds.intercept[order, None]
    return y.ravel(), x.ravel(), np.repeat(ks, params.samples_per_row)


def _start_from_one_row(seeds: StraightRows, mask: np.ndarray, y_b: float, params: GridParams) -> np.ndarray | None:
    """Grid coefficients from one row and the spacing of the vegetation's column profile in two bands."""
    h = mask.shape[0]
    band = max(2, int(params.profile_band_frac * h))
    d_b = spacing_from_profile(mask, h - band, h, params=params)
    d_m = spacing_from_profile(mask, h - 2 * band, h - band, params=params)
    if d_b is None:
        return None
    y_mid_b, y_mid_m = h - band / 2, h - 1.5 * band
    g = (d_b - d_m) / (y_mid_b - y_mid_m) if d_m is not None else 0.0
    x_b = float(seeds.slope[0] * y_b + seeds.intercept[0])
    # The grid's t is dx/dy' with y' growing downwards, as the seed's slope.
    d_at_b = d_b + g * (y_b - y_mid_b)
    return np.array([x_b, float(seeds.slope[0]), 0.0, d_at_b, g, 0.0])


def fit_row_grid(points: LocalizationPoints, seeds: StraightRows, *, height_px: int, mask: np.ndarray | None = None,
                 params: GridParams = GridParams()) -> RowGrid | None:
    """The grid through the localization points, started from the straight seed rows; with a single row, the
    spacing comes from the mask's column profile. The lattice's spacing multiple is checked on the mask first."""
    if not len(seeds) or len(points) < params.min_inliers:
        return None
    y_b = float(height_px - 1)
    scale = float(height_px)
    if len(seeds) >= params.min_rows_to_start:
        samples = _starts_from_rows(seeds, y_b, params)
        if samples is None:
            return None
        y, x, k = samples
        coeffs0 = _solve(_design(y - y_b, k), x, params.curvature_ridge, scale)
    elif mask is not None:
        coeffs0 = _start_from_one_row(seeds, mask, y_b, params)
        if coeffs0 is None:
            return None
    else:
        return None
    y_top = float(points.y_px.min())
    if params.lattice.enabled and mask is not None:
        coeffs0 = choose_lattice(mask, coeffs0, y_bottom_px=y_b, y_top_px=y_top, params=params.lattice)
    fit = _icp(points, coeffs0, y_b, scale, params)
    return None if fit is None else fit[0]


def _icp(points: LocalizationPoints, coeffs: np.ndarray, y_b: float, scale: float,
         params: GridParams) -> tuple[RowGrid, float] | None:
    px = points.x_px
    yp = points.y_px - y_b
    # Powers of y' (scaled to image heights, as the ridge expects) are the same in every round.
    base = np.stack([np.ones_like(yp), yp / scale, (yp / scale) ** 2], axis=1)
    unscale = np.array([1.0, scale, scale**2, 1.0, scale, scale**2])
    reg = np.diag([0.0, 0.0, params.curvature_ridge, 0.0, 0.0, params.curvature_ridge]) + 1e-9 * np.eye(6)
    c_s = coeffs * unscale  # coefficients in scaled units
    support, inl, kp = 0.0, None, None
    for frac in params.inlier_fracs:
        c0 = base @ c_s[:3]
        d = base[:, :2] @ c_s[3:5]  # spacing: linear in y'
        valid = d > params.min_spacing_px
        kp = np.round((px - c0) / np.where(valid, d, 1.0))
        resid = px - c0 - kp * d
        inl = valid & (np.abs(resid) < frac * np.abs(d))
        if inl.sum() < params.min_inliers:
            return None
        a = np.concatenate([base[inl], kp[inl, None] * base[inl]], axis=1)
        c_s = np.linalg.solve(a.T @ a + reg, a.T @ px[inl])
        support = float(np.sum(1.0 - (resid[inl] / (frac * np.abs(d[inl]))) ** 2))
    grid = RowGrid(c_s / unscale, y_b, float(points.y_px[inl].min()), np.where(inl, kp, np.nan))
    return grid, support
