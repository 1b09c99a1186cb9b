"""The row lattice of a pencil: the comb of evenly spaced lines with most green against the lines between them,
then the lattice as one linear model refitted by least squares through the pixels near its rows."""

from __future__ import annotations

import numpy as np
from numba import njit

from agritwin.perception.small_kernels import power_of, solve_in_place


def best_lattice(share: np.ndarray, ws: float, spacing_lo: float, spacing_hi: float, own_b: float):
    """Spacing, phase (bottom columns) and comb contrast of the best row lattice of the green-share profile."""
    prof = np.where(np.isfinite(share), share, -1.0)
    out = _lattice_kernel(prof, int(ws), spacing_lo, spacing_hi, own_b)
    return None if out[2] <= 0 else out


@njit(cache=True, nogil=True)
def _sample(prof, pos, off):
    """Linear interpolation of prof at bottom column pos (NaN-coded as −1 outside coverage)."""
    t = pos + off
    j = int(np.floor(t))
    if j < 0 or j + 1 >= len(prof):
        return -1.0
    p0, p1 = prof[j], prof[j + 1]
    if p0 < 0 or p1 < 0:
        return -1.0
    f = t - j
    return p0 * (1 - f) + p1 * f


@njit(cache=True, nogil=True)
def _comb(prof, ws, d, phase, offs):
    """Mean green share on the comb's lines minus the highest mean on its ⅓, ½, ⅔ lines (−1: too few lines)."""
    k_lo = int(np.floor((-ws - phase) / d))
    k_hi = int(np.ceil((2 * ws - phase) / d))
    on_sum, on_n = 0.0, 0
    off_sum = np.zeros(3)
    off_n = np.zeros(3)
    for k in range(k_lo, k_hi + 1):
        v = _sample(prof, phase + k * d, ws)
        if v >= 0:
            on_sum += v
            on_n += 1
        for m in range(3):
            w = _sample(prof, phase + (k + offs[m]) * d, ws)
            if w >= 0:
                off_sum[m] += w
                off_n[m] += 1
    if on_n < 2:
        return -1.0
    worst = 0.0
    for m in range(3):
        if off_n[m] > 0:
            worst = max(worst, off_sum[m] / off_n[m])
    return on_sum / on_n - worst


@njit(cache=True, nogil=True)
def _lattice_kernel(prof, ws, spacing_lo, spacing_hi, own_b):
    """The comb search: spacing and phase in 2-pixel steps, then ±2 pixels around the best in ½-pixel steps."""
    best, best_d, best_phase = 0.0, 0.0, 0.0
    offs = np.array([1.0 / 3.0, 0.5, 2.0 / 3.0])
    coarse = 2.0
    n_d = int(np.ceil((spacing_hi - spacing_lo) / coarse)) + 1
    for i_d in range(n_d):
        d = min(spacing_hi, spacing_lo + i_d * coarse)
        n_ph = int(np.ceil(d / coarse))
        for i_ph in range(n_ph):
            phase = i_ph * d / n_ph
            if np.isfinite(own_b):
                # With a prior the robot's own row is a lattice row: phases only within a quarter spacing of it.
                r = (own_b - phase) / d
                if abs(r - np.round(r)) > 0.25:
                    continue
            c = _comb(prof, ws, d, phase, offs)
            if c > best:
                best, best_d, best_phase = c, d, phase
    if best <= 0:
        return best_d, best_phase, best
    d0, ph0 = best_d, best_phase
    for i in range(-4, 5):
        d = d0 + 0.5 * i
        if d < spacing_lo or d > spacing_hi:
            continue
        for j in range(-4, 5):
            phase = ph0 + 0.5 * j
            c = _comb(prof, ws, d, phase, offs)
            if c > best:
                best, best_d, best_phase = c, d, phase
    return best_d, best_phase, best


@njit(cache=True, nogil=True)
def refine_lattice(x, u, model, u_top, band_frac, n_iter, min_pixels, bend, depth_power):
    """Least squares of the whole lattice through the pixels near its rows: row k is
    x_k(u) = A + k·B + u·(C + k·D) + E·u², linear in (A, B, C, D, E), so every row's pixels pull one pencil
    (E: a bend shared by all rows, 0 unless bend). Each round hands every pixel to its nearest row and keeps it
    within band_frac of the local spacing; the band shrinks to 2.5 RMS. Returns the model and its pixel count."""
    n_p = 5 if bend else 4
    m = model.copy()
    band = band_frac
    used = 0
    for it in range(n_iter):
        ata = np.zeros((n_p, n_p))
        atb = np.zeros(n_p)
        cnt = 0
        sq = 0.0
        row = np.empty(n_p)
        for i in range(len(x)):
            ui = u[i]
            if ui > u_top:
                continue
            sp = m[1] + ui * m[3]
            if sp <= 1.0:
                continue
            base = m[0] + ui * m[2] + m[4] * ui * ui
            k = np.round((x[i] - base) / sp)
            res = (x[i] - base - k * sp) / sp
            if abs(res) > band:
                continue
            cnt += 1
            sq += res * res
            row[0], row[1], row[2], row[3] = 1.0, k, ui, ui * k
            if bend:
                row[4] = ui * ui
            wi = power_of(m[1] / sp, depth_power)
            for j in range(n_p):
                atb[j] += wi * row[j] * x[i]
                for q in range(n_p):
                    ata[j, q] += wi * row[j] * row[q]
        if cnt < min_pixels:
            break
        for j in range(n_p):
            ata[j, j] += 1e-9 * (1.0 + ata[j, j])
        solve_in_place(ata, atb)
        for j in range(n_p):
            m[j] = atb[j]
        used = cnt
        band = min(band, max(2.5 * np.sqrt(sq / cnt), 0.05))
    return m, used
