"""The pencil search: the slant and convergence of the line pencil whose bottom-column histogram of the vegetation
mask is most uneven, and the green share along each of its lines (numba kernels over the mask's pixels).

A pixel at column x, height u above the bottom row lies on the pencil line with bottom column
b = (x − g·u·cx − a·u) / (1 − g·u) (a: slant, g: convergence; see `pencil.py`).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def _along_g(x, u, cx, u_region, g, max_vp):
    """For one convergence g, each usable pixel's line column as b = p − a·q, and its weight 1 / (1 − g·u) (its
    width in bottom columns): the division is done once per g, not once per slant."""
    n = 0
    p = np.empty(len(x))
    q = np.empty(len(x))
    w = np.empty(len(x))
    for i in range(len(x)):
        ui = u[i]
        if ui > u_region or g * ui > max_vp:
            continue
        d = 1.0 - g * ui
        p[n] = (x[i] - g * ui * cx) / d
        q[n] = ui / d
        w[n] = 1.0 / d
        n += 1
    return p[:n], q[:n], w[:n]


@njit(cache=True, nogil=True)
def _concentration(p, q, w, cx, u_region, a, g, max_vp, hist, offset, ws, min_cov):
    """How unevenly the green is shared among the pencil's lines: the coverage-weighted variance of the green
    share along lines of 2-pixel bottom bins. Each pixel weighs its width in bottom columns, so a uniform mask has
    the same share at every height and every convergence."""
    n_bins = len(hist)
    hist[:] = 0.0
    for i in range(len(p)):
        j = int(np.floor((p[i] - a * q[i]) * 0.5)) + offset
        if 0 <= j < n_bins:
            hist[j] += w[i]
    u_max = u_region
    if g > 0:
        u_max = min(u_max, max_vp / g)
    s_w, s_f, s_ff = 0.0, 0.0, 0.0
    for j in range(n_bins):
        b = 2.0 * (j - offset) + 1.0
        # The line x(u) = b + u·(a + g·(cx − b)) is inside the frame for u in [lo, hi].
        slope = a + g * (cx - b)
        lo, hi = 0.0, u_max
        if abs(slope) < 1e-12:
            if b < -0.5 or b > ws - 0.5:
                continue
        else:
            u1 = (-0.5 - b) / slope
            u2 = (ws - 0.5 - b) / slope
            lo = max(lo, min(u1, u2))
            hi = min(hi, max(u1, u2))
        cov = hi - lo
        if cov < min_cov * u_max:
            continue
        f = hist[j] / (2.0 * cov)
        s_w += cov
        s_f += cov * f
        s_ff += cov * f * f
    if s_w <= 0:
        return 0.0
    mean = s_f / s_w
    return s_ff / s_w - mean * mean


@njit(cache=True, nogil=True)
def search_pencil(x, u, cx, u_region, slants, converges, max_vp, fine_steps, ws, min_cov, slant_penalty):
    """(a, g) of the most concentrated bottom-column histogram (2-pixel bins), divided by 1 + slant_penalty·|a|:
    the coarse grid, then ±1 cell. Ties go to the first in slant-major order."""
    hist = np.zeros(3 * ws // 2 + 2)
    offset = ws // 2
    n_a, n_g = len(slants), len(converges)
    score = np.empty((n_a, n_g))
    for ig in range(n_g):
        p, q, w = _along_g(x, u, cx, u_region, converges[ig], max_vp)
        for ia in range(n_a):
            s = _concentration(p, q, w, cx, u_region, slants[ia], converges[ig], max_vp, hist, offset, ws, min_cov)
            score[ia, ig] = s / (1.0 + slant_penalty * abs(slants[ia]))
    best, best_a, best_g = -1.0, 0.0, 0.0
    for ia in range(n_a):
        for ig in range(n_g):
            if score[ia, ig] > best:
                best, best_a, best_g = score[ia, ig], slants[ia], converges[ig]
    da = (slants[1] - slants[0]) if n_a > 1 else 0.0
    dg = (converges[1] - converges[0]) if n_g > 1 else 0.0
    a0, g0 = best_a, best_g
    n_f = 2 * fine_steps + 1
    fine = np.full((n_f, n_f), -np.inf)
    for j in range(-fine_steps, fine_steps + 1):
        g = g0 + j * dg / (fine_steps + 1)
        if g < 0:
            continue
        p, q, w = _along_g(x, u, cx, u_region, g, max_vp)
        for i in range(-fine_steps, fine_steps + 1):
            a = a0 + i * da / (fine_steps + 1)
            s = _concentration(p, q, w, cx, u_region, a, g, max_vp, hist, offset, ws, min_cov)
            fine[i + fine_steps, j + fine_steps] = s / (1.0 + slant_penalty * abs(a))
    for i in range(-fine_steps, fine_steps + 1):
        for j in range(-fine_steps, fine_steps + 1):
            s = fine[i + fine_steps, j + fine_steps]
            if s > best:
                best = s
                best_a = a0 + i * da / (fine_steps + 1)
                best_g = g0 + j * dg / (fine_steps + 1)
    return best_a, best_g


@njit(cache=True, nogil=True)
def line_profiles(x, u, ws, hs, cx, a, g, u_region, max_vp, n_bins):
    """Per bottom column b (bins of one pixel, b = bin − ws): green pixels on the pencil line, and the pixels of
    the region the line crosses inside the frame (its coverage)."""
    green = np.zeros(n_bins)
    seen = np.zeros(n_bins)
    off = int(ws)
    for i in range(len(x)):
        ui = u[i]
        if ui > u_region or g * ui > max_vp:
            continue
        b = (x[i] - g * ui * cx - a * ui) / (1.0 - g * ui)
        j = int(np.floor(b + 0.5)) + off
        if 0 <= j < n_bins:
            green[j] += 1.0
    n_u = int(min(u_region, hs - 1)) + 1
    for j in range(n_bins):
        b = j - off
        for ui in range(n_u):
            if g * ui > max_vp:
                break
            xx = b * (1.0 - g * ui) + g * ui * cx + a * ui
            if -0.5 <= xx < ws - 0.5:
                # One working pixel wide at this height covers 1 / (1 − g·u) bottom columns.
                seen[j] += 1.0 - g * ui
    return green, seen
