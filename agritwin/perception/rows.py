"""Crop-row detection: the paper's pipeline (excess green → binary → strips → localization points → Hough) and
curved-row fitting, composed in `detect_rows(rgb) -> RowDetection`.

Pixel coordinates: x is the image column, y the image row (down), pixel centres at integers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from agritwin.perception.greenness import GreennessParams, binarize, excess_green
from agritwin.perception.hough import HoughParams, hough_lines
from agritwin.perception.row_grid import GridParams, RowGrid, fit_row_grid, own_fits
from agritwin.perception.row_seeds import SeedParams, straight_rows
from agritwin.perception.rowfit import FitParams, eval_curve, fit_rows
from agritwin.perception.strips import LocalizationPoints, StripParams, localization_point_sets, strip_bounds


@dataclass(frozen=True)
class RowParams:
    """All parameters of the row detector, one dataclass per stage (the paper's k, G_T, D_T, strip count and Hough
    angle range live in `greenness`, `strips` and `hough`)."""

    greenness: GreennessParams = field(default_factory=GreennessParams)
    strips: StripParams = field(default_factory=StripParams)
    hough: HoughParams = field(default_factory=HoughParams)
    fit: FitParams = field(default_factory=FitParams)
    seeds: SeedParams = field(default_factory=SeedParams)
    grid: GridParams = field(default_factory=GridParams)


@dataclass(frozen=True)
class CropRow:
    """One crop row: x(y) = polyval(coeffs, y) in pixels over y_range_px (straight tangents beyond), its Hough line
    and its localization points (N×2, x y; filled_xy: gap points borrowed from the neighbours' spacing)."""

    coeffs: np.ndarray
    y_range_px: tuple[float, float]
    rho_px: float
    theta_rad: float
    points_xy: np.ndarray
    filled_xy: np.ndarray

    @property
    def line(self) -> tuple[float, float]:
        """The row's Hough line (rho in pixels, theta in radians)."""
        return (self.rho_px, self.theta_rad)

    def x_at(self, y):
        """Image column (float pixels) of the row centre at image row(s) y (scalar or array)."""
        x = eval_curve(self.coeffs, y, self.y_range_px)
        return float(x) if np.ndim(x) == 0 else x


@dataclass(frozen=True)
class RowDetection:
    """Rows left to right; `center` is the robot's own row (nearest the image centre-line at the bottom) or None.
    confidence in [0, 1]: the share of strips in which the centre row was actually seen."""

    rows: list[CropRow]
    center: CropRow | None
    confidence: float
    width_px: int
    height_px: int
    strip_bounds_px: np.ndarray
    points: LocalizationPoints
    excess_green: np.ndarray | None = None  # the eq. 1 greyscale the rows were found in (for guidance refinement)

    @property
    def center_index(self) -> int | None:
        return None if self.center is None else next(i for i, r in enumerate(self.rows) if r is self.center)

    def columns_around_center(self, y, *, count: int = 3) -> np.ndarray:
        """Columns (len(y) × count) of `count` neighbouring rows around the centre row, left to right; rows not
        detected are extrapolated one local spacing beyond the nearest detected ones. NaN when there is no row."""
        y = np.atleast_1d(np.asarray(y, dtype=float))
        out = np.full((len(y), count), np.nan)
        if self.center is None:
            return out
        xs = np.stack([r.x_at(y) for r in self.rows], axis=1)
        c = self.center_index
        if len(self.rows) >= 2:
            spacing = np.median(np.diff(xs, axis=1), axis=1)
        else:
            spacing = np.full(len(y), np.nan)
        for k in range(count):
            j = c + k - (count - 1) // 2
            if 0 <= j < len(self.rows):
                out[:, k] = xs[:, j]
            elif j < 0:
                out[:, k] = xs[:, 0] + j * spacing
            else:
                out[:, k] = xs[:, -1] + (j - len(self.rows) + 1) * spacing
        return out


def _check_rgb(rgb) -> np.ndarray:
    if not isinstance(rgb, np.ndarray):
        raise ValueError(f"detect_rows needs a numpy array, got {type(rgb).__name__}")
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"detect_rows needs an H×W×3 RGB image, got shape {rgb.shape}")
    if rgb.dtype != np.uint8:
        raise ValueError(f"detect_rows needs a uint8 image, got dtype {rgb.dtype}")
    if rgb.shape[0] < 1 or rgb.shape[1] < 1:
        raise ValueError(f"detect_rows needs at least a 1×1 image, got shape {rgb.shape}")
    return np.ascontiguousarray(rgb)


