"""Beyond the paper: which multiple of the row spacing the grid should use, judged on the vegetation mask.

The Hough rows can sit at half the true spacing (each row plus a ghost between) or at twice it (every other row
missed), and the grid then fits the wrong lattice. A grid with the right spacing puts its rows on plants and the
lines midway between its rows on soil; at twice the spacing the midway lines fall on the missed rows, at half the
spacing the rows themselves fall half on soil. So each candidate lattice (the start's spacing times a factor, with
every phase of the coarser ones) is scored by the mask's mean along its rows minus the highest mean along off-row lines (a third, half, two thirds of
the way to the next row),
sampled in a few image rows of a horizontally blurred mask, and the best one starts the grid.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class LatticeParams:
    """factors: spacings tried, as multiples of the start's (1 first: it wins ties).
    n_sample_rows: image rows the contrast is measured in (evenly between the top of the points and the bottom).
    blur_width_frac: width of the box blur on those rows (fraction of the image width), so a row's few plants
    count beside its centre line. min_gain: another lattice must beat the start's contrast by this much (0–1).
    off_row_fracs: where between two rows (fractions of the spacing) the off-row probes sit."""

    enabled: bool = True
    factors: tuple[float, ...] = (1.0, 0.5, 2.0, 3.0)
    n_sample_rows: int = 12
    blur_width_frac: float = 0.02
    min_gain: float = 0.05
    off_row_fracs: tuple[float, ...] = (1 / 3, 0.5, 2 / 3)


@dataclass(frozen=True)
class SampledRows:
    """The image rows the contrast is measured in (y_rel_px: relative to the grid's bottom row) and the
    horizontally blurred mask there, flattened with one zero column either side of every row (padded), beside
    ones inside the image and zeros on the pads (inside): a probe off the image reads 0 from both."""

    y_rel_px: np.ndarray
    width_px: int
    padded: np.ndarray
    inside: np.ndarray


def sample_rows(mask: np.ndarray, *, y_bottom_px: float, y_top_px: float, params: LatticeParams) -> SampledRows:
    """The mask in n_sample_rows rows between the top of the points and the bottom, blurred along each row."""
    height, width = mask.shape
    ys = _sample_heights(max(0.0, y_top_px), y_bottom_px, params.n_sample_rows)
    box_px = max(1, int(round(params.blur_width_frac * width)))
    padded = _blurred_rows(mask, ys, box_px)
    return SampledRows(ys - y_bottom_px, width, padded, _inside_pads(len(ys), width))


@njit(cache=True, nogil=True)
def _blurred_rows(mask, ys, box_px):
    """Rows ys of the mask box-blurred along the row (as cv2.blur's float32 mean with zeros outside: the window
    of column x is [x − box/2, x − box/2 + box)), flattened with one zero column either side of every row."""
    width = mask.shape[1]
    out = np.zeros(len(ys) * (width + 2), np.float32)
    scale = 1.0 / box_px
    lead = box_px // 2
    for r in range(len(ys)):
        row = mask[ys[r]]
        base = r * (width + 2) + 1
        count = 0
        for x in range(min(box_px - lead, width)):  # the window of column 0 is [−lead, box − lead)
            count += row[x]
        for x in range(width):
            out[base + x] = np.float32(count * scale)
            if x + box_px - lead < width:
                count += row[x + box_px - lead]
            if x - lead >= 0:
                count -= row[x - lead]
    return out


@functools.lru_cache(maxsize=64)
def _sample_heights(y_top_px: float, y_bottom_px: float, n: int) -> np.ndarray:
    out = np.unique(np.linspace(y_top_px, y_bottom_px, n).round().astype(np.intp))
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=16)
def _inside_pads(n_rows: int, width: int) -> np.ndarray:
    out = np.zeros((n_rows, width + 2), np.float32)
    out[:, 1:-1] = 1.0
    out = out.ravel()
    out.flags.writeable = False
    return out


def lattice_contrasts(sampled: SampledRows, coeffs: np.ndarray, *, params: LatticeParams) -> np.ndarray:
    """Contrast of every candidate grid (candidates × 6 coefficients) in one gather; −inf for a grid whose spacing
    closes up in the sampled rows or that puts no probe inside the image."""
    return _contrasts_kernel(np.asarray(sampled.y_rel_px, np.float64), int(sampled.width_px), sampled.padded,
                             sampled.inside, np.ascontiguousarray(coeffs, np.float64),
                             np.array(params.off_row_fracs, np.float64))


@njit(cache=True, nogil=True)
def _contrasts_kernel(yp, width, padded, inside, coeffs, off_row_fracs):
    """Every candidate's contrast. Rows at whole k; off-row probes at k + 1/3, 1/2, 2/3: at twice the true spacing
    the midway probe falls on a missed row, at three times the third-way probes do. The k range is that of all
    candidates; a probe off the image (x < 0 or x > width − 1) reads the zero pads of both arrays."""
    n_cand, n_rows = coeffs.shape[0], len(yp)
    n_probe = len(off_row_fracs) + 1
    c = np.empty((n_cand, n_rows))
    d = np.empty((n_cand, n_rows))
    closed = np.zeros(n_cand, np.bool_)
    for j in range(n_cand):
        c_b, t, q, d_b, g = coeffs[j, 0], coeffs[j, 1], coeffs[j, 2], coeffs[j, 3], coeffs[j, 4]
        for r in range(n_rows):
            c[j, r] = c_b + t * yp[r] + q * (yp[r] * yp[r])
            d[j, r] = d_b + g * yp[r]
            closed[j] |= d[j, r] <= 1.0
    k_lo, k_hi = np.inf, -np.inf
    for j in range(n_cand):
        for r in range(n_rows):
            if closed[j]:
                d[j, r] = 1.0
            k_lo = min(k_lo, np.floor((0 - c[j, r]) / d[j, r]))
            k_hi = max(k_hi, np.ceil((width - 1 - c[j, r]) / d[j, r]))
    fracs = np.zeros(n_probe)
    for p in range(1, n_probe):
        fracs[p] = off_row_fracs[p - 1]
    half = (width - 1) / 2
    n_k = int(k_hi - k_lo + 2) if np.isfinite(k_hi - k_lo) else -1
    scores = np.empty(n_cand)
    val = np.empty(n_probe)
    cnt = np.empty(n_probe)
    for j in range(n_cand):
        val[:] = 0.0
        cnt[:] = 0.0
        q_k = coeffs[j, 5]
        for r in range(n_rows):
            step = d[j, r] + q_k * (yp[r] * yp[r])
            row_start = r * (width + 2) + 1.0
            # k runs over k_lo − 1, k_lo, … below k_hi + 1 (whole numbers, exact in floats). A probe off the image
            # reads a zero pad, which adds nothing: only the k near the image are visited, each probe's sums in
            # the same order (rows, then k), so the sums are bit for bit those of the full range.
            for p in range(n_probe):
                m_a, m_b = _probe_range(c[j, r], step, fracs[p], k_lo, n_k, width)
                for m in range(m_a, m_b):
                    x = c[j, r] + ((k_lo - 1 + m) + fracs[p]) * step
                    if abs(x - half) <= half:
                        i = int(np.rint(x) + row_start)
                        val[p] += padded[i]
                        cnt[p] += inside[i]
        best_off = -np.inf
        empty = cnt[0] == 0
        for p in range(1, n_probe):
            best_off = max(best_off, val[p] / cnt[p] if cnt[p] > 0 else np.nan)
            empty |= cnt[p] == 0
        scores[j] = -np.inf if closed[j] or empty else val[0] / cnt[0] - best_off
    return scores


@njit(cache=True, nogil=True)
def _probe_range(c, step, frac, k_lo, n_k, width):
    """The steps m (0 ≤ m < n_k) of k = k_lo − 1 + m at which c + (k + frac)·step may lie in [0, width − 1], one
    step of margin either side of the bounds' rounding; all of them when the bounds are not finite."""
    if n_k < 0:
        return 0, 0
    if step == 0.0 or not (np.isfinite(c) and np.isfinite(step)):
        return 0, n_k
    lo, hi = (0.0 - c) / step - frac - (k_lo - 1), (width - 1 - c) / step - frac - (k_lo - 1)
    if step < 0:
        lo, hi = hi, lo
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return 0, n_k
    # Clipped as floats first: a tiny step puts the bounds beyond any integer.
    return int(max(0.0, min(float(n_k), np.floor(lo) - 1))), int(max(0.0, min(float(n_k), np.ceil(hi) + 2)))


@functools.lru_cache(maxsize=8)
def _phases_and_factors(factors: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Phase and spacing factor of every candidate (candidates × 1 each, the start's own lattice first)."""
    pairs = [(0.0, 1.0)] + [(float(p), f) for f in factors if f != 1.0 for p in range(max(1, int(round(f))))]
    phase, factor = (np.array(v)[:, None] for v in zip(*pairs))
    phase.flags.writeable = factor.flags.writeable = False
    return phase, factor


def choose_lattice(sampled: SampledRows, coeffs: np.ndarray, *, params: LatticeParams) -> np.ndarray:
    """The candidate grid coefficients (spacing × factor, every phase) with the best row/off-row contrast; the
    start's own lattice wins unless another beats it by min_gain (the first such on ties). sampled: the vegetation
    mask's rows, sampled for this grid's height range (`sample_rows`)."""
    phase, factor = _phases_and_factors(params.factors)
    return _choose_kernel(np.asarray(sampled.y_rel_px, np.float64), int(sampled.width_px), sampled.padded,
                          sampled.inside, np.asarray(coeffs, np.float64), phase, factor,
                          np.array(params.off_row_fracs, np.float64), float(params.min_gain))


@njit(cache=True, nogil=True)
def _choose_kernel(yp, width, padded, inside, coeffs, phase, factor, off_row_fracs, min_gain):
    """choose_lattice's candidates (the start's grid first, then its spacing times every other factor at every
    phase: phase p of a coarser lattice starts p old spacings to the right) and their best."""
    n_cand = len(phase)
    cands = np.empty((n_cand, 6))
    for j in range(n_cand):
        for i in range(3):
            cands[j, i] = coeffs[i] + phase[j, 0] * coeffs[3 + i]
            cands[j, 3 + i] = coeffs[3 + i] * factor[j, 0]
    scores = _contrasts_kernel(yp, width, padded, inside, cands, off_row_fracs)
    scores[0] += min_gain
    best = np.argmax(scores)
    return cands[best].copy() if scores[best] > scores[0] else coeffs.copy()
