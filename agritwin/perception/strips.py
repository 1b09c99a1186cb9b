"""Stages 3–4: horizontal strips, vertical projection v(n), edges D(n) and the localization points.

Each strip's column sums v(n) are thresholded at G_T; where the thresholded projection steps up is a crop's left
edge, where it steps down its right edge. A pair narrower than D_T is noise and is dropped; the middle of each
remaining pair, at the strip's middle height, is a localization point (the paper's y = (m − 1/2)·h).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class StripParams:
    """n_strips: the paper's strip count (10: 30 px strips on 300 px frames).
    G_T_strip_frac: the paper's projection threshold G_T, as a fraction of the strip height (v(n) counts pixels).
    D_T_width_frac: the paper's distance threshold D_T, the narrowest crop run kept, as a fraction of image width.
    max_run_width_frac: widest run kept (fraction of width): wider runs are merged rows or a green-filled frame.
    smooth_width_frac: width of the box filter on v(n) (fraction of width), so leaves of one plant form one run.
    """

    n_strips: int = 10
    G_T_strip_frac: float = 0.2
    D_T_width_frac: float = 0.01
    max_run_width_frac: float = 0.25
    smooth_width_frac: float = 0.01


@dataclass(frozen=True)
class LocalizationPoints:
    """Localization points: centre column x_px and height y_px (image pixels), their strip index and run width."""

    x_px: np.ndarray
    y_px: np.ndarray
    strip: np.ndarray
    width_px: np.ndarray

    def __len__(self) -> int:
        return len(self.x_px)

    def subset(self, index: np.ndarray) -> "LocalizationPoints":
        return LocalizationPoints(self.x_px[index], self.y_px[index], self.strip[index], self.width_px[index])


def strip_bounds(height_px: int, *, n_strips: int) -> np.ndarray:
    """Row boundaries (n+1 ints) of n near-equal strips; fewer strips when the image has fewer rows."""
    return _strip_bounds(int(height_px), int(n_strips)).copy()


@functools.lru_cache(maxsize=32)
def _strip_bounds(height_px: int, n_strips: int) -> np.ndarray:
    n = max(1, min(n_strips, height_px))
    return _frozen(np.round(np.linspace(0, height_px, n + 1)).astype(np.int64))


def localization_points(mask: np.ndarray, *, params: StripParams) -> LocalizationPoints:
    """Localization points of a 0/1 uint8 mask, strip by strip (stages 3–4 in one vectorised pass)."""
    return localization_point_sets(mask, (params.n_strips,), params=params)[0]


@dataclass(frozen=True)
class _StripLayout:
    """Everything about the strips that depends only on the image size and the parameters (cached per size).

    top/bottom: each strip's first and past-last image row (strips of every count side by side); cut_rows: those
    rows, distinct and ascending, and top_cut/bottom_cut: each strip's top and bottom among them; first_strip:
    where each count's strips start; y_mid_px: the strips' middle heights; box_lo/box_hi: for every column, the
    column range of the smoothing box; min_box_sum: per strip, the smallest box sum of v(n) above G_T."""

    top: np.ndarray
    bottom: np.ndarray
    cut_rows: np.ndarray
    top_cut: np.ndarray
    bottom_cut: np.ndarray
    first_strip: np.ndarray
    y_mid_px: np.ndarray
    box_lo: np.ndarray
    box_hi: np.ndarray
    min_box_sum: np.ndarray
    min_run_px: float
    max_run_px: float


@functools.lru_cache(maxsize=32)
def _layout(height: int, width: int, strip_counts: tuple[int, ...], params: StripParams) -> _StripLayout:
    all_bounds = [_strip_bounds(height, n) for n in strip_counts]
    top = np.concatenate([b[:-1] for b in all_bounds])
    bottom = np.concatenate([b[1:] for b in all_bounds])
    first_strip = np.cumsum([0] + [len(b) - 1 for b in all_bounds])
    # The smoothing is cv2.blur's box (anchor at its middle, zeros outside the image) on v(n); as a difference of
    # the column-cumulative projection it is two gathers.
    box = max(1, int(round(params.smooth_width_frac * width)))
    cols = np.arange(width)
    lo = np.clip(cols - box // 2, 0, width)
    hi = np.clip(cols - box // 2 + box, 0, width)
    # v(n) smoothed (a float32 mean, as cv2.blur gives it) > G_T (float32) holds from this integer box sum on:
    # the comparison is monotone in the sum, so the exact boundary is found once per strip height.
    scale = 1.0 / box
    g_t = (params.G_T_strip_frac * (bottom - top).astype(np.float32)).astype(np.float32)
    guess = np.floor(g_t.astype(np.float64) * box).astype(np.int64) - 2
    cand = guess[:, None] + np.arange(6)[None, :]
    passes = (cand * scale).astype(np.float32) > g_t[:, None]
    min_sum = cand[np.arange(len(cand)), passes.argmax(axis=1)]
    cut_rows = np.unique(np.concatenate([top, bottom]))
    return _StripLayout(_frozen(top), _frozen(bottom), _frozen(cut_rows), _frozen(np.searchsorted(cut_rows, top)),
                        _frozen(np.searchsorted(cut_rows, bottom)), _frozen(first_strip),
                        _frozen((top + bottom - 1) / 2.0),
                        _frozen(lo), _frozen(hi), _frozen(min_sum[:, None]),
                        max(1.0, params.D_T_width_frac * width), params.max_run_width_frac * width)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def localization_point_sets(mask: np.ndarray, strip_counts: tuple[int, ...], *,
                            params: StripParams) -> list[LocalizationPoints]:
    """Localization points of a 0/1 uint8 mask for several strip counts at once (`params.n_strips` is ignored):
    one pass for the integral image's strip-boundary rows and one over the projections of all strips of all counts."""
    height, width = mask.shape
    lay = _layout(height, width, tuple(strip_counts), params)
    # Only the integral image's rows at strip boundaries are read: computing just those (one pass over the mask)
    # keeps the frame's working set small (the full int32 integral image is 4× the mask).
    integral = _integral_rows(np.ascontiguousarray(mask), lay.cut_rows)
    x, y, strip, run_px, cuts = _points_kernel(integral, lay.top_cut, lay.bottom_cut, lay.box_lo, lay.box_hi,
                                               lay.min_box_sum, lay.y_mid_px, lay.first_strip, lay.min_run_px,
                                               lay.max_run_px)
    cut_l, first_l = cuts.tolist(), lay.first_strip.tolist()
    return [LocalizationPoints(x[a:b], y[a:b], strip[a:b] - first_l[i], run_px[a:b])
            for i, (a, b) in enumerate(zip(cut_l[:-1], cut_l[1:]))]


