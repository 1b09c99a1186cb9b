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

from dataclasses import dataclass

import cv2
import numpy as np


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


def lattice_contrast(mask: np.ndarray, coeffs: np.ndarray, *, y_bottom_px: float, y_top_px: float,
                     params: LatticeParams) -> float:
    """Mean mask along the grid's rows minus the highest off-row mean (grid coefficients c_b, t, q, d_b, g, q_k)."""
    ys, rows = _sample_rows(mask, y_bottom_px=y_bottom_px, y_top_px=y_top_px, params=params)
    return _contrast(rows, ys - y_bottom_px, coeffs, params=params)


def _sample_rows(mask: np.ndarray, *, y_bottom_px: float, y_top_px: float, params: LatticeParams):
    """The image rows the contrast is measured in and the horizontally blurred mask there."""
    ys = np.unique(np.linspace(max(0.0, y_top_px), y_bottom_px, params.n_sample_rows).round().astype(np.intp))
    rows = mask[ys].astype(np.float32)
    box_px = max(1, int(round(params.blur_width_frac * mask.shape[1])))
    if box_px > 1:
        rows = cv2.blur(rows, (box_px, 1), borderType=cv2.BORDER_CONSTANT)
    return ys, rows


def _contrast(rows: np.ndarray, yp: np.ndarray, coeffs: np.ndarray, *, params: LatticeParams) -> float:
    width = rows.shape[1]
    c_b, t, q, d_b, g, q_k = coeffs
    c, d, bend = c_b + t * yp + q * yp**2, d_b + g * yp, q_k * yp**2
    if (d <= 1.0).any():
        return -np.inf
    # Rows at whole k; off-row probes at k + 1/3, 1/2, 2/3: at twice the true spacing the midway probe falls on
    # a missed row, at three times the third-way probes do. All probes in one gather.
    ks = np.arange(np.floor((0 - c) / d).min() - 1, np.ceil((width - 1 - c) / d).max() + 1)
    fracs = np.array((0.0,) + params.off_row_fracs)
    x = c[:, None, None] + (ks[None, :, None] + fracs[None, None, :]) * (d + bend)[:, None, None]
    inside = (x >= 0) & (x <= width - 1)
    xi = np.where(inside, x, 0).round().astype(np.intp)
    val = np.where(inside, rows[np.arange(len(yp))[:, None, None], xi], 0.0)
    n = inside.sum(axis=(0, 1))
    if (n == 0).any():
        return -np.inf
    means = val.sum(axis=(0, 1)) / n
    return float(means[0] - means[1:].max())


def choose_lattice(mask: np.ndarray, coeffs: np.ndarray, *, y_bottom_px: float, y_top_px: float,
                   params: LatticeParams) -> np.ndarray:
    """The candidate grid coefficients (spacing × factor, every phase) with the best row/off-row contrast."""
    ys, rows = _sample_rows(mask, y_bottom_px=y_bottom_px, y_top_px=y_top_px, params=params)
    yp = ys - y_bottom_px
    best = coeffs
    best_score = _contrast(rows, yp, coeffs, params=params) + params.min_gain
    for f in params.factors:
        if f == 1.0:
            continue
        for phase in range(max(1, int(round(f)))):
            c = coeffs.copy()
            # Phase p of a coarser lattice starts p old spacings to the right; the centre row moves with it.
            c[:3] = coeffs[:3] + phase * coeffs[3:]
            c[3:] = coeffs[3:] * f
            score = _contrast(rows, yp, c, params=params)
            if score > best_score:
                best, best_score = c, score
    return best
