"""Crop-row detection: the paper's pipeline (excess green → binary → strips → localization points → Hough) and
curved-row fitting, composed in `detect_rows(rgb) -> RowDetection`.

Pixel coordinates: x is the image column, y the image row (down), pixel centres at integers.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import cv2
import numpy as np
from numba import njit

from agritwin.perception import row_fallback
from agritwin.perception.confidence import ConfidenceParams, center_agreement, load_confidence, row_contrast
from agritwin.perception.greenness import GreennessParams, binarize, excess_green
from agritwin.perception.hough import HoughParams, hough_lines
from agritwin.perception.pencil import PencilParams, RowPrior, detect_pencil, row_polynomial
from agritwin.perception.row_grid import GridParams, RowGrid, _own_fits_kernel, _unit_steps, fit_row_grid
from agritwin.perception.row_seeds import SeedParams, straight_rows
from agritwin.perception.rowfit import FitParams, eval_curve, fit_rows
from agritwin.perception.small_kernels import distinct_sorted
from agritwin.perception.strips import LocalizationPoints, StripParams, localization_point_sets, strip_bounds


@dataclass(frozen=True)
class RowParams:
    """All parameters of the row detector, one dataclass per stage (the paper's k, G_T, D_T, strip count and Hough
    angle range live in `greenness`, `strips` and `hough`).

    method: "auto" runs "grid" and "pencil" and keeps the more confident one when `confidence.grid` holds the grid's
    model (`row_fallback.choose`), else the pencil's rows when their contrast beats the grid's by auto_margin;
    "pencil" the perspective detector (`pencil.py`); "grid" the strips → Hough → row grid pipeline;
    "paper" the paper's pipeline alone (strips → Hough, one straight row per line). confidence: the calibrated
    model that turns a detection's features into its confidence (all weights 0: the share of strips / height
    bands where the centre row was seen, uncalibrated). consensus: names of setting perturbations
    (`row_fallback.PERTURBATIONS`: another index, band, method) re-run on the frame; the detection whose centre
    row most of the others agree with is kept (`row_fallback.consensus`; none: the detection as it is)."""

    method: Literal["auto", "pencil", "grid", "paper"] = "grid"
    auto_margin: float = 0.0
    consensus: tuple[str, ...] = ()
    pencil: PencilParams = field(default_factory=PencilParams)
    confidence: ConfidenceParams = field(default_factory=ConfidenceParams)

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
    """Rows left to right; `center` is the robot's own row (nearest the image centre-line at the bottom, or the
    prior's own row) or None. confidence in [0, 1]: from the model of `confidence.py` (FIELD_PARAMS': ≥ 0.5
    means right 95 % of the time on held-out photos; below it, a ranking); with no model, the support.
    support: the share of strips (height bands) in which the centre row was seen; contrast: the mask's green
    share along the rows minus between them; cover: the mask's vegetation share; agreement (method "auto"): how
    closely the two detectors' centre rows agree, 1 identical, 0 a tenth of a spacing apart or more."""

    rows: list[CropRow]
    center: CropRow | None
    confidence: float
    width_px: int
    height_px: int
    strip_bounds_px: np.ndarray
    points: LocalizationPoints
    excess_green: np.ndarray | None = None  # the eq. 1 greyscale the rows were found in (for guidance refinement)
    support: float = 0.0
    contrast: float = 0.0
    cover: float = 0.0
    agreement: float = 0.0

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


_DEFAULT_PARAMS = RowParams()

# The setting chosen by cross-validation over crbd-train ∪ crdld-shared (benchmarks/nav_cv.py, 5 folds by photo,
# fold seed 14; in round 3, four of five folds chose it (r3-tk-b0.3: Tukey-weighted own rows in a 0.3 band) and the
# fifth the same with slant_penalty 1.5); in round 4 every fold chose it with bent rows kept where they bend by more
# than 0.06 of the spacing (r4-curved0.06), for photos of fields and cameras never seen. Its confidence weights
# are fitted by benchmarks/nav_confidence_cv.py --truth start0.9 --ship precision --write-weights, so that a
# confidence ≥ 0.5 is right 95 % of the time on photos it was not fitted on (docs/navigation.md). RowParams()
# stays the strips/grid pipeline that the robot's loop and the rendered-frame figures were measured with.
FIELD_PARAMS = RowParams(
    method="pencil",
    pencil=PencilParams(index="exg", threshold="otsu", band_frac=0.3, converge_max=1.1, own_depth_power=3.0,
                        lattice_depth_power=1.0, slant_penalty=1.0, own_prior_weight=0.03, own_tukey=True,
                        bend_min_frac=0.06),
    confidence=load_confidence())  # confidence_field.json, from benchmarks/nav_confidence_cv.py --write-weights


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