def detect_rows(rgb: np.ndarray, params: RowParams | None = None) -> RowDetection:
    """Crop rows of an H×W×3 uint8 RGB frame of any size."""
    p = params or RowParams()
    rgb = _check_rgb(rgb)
    height, width = rgb.shape[:2]
    exg = excess_green(rgb)
    mask = binarize(exg, params=p.greenness)
    bounds = strip_bounds(height, n_strips=p.strips.n_strips)
    n_strips = len(bounds) - 1
    # The grid is fitted through denser localization points than the paper's strips: more strips give each
    # row more support, and the grid's row assignment keeps the extra noise out. Both sets come from one pass.
    counts = (p.strips.n_strips, p.grid.n_strips) if p.grid.enabled else (p.strips.n_strips,)
    point_sets = localization_point_sets(mask, counts, params=p.strips)
    points = point_sets[0]
    lines = hough_lines(points.x_px, points.y_px, points.strip, n_strips=n_strips, width_px=width, params=p.hough)
    rows: list[CropRow] = []
    if p.grid.enabled and lines:
        seeds = straight_rows(points, lines, params=p.seeds)
        grid = fit_row_grid(point_sets[1], seeds, height_px=height, mask=mask, params=p.grid)
        if grid is not None:
            rows = _grid_rows(grid, point_sets[1], width_px=width, params=p.grid)
    if not rows and lines:
        # Without the grid (or when it finds no lattice), each row is fitted on its own.
        rows = [CropRow(c.coeffs, c.y_range_px, c.line.rho_px, c.line.theta_rad,
                        np.stack([points.x_px[c.point_index], points.y_px[c.point_index]], axis=1),
                        np.stack([c.fill_x_px, c.fill_y_px], axis=1))
                for c in fit_rows(points, lines, n_strips=n_strips, width_px=width, params=p.fit)]
    center, confidence = None, 0.0
    if rows:
        bottom = np.array([r.x_at(height - 1) for r in rows])
        center = rows[int(np.argmin(np.abs(bottom - (width - 1) / 2)))]
        confidence = min(1.0, len(np.unique(center.points_xy[:, 1])) / n_strips)
    return RowDetection(rows, center, confidence, width, height, bounds, points, exg)


def _grid_rows(grid: RowGrid, points: LocalizationPoints, *, width_px: int, params: GridParams) -> list[CropRow]:
    """The grid's rows that cross the image between its top of support and the bottom, left to right."""
    y_b, y_t = grid.y_bottom_px, grid.y_top_px
    d_b, d_t = float(grid.spacing(y_b)), float(grid.spacing(y_t))
    if not (d_b > params.min_spacing_px and d_t > params.min_spacing_px):
        return []
    c_b, c_t = float(grid.x(0, y_b)), float(grid.x(0, y_t))
    ks = [np.floor((0 - c_b) / d_b), np.ceil((width_px - 1 - c_b) / d_b),
          np.floor((0 - c_t) / d_t), np.ceil((width_px - 1 - c_t) / d_t)]
    # Rows beyond the outermost ones with points of their own are guesses; rows between supported ones are the
    # gaps the regular spacing fills.
    point_k = grid.point_k[np.isfinite(grid.point_k)]
    if not len(point_k):
        return []
    k_min = int(point_k.min())
    per_k = np.bincount((point_k - k_min).astype(np.intp))
    supported = np.flatnonzero(per_k >= params.min_row_points) + k_min
    if not len(supported):
        return []
    k_lo, k_hi = max(int(min(ks)), int(supported[0])), min(int(max(ks)), int(supported[-1]))
    if k_hi < k_lo:
        return []
    k_all = np.arange(k_lo, k_hi + 1)
    xb, xt = grid.x(k_all, y_b), grid.x(k_all, y_t)
    inside = ~((np.maximum(xb, xt) < 0) | (np.minimum(xb, xt) > width_px - 1))
    coeffs = own_fits(grid, points, k_all, params=params)
    slope = (xb - xt) / max(y_b - y_t, 1e-9)  # dx/dy of the chord
    theta = np.arctan2(1.0, slope)
    rho = (xb - slope * y_b) * np.sin(theta)
    # Each row's points: one stable sort by row index, then contiguous slices.
    k_pts = np.where(np.isfinite(grid.point_k), grid.point_k, np.inf)
    order = np.argsort(k_pts, kind="stable")
    xy = np.stack([points.x_px[order], points.y_px[order]], axis=1)
    cuts = np.searchsorted(k_pts[order], np.concatenate([k_all - 0.5, [k_hi + 0.5]]))
    no_fill = np.zeros((0, 2))
    return [CropRow(coeffs[i], (y_t, y_b), float(rho[i]), float(theta[i]), xy[cuts[i]:cuts[i + 1]], no_fill)
            for i in np.flatnonzero(inside)]
