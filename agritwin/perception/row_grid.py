"""Beyond the paper: all rows at once as one perspective grid, from the regular spacing of crop rows.

Parallel rows on flat ground cross each image row at equal spacing, and that spacing shrinks linearly towards
the horizon. So row k is x_k(y) = c(y) + k·d(y) with d(y) = d_b + g·y' and c(y) = c_b + t·y' + q·y'² (+ k·q_k·y'²
for curved rows seen in perspective), y' = y − y_bottom. Given which row each localization point belongs to, that
is linear least squares in (c_b, t, q, d_b, g, q_k); given the grid, each point's row is the nearest k. Alternating
the two (starting from the Hough rows) fits every row with the support of all the others, skips weeds between
rows, and fills rows that are missing in some strips or in the whole frame.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit

from agritwin.perception.lattice import LatticeParams, choose_lattice, lattice_contrasts, sample_rows
from agritwin.perception.row_seeds import StraightRows
from agritwin.perception.small_kernels import median_of_sorted, solve_in_place, sorted_copy, stable_argsort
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
    # Also start from the column profile's spacing through the seed rows when the grid refined from the seeds holds
    # less contrast than this (0–1; −inf: never, +inf: always).
    profile_below_contrast: float = 0.2
    start_dup_frac: float = 0.15  # of the spacing: starts this close in spacing and phase are one lattice
    seed_start_gain: float = 0.015  # contrast (0–1) a profile start must gain over the seeds' start to replace it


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


@njit(cache=True, nogil=True)
def _own_fits_kernel(coeffs, y_b, y_top, point_k, px, py, ks, min_points, prior_weight, unit_steps, max_dev_frac):
    """The grid's row polynomials (rows × 3), each replaced by its own points' quadratic (the grid
    row sampled at unit_steps over the row's points as a prior) where that stays near the grid row: lens distortion
    bends outer rows away from the ideal grid, and such a row keeps the grid's assignment but follows its points."""
    c_b, t, q, d_b, g, q_k = coeffs[0], coeffs[1], coeffs[2], coeffs[3], coeffs[4], coeffs[5]
    n_rows = len(ks)
    out = np.empty((n_rows, 3))
    for r in range(n_rows):
        a2, a1, a0 = q + ks[r] * q_k, t + ks[r] * g, c_b + ks[r] * d_b
        # a2 (y - y_b)² + a1 (y - y_b) + a0
        out[r, 0], out[r, 1], out[r, 2] = a2, a1 - 2 * a2 * y_b, a2 * y_b**2 - a1 * y_b + a0
    scale = 1.0
    for i in range(len(py)):
        scale = max(scale, abs(py[i]))
    # Per row: how many own points, their height range, and the normal equations' sums of y^0..4 and x·y^0..2
    # (y in units of scale, for conditioning).
    sums = np.zeros((n_rows, 8))
    y_lo, y_hi = np.full(n_rows, np.inf), np.full(n_rows, -np.inf)
    for i in range(len(py)):
        if not np.isfinite(point_k[i]):
            continue
        r = int(point_k[i] - ks[0])
        if r < 0 or r >= n_rows:
            continue
        y_lo[r], y_hi[r] = min(y_lo[r], py[i]), max(y_hi[r], py[i])
        _add_powers(sums[r], py[i] / scale, px[i], 1.0)
    n_chk = len(unit_steps)
    w2 = prior_weight**2
    normal = np.empty((3, 3))
    rhs = np.empty(3)
    for r in range(n_rows):
        if not (sums[r, 0] >= min_points and y_hi[r] > y_lo[r]):
            continue
        for j in range(n_chk):
            yp = y_lo[r] + (y_hi[r] - y_lo[r]) * unit_steps[j]
            xp = out[r, 0] * yp**2 + out[r, 1] * yp + out[r, 2]
            _add_powers(sums[r], yp / scale, xp, w2)
        # Normal matrix in the powers (y², y, 1): entry (i, j) is the sum of y^(4 − i − j).
        for i in range(3):
            rhs[i] = sums[r, 7 - i]
            for j in range(3):
                normal[i, j] = sums[r, 4 - i - j]
        solve_in_place(normal, rhs)
        fitted = (rhs[0] / scale**2, rhs[1] / scale, rhs[2])
        # Own points in one part of the frame let a quadratic swing wildly elsewhere: a fit that leaves the grid's
        # row by more than max_dev_frac of the spacing anywhere between the grid's top and bottom is dropped.
        ok = True
        for j in range(n_chk):
            y = y_top + (y_b - y_top) * unit_steps[j]
            dev = (fitted[0] - out[r, 0]) * y**2 + (fitted[1] - out[r, 1]) * y + (fitted[2] - out[r, 2])
            ok &= abs(dev) <= max_dev_frac * abs(d_b + g * (y - y_b))
        if ok:
            out[r, 0], out[r, 1], out[r, 2] = fitted
    return out


@njit(cache=True, nogil=True)
def _add_powers(sums, y, x, w):
    """sums[0..4] += w·y^0..4, sums[5..7] += w·x·y^0..2."""
    yp = w
    for p in range(5):
        sums[p] += yp
        if p < 3:
            sums[5 + p] += x * yp
        yp *= y


@functools.lru_cache(maxsize=8)
def _unit_steps(n: int) -> np.ndarray:
    """n evenly spaced fractions 0 … 1 (read-only, shared between frames)."""
    out = np.linspace(0.0, 1.0, n)
    out.flags.writeable = False
    return out


def _profile_spacings(profiles: np.ndarray, *, params: GridParams) -> list[float | None]:
    """Row spacing (px) of every column profile (bands × width) from its autocorrelation, all bands at once."""
    prof = profiles.astype(np.float64)
    prof -= prof.mean(axis=1, keepdims=True)
    n = prof.shape[1]
    ac = np.fft.irfft(np.abs(np.fft.rfft(prof, 2 * n, axis=1)) ** 2, axis=1)[:, :n]
    lo = max(2, int(params.profile_min_lag_frac * n))
    if lo >= n // 2:
        return [None] * len(prof)
    seg = ac[:, lo:n // 2]
    # First local maximum past the smallest lag: the fundamental, not a multiple.
    is_peak = (seg[:, 1:-1] > seg[:, :-2]) & (seg[:, 1:-1] >= seg[:, 2:]) & (seg[:, 1:-1] > 0)
    height = np.where(is_peak, seg[:, 1:-1], -np.inf)
    best = height.argmax(axis=1)
    flat = ~prof.any(axis=1) | ~is_peak.any(axis=1)
    return [None if flat[i] else float(lo + best[i] + 1) for i in range(len(prof))]


@njit(cache=True, nogil=True)
def _seed_start_kernel(slope, intercept, y_top, y_bottom, y_b, scale, unit_steps, reg):
    """The grid through samples along the seed rows (their k from the spacing at the bottom, as
    initial_assignment), by least squares with the ridge of the alternating fit. (False, ·) when the seeds give
    no spacing."""
    x_b = slope * y_b + intercept
    order = stable_argsort(x_b)
    xs = x_b[order]
    gaps = xs[1:] - xs[:-1]
    if len(gaps) == 0 or not (gaps > 0).any():
        return False, np.zeros(6)
    # The smallest gap that is not a near-duplicate is one spacing; larger gaps are whole multiples of it.
    ordered = sorted_copy(gaps)
    d = median_of_sorted(ordered)
    n_single = 0
    while n_single < len(ordered) and ordered[n_single] < 1.5 * d:
        n_single += 1
    if n_single:
        d = median_of_sorted(ordered[:n_single])
    # Normal equations of the scaled design (1, y', y'², k, k·y', k·y'²), y' = (y − y_b) / scale.
    normal = reg.copy()
    rhs = np.zeros(6)
    row = np.empty(6)
    k = 0.0
    for j in range(len(order)):
        if j:
            k += max(1.0, np.rint(gaps[j - 1] / d))
        r = order[j]
        lo, hi = y_top[r], y_bottom[r]
        for step in unit_steps:
            y = lo + (hi - lo) * step
            x = slope[r] * y + intercept[r]
            yp = (y - y_b) / scale
            row[0], row[1], row[2] = 1.0, yp, yp * yp
            row[3], row[4], row[5] = k, k * yp, k * (yp * yp)
            for a in range(6):
                rhs[a] += row[a] * x
                for b in range(6):
                    normal[a, b] += row[a] * row[b]
    solve_in_place(normal, rhs)
    unscale = np.array([1.0, scale, scale**2, 1.0, scale, scale**2])
    return True, rhs / unscale


def profile_spacing(mask: np.ndarray, y_b: float, *, params: GridParams) -> tuple[float, float] | None:
    """Row spacing at the image bottom and its change per image row (d_b, g) from the vegetation's column profile
    in the two lowest bands (g = 0 when the upper band shows no spacing)."""
    h = mask.shape[0]
    band = max(2, int(params.profile_band_frac * h))
    lower = mask[max(0, h - 2 * band):h]
    # The lowest band, and the one above it (empty rows above the image when it is short).
    profiles = np.zeros((2, mask.shape[1]), np.int64)
    profiles[0] = lower[-band:].sum(axis=0)
    profiles[1] = lower[:-band].sum(axis=0)
    d_b, d_m = _profile_spacings(profiles, params=params)
    if d_b is None:
        return None
    y_mid_b, y_mid_m = h - band / 2, h - 1.5 * band
    g = (d_b - d_m) / (y_mid_b - y_mid_m) if d_m is not None else 0.0
    return d_b + g * (y_b - y_mid_b), g


def _profile_starts(seeds: StraightRows, spacing: tuple[float, float], y_b: float, seed_start: np.ndarray | None,
                    params: GridParams) -> list[np.ndarray]:
    """Grid coefficients with the profile's spacing through each seed row, strongest seed first. A start on the
    same lattice as one already taken (the seeds' start or a stronger seed's) would refine to the same grid, so
    only one start per lattice phase is kept."""
    d_b, g = spacing
    if d_b <= params.min_spacing_px:
        return []
    x_b = seeds.slope * y_b + seeds.intercept
    taken = []  # (bottom column, spacing) of the lattices already started
    if seed_start is not None:
        taken.append((float(seed_start[0]), float(seed_start[3])))
    starts = []
    for anchor in np.argsort(-seeds.n_points, kind="stable"):
        x = float(x_b[anchor])
        if any(_same_lattice(x, d_b, c0, d0, params.start_dup_frac) for c0, d0 in taken):
            continue
        taken.append((x, d_b))
        # The grid's t is dx/dy' with y' growing downwards, as the seed's slope.
        starts.append(np.array([x, float(seeds.slope[anchor]), 0.0, d_b, g, 0.0]))
    return starts


def _same_lattice(x: float, d: float, c0: float, d0: float, tol_frac: float) -> bool:
    """Whether a lattice through column x with spacing d is the lattice (c0, d0): spacing and phase within tol_frac."""
    if d0 <= 0:
        return False
    phase = (x - c0) / d0
    return abs(d - d0) <= tol_frac * d0 and abs(phase - round(phase)) <= tol_frac


def fit_row_grid(points: LocalizationPoints, seeds: StraightRows, *, height_px: int, mask: np.ndarray | None = None,
                 params: GridParams = GridParams()) -> RowGrid | None:
    """The grid through the localization points, started from the straight seed rows, or with a single seed row
    from the spacing of the mask's column profile through it (the lattice's spacing multiple checked on the mask
    first, either way).

    When the grid refined from the seed rows holds little contrast on the mask (its rows not on plants, or plants
    between its rows: the seeds gave a false spacing), it is also started from the column profile's spacing
    through each seed row, and of the refined grids the one with the most contrast wins (the seeds' by
    seed_start_gain). A lattice whose spacing closes up inside the part of the image it was fitted on is no
    perspective grid and is never chosen."""
    if not len(seeds) or len(points) < params.min_inliers:
        return None
    y_b = float(height_px - 1)
    scale = float(height_px)
    y_top = float(points.y_px.min())
    check = params.lattice.enabled and mask is not None
    sampled = sample_rows(mask, y_bottom_px=y_b, y_top_px=y_top, params=params.lattice) if mask is not None else None
    grids: list[RowGrid] = []
    scores = np.zeros(0)
    seed_start = None
    if len(seeds) >= params.min_rows_to_start:
        ok, seed_start = _seed_start_kernel(seeds.slope, seeds.intercept, seeds.y_top_px, seeds.y_bottom_px, y_b,
                                            scale, _unit_steps(params.samples_per_row), _ridge(params.curvature_ridge))
        if not ok:
            return None
        if check:
            seed_start = choose_lattice(sampled, seed_start, params=params.lattice)
        grids = _perspective(_icp(points, seed_start[None, :], y_b, scale, params), y_b, params)
        if not grids or mask is None:
            return grids[0] if grids else None
        scores = lattice_contrasts(sampled, grids[0].coeffs[None, :], params=params.lattice)
        if scores[0] >= params.profile_below_contrast:
            return grids[0]
        scores += params.seed_start_gain
    elif mask is None:
        return None
    spacing = profile_spacing(mask, y_b, params=params)
    starts = [] if spacing is None else _profile_starts(seeds, spacing, y_b, seed_start, params)
    if seed_start is None and check:
        # Standing in for the seeds' start, the profile start gets the same check of its spacing multiple.
        starts = [choose_lattice(sampled, c, params=params.lattice) for c in starts]
    if starts:
        more = _perspective(_icp(points, np.stack(starts), y_b, scale, params), y_b, params)
        if more:
            grids += more
            scores = np.concatenate([scores, lattice_contrasts(sampled, np.stack([g.coeffs for g in more]),
                                                               params=params.lattice)])
    return grids[int(np.argmax(scores))] if grids else None


def _perspective(grids: list[RowGrid | None], y_b: float, params: GridParams) -> list[RowGrid]:
    """The refined grids whose spacing stays open from the top of their support to the bottom."""
    return [g for g in grids if g is not None and min(g.spacing(g.y_top_px), g.spacing(y_b)) > params.min_spacing_px]


def _icp(points: LocalizationPoints, starts: np.ndarray, y_b: float, scale: float,
         params: GridParams) -> list[RowGrid | None]:
    """Alternate row assignment and least squares from every start (starts × 6) at once; None for a start that
    loses too many points."""
    unscale = np.array([1.0, scale, scale**2, 1.0, scale, scale**2])
    alive, coeffs, y_in, point_k = _icp_kernel(
        np.asarray(points.x_px, np.float64), np.asarray(points.y_px, np.float64),
        np.ascontiguousarray(starts, np.float64), float(y_b), float(scale), unscale, _ridge(params.curvature_ridge),
        np.array(params.inlier_fracs, np.float64), float(params.min_spacing_px), int(params.min_inliers))
    return [RowGrid(coeffs[i], y_b, float(y_in[i]), point_k[i]) if alive[i] else None for i in range(len(starts))]


@njit(cache=True, nogil=True)
def _icp_kernel(px, py, starts, y_b, scale, unscale, reg, inlier_fracs, min_spacing_px, min_inliers):
    """The alternating fit of every start. With base = (1, y', y'²) and unknowns (c, k·c) the normal matrix holds
    only sums of y'^p·k^m over the inliers (p ≤ 4, m ≤ 2) and the right-hand side sums of x·y'^p·k^m (p ≤ 2,
    m ≤ 1). Returns alive, coefficients (starts × 6), the top inlier height and every point's row (NaN: none)."""
    n_starts, n_points = starts.shape[0], len(px)
    ypow = np.empty((n_points, 5))
    for i in range(n_points):
        ys = (py[i] - y_b) / scale  # y' in image heights, as the ridge expects
        ypow[i, 0] = 1.0
        for p in range(1, 5):
            ypow[i, p] = ypow[i, p - 1] * ys
    alive = np.ones(n_starts, np.bool_)
    coeffs = np.empty((n_starts, 6))
    y_in = np.full(n_starts, np.inf)
    point_k = np.full((n_starts, n_points), np.nan)
    inl = np.zeros(n_points, np.bool_)
    kp = np.zeros(n_points)
    sums = np.empty((3, 5))
    rhs_sums = np.empty((2, 3))
    normal = np.empty((6, 6))
    rhs = np.empty(6)
    for s in range(n_starts):
        c_s = starts[s] * unscale  # coefficients in scaled units
        for frac in inlier_fracs:
            n_in = 0
            sums[:] = 0.0
            rhs_sums[:] = 0.0
            for i in range(n_points):
                c0 = c_s[0] + c_s[1] * ypow[i, 1] + c_s[2] * ypow[i, 2]
                d = c_s[3] + c_s[4] * ypow[i, 1]  # the spacing is linear in y'
                inl[i] = False
                if d > min_spacing_px:
                    u = px[i] - c0
                    k = np.rint(u / d)
                    kp[i] = k
                    if abs(u - k * d) < frac * d:
                        inl[i] = True
                        n_in += 1
                        km = 1.0
                        for m in range(3):
                            for p in range(5):
                                sums[m, p] += km * ypow[i, p]
                            if m < 2:
                                for p in range(3):
                                    rhs_sums[m, p] += km * (ypow[i, p] * px[i])
                            km *= k
            if n_in < min_inliers:
                alive[s] = False
                break
            for a in range(6):
                rhs[a] = rhs_sums[a // 3, a % 3]
                for b in range(6):
                    normal[a, b] = sums[a // 3 + b // 3, a % 3 + b % 3] + reg[a, b]
            solve_in_place(normal, rhs)
            for a in range(6):
                c_s[a] = rhs[a]
        if alive[s]:
            for a in range(6):
                coeffs[s, a] = c_s[a] / unscale[a]
            for i in range(n_points):
                if inl[i]:
                    y_in[s] = min(y_in[s], py[i])
                    point_k[s, i] = kp[i]
    return alive, coeffs, y_in, point_k


@functools.lru_cache(maxsize=8)
def _ridge(curvature_ridge: float) -> np.ndarray:
    """Ridge on the quadratic terms (q, q_k) of the scaled grid fit, and a trace of one on all (read-only)."""
    out = np.diag([0.0, 0.0, curvature_ridge, 0.0, 0.0, curvature_ridge]) + 1e-9 * np.eye(6)
    out.flags.writeable = False
    return out