def detect_rows(rgb: np.ndarray, params: RowParams | None = None, *, prior: RowPrior | None = None) -> RowDetection:
    """Crop rows of an H×W×3 uint8 RGB frame of any size. prior: what the robot knows of its camera and row
    spacing (`pencil.prior_from_camera`), so its own row is looked for where rows must be (pencil method only)."""
    p = params or _DEFAULT_PARAMS
    rgb = _check_rgb(rgb)
    # Stage results of this frame, shared by the re-detections of the confidence's stability feature (the
    # pencil's shrunk frame, mask and search, the full frame's excess green), so a perturbation pays only for
    # the stages it changes.
    cache: dict = {}

    def again(rgb2: np.ndarray, p2: RowParams) -> RowDetection:
        if rgb2 is not rgb:
            return _detect(rgb2, p2, None, None)
        key = ("detection", p2)
        try:
            if key not in cache:  # the consensus and the stability may ask for the same setting
                cache[key] = _detect(rgb2, p2, None, cache)
        except TypeError:  # params holding an unhashable value (an array): no memo
            return _detect(rgb2, p2, None, cache)
        return cache[key]

    if p.method == "auto" and p.confidence.grid is not None:
        # Each detection by its own calibrated confidence (row_fallback.py), the grid as method "grid" has it.
        pencil = _pencil_rows(rgb, p, prior, cache)
        grid = _strip_rows(rgb, replace(p, method="grid"), exg=_exg(rgb, cache))
        return row_fallback.choose(rgb, pencil, grid, p, again)
    det = _detect(rgb, p, prior, cache)
    if p.consensus:
        det = row_fallback.consensus(rgb, det, p, again, names=p.consensus)
    if any(p.confidence.weights):
        det = row_fallback.scored(rgb, det, p, again, p.confidence)
    return det


def _exg(rgb: np.ndarray, cache: dict | None) -> np.ndarray:
    if cache is None:
        return excess_green(rgb)
    if "exg" not in cache:
        cache["exg"] = excess_green(rgb)
    return cache["exg"]


def _detect(rgb: np.ndarray, p: RowParams, prior: RowPrior | None, cache: dict | None) -> RowDetection:
    """One detection without its calibrated confidence; cache: stage results of this same frame, or None."""
    if p.method == "pencil":
        return _pencil_rows(rgb, p, prior, cache)
    if p.method in ("grid", "paper"):
        return _strip_rows(rgb, p, exg=_exg(rgb, cache))
    if p.method == "auto":
        # Both detectors; the pencil's answer when its lattice holds clearly more contrast on its own mask.
        pencil = _pencil_rows(rgb, p, prior, cache)
        grid = _strip_rows(rgb, p, exg=_exg(rgb, cache))
        det = pencil if pencil.contrast > grid.contrast + p.auto_margin else grid
        return replace(det, agreement=center_agreement(grid, pencil))
    raise ValueError(f"RowParams.method must be 'auto', 'pencil', 'grid' or 'paper', got {p.method!r}")


def _pencil_rows(rgb: np.ndarray, p: RowParams, prior: RowPrior | None, cache: dict | None) -> RowDetection:
    height, width = rgb.shape[:2]
    exg = _exg(rgb, cache)
    bounds = np.array([0, height], np.int64)
    empty = LocalizationPoints(np.zeros(0), np.zeros(0), np.zeros(0, np.int64), np.zeros(0))
    pencil = detect_pencil(rgb, params=p.pencil, prior=prior, cache=cache)
    if pencil is None:
        return RowDetection([], None, 0.0, width, height, bounds, empty, exg)
    rows = []
    no_points = np.zeros((0, 2))
    for i in range(len(pencil.ks)):
        coeffs, y_range = row_polynomial(pencil, i)
        x_top, x_bot = eval_curve(coeffs, y_range[0], y_range), eval_curve(coeffs, y_range[1], y_range)
        # The chord as a Hough-style line: theta the direction from the x axis, rho = x·sin θ − y·cos θ.
        theta = float(np.arctan2(y_range[1] - y_range[0], x_bot - x_top)) % np.pi
        rho = float(x_bot * np.sin(theta) - y_range[1] * np.cos(theta))
        rows.append(CropRow(coeffs, y_range, rho, theta, no_points, no_points))
    center = rows[pencil.center]
    return RowDetection(rows, center, pencil.support, width, height, bounds, empty, exg,
                        support=pencil.support, contrast=pencil.contrast, cover=pencil.cover)