@njit(cache=True, nogil=True)
def _integral_rows(mask, rows):
    """Rows `rows` (ascending, 0…height) of the mask's integral image (cv2.integral's int32 sums, exactly)."""
    h, w = mask.shape
    out = np.zeros((len(rows), w + 1), np.int32)
    col = np.zeros(w, np.int32)  # column sums of the mask's rows above y
    j = 0
    for y in range(h + 1):
        while j < len(rows) and rows[j] == y:
            acc = np.int32(0)
            for c in range(w):
                acc += col[c]
                out[j, c + 1] = acc
            j += 1
        if y < h:
            for c in range(w):
                col[c] += mask[y, c]
    return out


@njit(cache=True, nogil=True)
def _points_kernel(integral, top, bottom, box_lo, box_hi, min_box_sum, y_mid_px, first_strip, min_run_px,
                   max_run_px):
    """Runs of every strip's thresholded, box-smoothed projection (from the integral image), in row-major order:
    centre column, height, strip index (over all counts) and width of each kept run, and where each count's points
    start (the strips of each count are contiguous)."""
    n_strips, width = len(top), integral.shape[1] - 1
    cap = n_strips * (width // 2 + 1)
    x, y = np.empty(cap), np.empty(cap)
    strip, run_px = np.empty(cap, np.int64), np.empty(cap)
    cum = np.empty(width + 1, np.int32)
    on = np.zeros(width + 2, np.bool_)  # the thresholded projection, with a zero column either side
    cuts = np.zeros(len(first_strip), np.int64)
    n = 0
    count = 0
    for s in range(n_strips):
        while count < len(first_strip) and first_strip[count] == s:
            cuts[count] = n
            count += 1
        # Column-cumulative projection of the strip (cum[c]: its pixels in columns < c), then the box sums of v(n)
        # over the threshold: two branch-free passes the compiler vectorises, then one scan for the runs.
        rows_b, rows_t = integral[bottom[s]], integral[top[s]]
        for c in range(width + 1):
            cum[c] = rows_b[c] - rows_t[c]
        least = min_box_sum[s, 0]
        for c in range(width):
            on[c + 1] = cum[box_hi[c]] - cum[box_lo[c]] >= least
        c = 1
        while c <= width:
            if on[c]:
                start = c
                while on[c]:
                    c += 1
                run = float(c - start)
                if min_run_px <= run <= max_run_px:
                    x[n] = (start - 1) + (run - 1) / 2.0
                    y[n] = y_mid_px[s]
                    strip[n] = s
                    run_px[n] = run
                    n += 1
            c += 1
    while count < len(first_strip):
        cuts[count] = n
        count += 1
    return x[:n], y[:n], strip[:n], run_px[:n], cuts
