"""A mask's green share along several crop rows against between them, in one compiled pass over rows × heights.

`CropRow.x_at` (`rowfit.eval_curve`) on one row costs a few microseconds of Python per call; the confidence
features ask it for a dozen rows per frame. Here the rows' polynomials are packed once and evaluated by the same
arithmetic in the same order (the polynomial inside the row's y range, its end tangent outside, by one Horner pass
for value and slope), so the columns are bit for bit those of `x_at`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def pack_rows(rows) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rows' polynomials end to end (float64), where each starts (len(rows) + 1), and their y ranges."""
    coeffs = [r.coeffs for r in rows]
    starts = np.zeros(len(rows) + 1, np.int64)
    starts[1:] = np.cumsum([len(c) for c in coeffs])
    ranges = np.array([r.y_range_px for r in rows], np.float64).reshape(len(rows), 2).T
    flat = np.concatenate(coeffs).astype(np.float64, copy=False) if coeffs else np.zeros(0)
    return flat, starts, ranges[0], ranges[1]


def mask_contrast(mask: np.ndarray, rows, y: np.ndarray) -> float:
    """Share of a 0/1 uint8 mask's pixels set under the rows at heights y, minus the share halfway between
    neighbouring rows (pixels nearest each point; points outside the frame left out; a share of no pixels is 0).
    Needs at least two rows."""
    flat, starts, lo, hi = pack_rows(rows)
    return _contrast_kernel(np.ascontiguousarray(mask), flat, starts, lo, hi, np.asarray(y, np.float64))


@njit(cache=True, nogil=True)
def _column(coeffs, a, b, lo, hi, yv):
    # rowfit.eval_curve's array branch, element by element: np.clip, then Horner for value and slope.
    inside = min(max(yv, lo), hi)
    value, slope = 0.0, 0.0
    for j in range(a, b):
        slope = slope * inside + value
        value = value * inside + coeffs[j]
    return value + (yv - inside) * slope


@njit(cache=True, nogil=True)
def _contrast_kernel(mask, coeffs, starts, lo, hi, y):
    h, w = mask.shape
    n = len(lo)
    on_sum, on_n, off_sum, off_n = 0, 0, 0, 0
    for i in range(len(y)):
        yi = int(np.rint(y[i]))
        prev = 0.0
        for r in range(n):
            x = _column(coeffs, starts[r], starts[r + 1], lo[r], hi[r], y[i])
            # np.round is half to even, as rint; a column outside [0, w) (or NaN) is left out.
            xi = np.rint(x)
            if xi >= 0 and xi < w:
                on_sum += mask[yi, int(xi)]
                on_n += 1
            if r > 0:
                xm = np.rint((x + prev) / 2)
                if xm >= 0 and xm < w:
                    off_sum += mask[yi, int(xm)]
                    off_n += 1
            prev = x
    on = on_sum / on_n if on_n > 0 else 0.0
    off = off_sum / off_n if off_n > 0 else 0.0
    return on - off