def _strip_rows(rgb: np.ndarray, p: RowParams, *, exg: np.ndarray | None = None) -> RowDetection:
    height, width = rgb.shape[:2]
    exg = excess_green(rgb) if exg is None else exg
    mask = binarize(exg, params=p.greenness)
    bounds = strip_bounds(height, n_strips=p.strips.n_strips)
    n_strips = len(bounds) - 1
    grid_on = p.grid.enabled and p.method == "grid"
    # The grid is fitted through denser localization points than the paper's strips: more strips give each
    # row more support, and the grid's row assignment keeps the extra noise out. Both sets come from one pass.
    counts = (p.strips.n_strips, p.grid.n_strips) if grid_on else (p.strips.n_strips,)
    point_sets = localization_point_sets(mask, counts, params=p.strips)
    points = point_sets[0]
    lines = hough_lines(points.x_px, points.y_px, points.strip, n_strips=n_strips, width_px=width, params=p.hough)
    rows: list[CropRow] = []
    bottom = None
    if p.method == "paper":
        # The paper's result: each Hough line is a straight row.
        y_range = (0.0, float(height - 1))
        for ln in lines:
            s, c = np.sin(ln.theta_rad), np.cos(ln.theta_rad)
            rows.append(CropRow(np.array([c / s, ln.rho_px / s]), y_range, ln.rho_px, ln.theta_rad,
                                np.stack([points.x_px[ln.inliers], points.y_px[ln.inliers]], axis=1),
                                np.zeros((0, 2))))
        rows.sort(key=lambda r: r.x_at(height - 1))
    if grid_on and lines:
        seeds = straight_rows(points, lines, params=p.seeds)
        grid = fit_row_grid(point_sets[1], seeds, height_px=height, mask=mask, params=p.grid)
        if grid is not None:
            rows, bottom = _grid_rows(grid, point_sets[1], width_px=width, params=p.grid)
    if not rows and lines:
        # Without the grid (or when it finds no lattice), each row is fitted on its own.
        bottom = None
        rows = [CropRow(c.coeffs, c.y_range_px, c.line.rho_px, c.line.theta_rad,
                        np.stack([points.x_px[c.point_index], points.y_px[c.point_index]], axis=1),
                        np.stack([c.fill_x_px, c.fill_y_px], axis=1))
                for c in fit_rows(points, lines, n_strips=n_strips, width_px=width, params=p.fit)]
    center, support = None, 0.0
    if rows:
        if bottom is None:
            bottom = np.array([r.x_at(height - 1) for r in rows])
        center = rows[int(np.argmin(np.abs(bottom - (width - 1) / 2)))]
        support = min(1.0, len(distinct_sorted(center.points_xy[:, 1])) / n_strips)
    contrast = row_contrast(mask, rows)
    return RowDetection(rows, center, support, width, height, bounds, points, exg, support=support,
                        contrast=contrast, cover=float(cv2.mean(mask)[0]))


def _grid_rows(grid: RowGrid, points: LocalizationPoints, *, width_px: int,
               params: GridParams) -> tuple[list[CropRow], np.ndarray | None]:
    """The grid's rows that cross the image between its top of support and the bottom, left to right, and their
    columns at the bottom."""
    n_rows, coeffs, rho, theta, xy, cuts, bottom = _grid_rows_kernel(
        np.asarray(grid.coeffs, np.float64), float(grid.y_bottom_px), float(grid.y_top_px), grid.point_k,
        points.x_px, points.y_px, float(width_px), float(params.min_spacing_px), int(params.min_row_points),
        float(params.own_fit_min_points), float(params.own_fit_prior_weight), _unit_steps(params.prior_samples),
        float(params.own_fit_max_dev_frac))
    if n_rows == 0:
        return [], None
    y_range = (float(grid.y_top_px), float(grid.y_bottom_px))
    no_fill = np.zeros((0, 2))
    rho_l, theta_l, cuts_l = rho.tolist(), theta.tolist(), cuts.tolist()
    rows = [CropRow(coeffs[i], y_range, rho_l[i], theta_l[i], xy[cuts_l[i]:cuts_l[i + 1]], no_fill)
            for i in range(n_rows)]
    return rows, bottom


@njit(cache=True, nogil=True)
def _grid_rows_kernel(grid_coeffs, y_b, y_t, point_k, px, py, width_px, min_spacing_px, min_row_points,
                      own_fit_min_points, own_fit_prior_weight, unit_steps, own_fit_max_dev_frac):
    """Rows of the grid to report: their polynomials (own fits), Hough-style lines of their chords, their points
    (grouped by row, ascending within a row, with cuts) and their bottom columns. Zero rows: none to report."""
    c_b, t, q, d_b, g, q_k = (grid_coeffs[0], grid_coeffs[1], grid_coeffs[2], grid_coeffs[3], grid_coeffs[4],
                              grid_coeffs[5])
    none = (0, np.zeros((0, 3)), np.zeros(0), np.zeros(0), np.zeros((0, 2)), np.zeros(1, np.int64), np.zeros(0))
    yp_t = y_t - y_b
    d_t = d_b + g * yp_t
    if not (d_b > min_spacing_px and d_t > min_spacing_px):
        return none
    c_t = c_b + t * yp_t + q * yp_t**2
    k_min_img = min(np.floor((0 - c_b) / d_b), np.floor((0 - c_t) / d_t))
    k_max_img = max(np.ceil((width_px - 1 - c_b) / d_b), np.ceil((width_px - 1 - c_t) / d_t))
    # Rows beyond the outermost ones with points of their own are guesses; rows between supported ones are the
    # gaps the regular spacing fills.
    k_lo_pts, k_hi_pts = np.inf, -np.inf
    for k in point_k:
        if np.isfinite(k):
            k_lo_pts, k_hi_pts = min(k_lo_pts, k), max(k_hi_pts, k)
    if not np.isfinite(k_lo_pts):
        return none
    per_k = np.zeros(int(k_hi_pts - k_lo_pts) + 1, np.int64)
    for k in point_k:
        if np.isfinite(k):
            per_k[int(k - k_lo_pts)] += 1
    sup_lo, sup_hi = -1, -1
    for j in range(len(per_k)):
        if per_k[j] >= min_row_points:
            sup_hi = j
            if sup_lo < 0:
                sup_lo = j
    if sup_lo < 0:
        return none
    k_lo = max(k_min_img, k_lo_pts + sup_lo)
    k_hi = min(k_max_img, k_lo_pts + sup_hi)
    if k_hi < k_lo:
        return none
    n_all = int(k_hi - k_lo) + 1
    k_all = np.empty(n_all)
    for r in range(n_all):
        k_all[r] = k_lo + r
    polys = _own_fits_kernel(grid_coeffs, y_b, y_t, point_k, px, py, k_all, own_fit_min_points,
                             own_fit_prior_weight, unit_steps, own_fit_max_dev_frac)
    shown = np.zeros(n_all, np.bool_)
    rho, theta = np.empty(n_all), np.empty(n_all)
    for r in range(n_all):
        k = k_all[r]
        xb = c_b + k * d_b
        xt = c_b + t * yp_t + q * yp_t**2 + k * (d_b + g * yp_t + q_k * yp_t**2)
        shown[r] = not (max(xb, xt) < 0 or min(xb, xt) > width_px - 1)
        slope = (xb - xt) / max(y_b - y_t, 1e-9)  # dx/dy of the chord
        theta[r] = np.arctan2(1.0, slope)
        rho[r] = (xb - slope * y_b) * np.sin(theta[r])
    # Each shown row's points, in index order, one block per row.
    row_of = np.full(n_all, -1, np.int64)
    n_shown = 0
    for r in range(n_all):
        if shown[r]:
            row_of[r] = n_shown
            n_shown += 1
    index = np.empty(n_shown, np.int64)
    for r in range(n_all):
        if shown[r]:
            index[row_of[r]] = r
    label = np.full(len(px), -1, np.int64)
    cuts = np.zeros(n_shown + 1, np.int64)
    for i in range(len(px)):
        if np.isfinite(point_k[i]):
            r = int(point_k[i] - k_lo)
            if 0 <= r < n_all and row_of[r] >= 0:
                label[i] = row_of[r]
                cuts[row_of[r] + 1] += 1
    for r in range(n_shown):
        cuts[r + 1] += cuts[r]
    xy = np.empty((cuts[-1], 2))
    fill = cuts[:-1].copy()
    for i in range(len(px)):
        if label[i] >= 0:
            xy[fill[label[i]], 0], xy[fill[label[i]], 1] = px[i], py[i]
            fill[label[i]] += 1
    coeffs = np.empty((n_shown, 3))
    for j in range(n_shown):
        for i in range(3):
            coeffs[j, i] = polys[index[j], i]
    # Every row is a quadratic valid down to the bottom row y_b.
    bottom = coeffs[:, 0] * (y_b * y_b) + coeffs[:, 1] * y_b + coeffs[:, 2]
    return n_shown, coeffs, rho[index].copy(), theta[index].copy(), xy, cuts, bottom
