"""The perspective row detector: crop rows as a pencil of lines through one vanishing point, evenly spaced where
they meet the image bottom, then each row bent to follow its own plants.

Why a pencil: on flat ground a camera sees parallel, evenly spaced rows as lines that meet at one point and cross
the bottom image row at equal steps. Two numbers fix the pencil (its slant `a`, the bottom column drift per pixel
up, and its convergence `g`, 1 / height of the vanishing point above the bottom), so every vegetation pixel of the
frame votes at once, and gaps, weeds between rows and one bad strip cannot pull a row away. With `u` the height
above the bottom row and `cx` the centre column, a line of the pencil with bottom column `b` is
`x(u) = b·(1 − g·u) + g·u·cx + a·u`; a pixel (x, u) lies on the line with `b = (x − g·u·cx − a·u) / (1 − g·u)`.
1. vegetation index (normalised chromaticity is shadow-proof: it divides by brightness), per-image threshold;
2. the pencil (a, g) whose bottom-column histogram of the mask is most concentrated (Σ P², coarse then fine);
3. the row lattice: along every pencil line the green share F(b); the spacing and phase whose comb of lines holds
   the most green against the lines ⅓, ½ and ⅔ of the way to the next row (a spacing 2× or 3× the true one sees
   rows at those places, so it loses);
4. the lattice as one linear model (row k: x = A + k·B + u·(C + k·D)) refitted by least squares through the
   pixels near its rows, then each row refitted through its own pixels (a robust line, pulled to the lattice),
   far pixels weighing more: they are fewer and fix the direction.
Everything runs at a fixed working width (the frame is shrunk first), so the cost does not grow with the frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

from agritwin.perception.pencil_lattice import best_lattice, refine_lattice
from agritwin.perception.pencil_rows import own_rows, row_support
from agritwin.perception.pencil_search import line_profiles, search_pencil

INDEX_SCALE = 255.0


@dataclass(frozen=True)
class PencilParams:
    """index: vegetation index. "exg" 2G − R − B; "nexg" the same on chromaticities (÷ R+G+B, shadow-proof);
    "exgr" chromatic excess green minus excess red (ExG − 1.4r + g), which also rejects reddish soil and straw.
    threshold: "otsu" per image (floored at min_index), or "fixed" at min_index. min_index: the lowest index
    value that can be a plant (chromaticity units; exg in grey levels / 255). chroma_floor_grey: added to R+G+B
    so near-black pixels do not get a random chromaticity.
    work_width_px: frames are shrunk to this width first, by shrink (see `shrink_frame`). region_frac: the lower part of the frame that fixes the
    pencil (rows there are the robot's; the far field merges). n_slant / slant_max: the pencil slant grid (bottom
    column drift per pixel up). n_converge / converge_max: the convergence grid, g·H (0: parallel rows; 1: the
    vanishing point at the top row). max_vp_frac: pixels with g·u beyond this are too near the vanishing point.
    fine_steps: the fine search around the best coarse cell (±1 cell, this many steps each way).
    slant_penalty: the search's score is divided by (1 + slant_penalty·|a|): a camera on a robot driving along
    its rows sees the row through its centre column nearly upright (0: no preference, any camera).
    spacing_min_frac / spacing_max_frac: the lattice spacing at the bottom (fraction of the width).
    min_coverage_frac: a pencil line counts where it crosses at least this share of the region's height.
    band_frac: a pixel belongs to a row within this fraction of the spacing of its line.
    fit_region_frac / refine_rounds: the lattice's least squares uses the pixels below this share of the height,
    in this many rounds of row assignment; shared_bend: it fits a bend shared by every row (curved fields).
    own_degree / own_prior_weight: each row is then refitted through its own pixels as a polynomial of this
    degree in u (0: the lattice line as it is), pulled to its lattice line with this weight (share of its pixels),
    through the pixels below own_region_frac of the height (and below the vanishing point), each weighted by
    (bottom spacing / local spacing)^own_depth_power (1: every ground distance counts alike; more: the far
    pixels, which fix the direction, count more); lattice_depth_power: the same weight in the lattice fit.
    own_tukey: weigh each pixel of a row's own fit by Tukey's biweight of its distance in the band (a leaf at
    the band's edge pulls less than one on the row; False: all alike). own_band_frac: the band of the own fits
    (0: band_frac).
    bend_min_frac / bend_prior_weight: with bend_min_frac > 0 (and own_degree 1) each row is also fitted as a
    quadratic (pulled to its lattice line with bend_prior_weight) and the quadratic is kept where it bends away from
    its chord by more than this fraction of the bottom spacing (curved rows), the straight fit elsewhere.
    min_bend_pixels: fewest pixels for a frame to have rows at all, and for the least squares.
    support_bands: height bands for the support feature (share of bands where the centre row has plants).
    """

    index: Literal["exg", "nexg", "exgr"] = "nexg"
    threshold: Literal["otsu", "fixed"] = "otsu"
    min_index: float = 0.05
    chroma_floor_grey: float = 30.0
    work_width_px: int = 128
    shrink: Literal["area", "box_linear"] = "area"
    region_frac: float = 0.7
    n_slant: int = 13
    slant_max: float = 1.2
    n_converge: int = 9
    converge_max: float = 1.3
    max_vp_frac: float = 0.92
    fine_steps: int = 2
    slant_penalty: float = 0.0
    spacing_min_frac: float = 0.08
    spacing_max_frac: float = 0.7
    min_coverage_frac: float = 0.25
    band_frac: float = 0.3
    fit_region_frac: float = 0.85
    refine_rounds: int = 4
    shared_bend: bool = False
    own_degree: int = 1
    own_prior_weight: float = 0.1
    own_region_frac: float = 1.0
    own_depth_power: float = 2.0
    own_tukey: bool = False
    own_band_frac: float = 0.0
    lattice_depth_power: float = 0.0
    bend_min_frac: float = 0.0
    bend_prior_weight: float = 0.3
    min_bend_pixels: int = 30
    support_bands: int = 10


@dataclass(frozen=True)
class RowPrior:
    """What the robot knows of its camera and field, in pixels of the full frame: the pencil's convergence g·H
    and the row spacing at the bottom row, each with a relative tolerance; own_row_px: where the robot's own row
    crosses the bottom row (its centre-line when it straddles the row). Build it with `prior_from_camera`."""

    converge: float
    spacing_px: float
    own_row_px: float
    tolerance_frac: float = 0.25


@dataclass(frozen=True)
class Pencil:
    """The detected row lattice in working-frame pixels: row k at height u above the bottom row is
    x_k(u) = A + k·B + u·(C + k·D) + E·u² (model = A…E; B the spacing at the bottom, D its change per pixel up).

    ks: the lattice indices of the rows that cross the frame; rows_u: each row's own x(u) = r0 + r1·u + r2·u²
    (refitted through its own pixels, n × 3, lowest power first); center: the position in ks of the robot's own row;
    contrast: the lattice's comb contrast (green share on rows minus off rows); support: share of height bands
    where the centre row has plants; cover: the mask's vegetation share; scale: full-frame pixels per working
    pixel; u_top: the highest u where rows are reported (below the vanishing point)."""

    model: np.ndarray
    ks: np.ndarray
    rows_u: np.ndarray
    center: int
    contrast: float
    support: float
    cover: float
    scale: float
    u_top: float
    width_px: int
    height_px: int
    mask: np.ndarray


def vegetation_mask(rgb: np.ndarray, *, params: PencilParams) -> np.ndarray:
    """0/1 uint8 mask of the (already shrunk) frame: index above the per-image threshold."""
    f = rgb.astype(np.float32)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    if params.index == "exg":
        v = (2 * g - r - b) / INDEX_SCALE
    else:
        s = r + g + b + params.chroma_floor_grey
        v = (2 * g - r - b) / s
        if params.index == "exgr":
            v = v - (1.4 * r - g) / s
        elif params.index != "nexg":
            raise ValueError(f"pencil index must be 'exg', 'nexg' or 'exgr', got {params.index!r}")
    # Index values to grey levels over [−1, 1] (outside it: surely soil / surely plant), for Otsu's histogram.
    grey = np.clip((v + 1.0) * 127.5, 0, 255).astype(np.uint8)
    floor = (params.min_index + 1.0) * 127.5
    if params.threshold == "otsu":
        k, _ = cv2.threshold(grey, 0, 1, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
        k = max(float(k), floor)
    elif params.threshold == "fixed":
        k = floor
    else:
        raise ValueError(f"pencil threshold must be 'otsu' or 'fixed', got {params.threshold!r}")
    _, mask = cv2.threshold(grey, k, 1, cv2.THRESH_BINARY)
    return mask


def shrink_frame(rgb: np.ndarray, size: tuple[int, int], *, method: str) -> np.ndarray:
    """The frame shrunk to size (width, height). "area": OpenCV's pixel-area average; "box_linear": a box blur
    as wide as the shrink factor, then bilinear sampling (nearly the same image: OpenCV's area average at a
    non-integer factor took a fifth of the detector's time, the blur and the sampling a quarter of that)."""
    height, width = rgb.shape[:2]
    if size == (width, height):
        return rgb
    if method == "area":
        return cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)
    if method == "box_linear":
        k = max(1, int(round(width / size[0])))
        src = cv2.blur(rgb, (k, k)) if k > 1 else rgb
        return cv2.resize(src, size, interpolation=cv2.INTER_LINEAR)
    raise ValueError(f"pencil shrink must be 'area' or 'box_linear', got {method!r}")


# The fields of PencilParams that the frame → mask → pencil → comb stages read; the others (FIT_FIELDS) act only
# after the comb. Re-detections of one frame that differ only in FIT_FIELDS share the first stages (`cache`).
SHRINK_FIELDS = ("work_width_px", "shrink")
MASK_FIELDS = SHRINK_FIELDS + ("index", "threshold", "min_index", "chroma_floor_grey", "min_bend_pixels")
SEARCH_FIELDS = MASK_FIELDS + ("region_frac", "n_slant", "slant_max", "n_converge", "converge_max", "max_vp_frac",
                               "fine_steps", "slant_penalty", "spacing_min_frac", "spacing_max_frac",
                               "min_coverage_frac")
FIT_FIELDS = ("band_frac", "fit_region_frac", "refine_rounds", "shared_bend", "own_degree", "own_prior_weight",
              "own_region_frac", "own_depth_power", "own_tukey", "own_band_frac", "lattice_depth_power",
              "bend_min_frac", "bend_prior_weight", "support_bands")


def _key(stage: str, params: PencilParams, fields: tuple[str, ...], *extra) -> tuple:
    return (stage,) + tuple(getattr(params, f) for f in fields) + extra


def _cached(cache: dict | None, key: tuple, compute):
    if cache is None:
        return compute()
    if key not in cache:
        cache[key] = compute()
    return cache[key]


def _mask_pixels(rgb: np.ndarray, params: PencilParams, cache: dict | None):
    """The shrunk frame's vegetation mask and its pixels (x, u above the bottom row), or None: too few pixels."""
    height, width = rgb.shape[:2]
    ws = max(8, min(width, params.work_width_px))
    hs = max(8, int(round(height / (width / ws))))
    small = _cached(cache, _key("shrink", params, SHRINK_FIELDS),
                    lambda: shrink_frame(rgb, (ws, hs), method=params.shrink))
    mask = vegetation_mask(small, params=params)
    ys, xs = np.nonzero(mask)
    if len(xs) < params.min_bend_pixels:
        return None
    return mask, xs.astype(np.float64), (hs - 1 - ys).astype(np.float64)


def _search(rgb: np.ndarray, params: PencilParams, prior: RowPrior | None, cache: dict | None):
    """The stages up to the comb: (mask, x, u, slant, convergence, spacing, phase, contrast, own_b), or None."""
    pixels = _cached(cache, _key("mask", params, MASK_FIELDS), lambda: _mask_pixels(rgb, params, cache))
    if pixels is None:
        return None
    mask, x, u = pixels
    hs, ws = mask.shape
    scale = rgb.shape[1] / ws
    cx = (ws - 1) / 2.0
    u_region = params.region_frac * (hs - 1)
    slants = np.linspace(-params.slant_max, params.slant_max, params.n_slant)
    converges = np.linspace(0.0, params.converge_max, params.n_converge) / (hs - 1)
    spacing_lo, spacing_hi = params.spacing_min_frac * ws, params.spacing_max_frac * ws
    own_b = np.nan
    if prior is not None:
        tol = prior.tolerance_frac
        g0 = prior.converge / (hs - 1)
        converges = np.linspace(g0 * (1 - tol), g0 * (1 + tol), params.n_converge)
        spacing_lo = max(spacing_lo, prior.spacing_px / scale * (1 - tol))
        spacing_hi = min(spacing_hi, prior.spacing_px / scale * (1 + tol))
        own_b = (prior.own_row_px + 0.5) / scale - 0.5
    if spacing_hi <= spacing_lo:
        return None
    # The search and the profiles see only the region's pixels (those above it are skipped inside, one by one).
    low = u <= u_region
    xr, ur = x[low], u[low]
    a, g = search_pencil(xr, ur, cx, u_region, slants, converges, params.max_vp_frac, int(params.fine_steps), ws,
                         params.min_coverage_frac, float(params.slant_penalty))
    n_bins = 3 * ws
    green, seen = line_profiles(xr, ur, float(ws), float(hs), cx, a, g, u_region, params.max_vp_frac, n_bins)
    coverage = seen / max(1.0, np.max(seen))
    share = np.where(coverage >= params.min_coverage_frac, green / np.maximum(seen, 1.0), np.nan)
    lattice = best_lattice(share, float(ws), spacing_lo, spacing_hi, own_b)
    if lattice is None:
        return None
    return (mask, x, u, a, g) + tuple(lattice) + (own_b,)


def detect_pencil(rgb: np.ndarray, *, params: PencilParams, prior: RowPrior | None = None,
                  cache: dict | None = None) -> Pencil | None:
    """The row pencil of an H×W×3 uint8 frame, or None when there is no lattice (no plants, no rows).
    cache: a dict kept for re-detections of this same frame (the stages before the comb are shared by settings
    that agree on their fields), or None."""
    height, width = rgb.shape[:2]
    found = _cached(cache, _key("search", params, SEARCH_FIELDS, prior), lambda: _search(rgb, params, prior, cache))
    if found is None:
        return None
    mask, x, u, a, g, spacing, phase, contrast, own_b = found
    hs, ws = mask.shape
    scale = width / ws
    cx = (ws - 1) / 2.0
    u_region = params.region_frac * (hs - 1)
    cover = float(len(x)) / (ws * hs)
    # The lattice as the linear model x_k(u) = A + k·B + u·(C + k·D) + E·u², refined through the pixels.
    model0 = np.array([phase, spacing, a + g * cx - g * phase, -g * spacing, 0.0])
    u_top = min(float(hs - 1), params.max_vp_frac / g if g > 0 else float(hs - 1))
    u_fit = min(u_top, params.fit_region_frac * (hs - 1))
    model, used = refine_lattice(x, u, model0, u_fit, params.band_frac, params.refine_rounds,
                                 params.min_bend_pixels, params.shared_bend, params.lattice_depth_power)
    if used == 0 or not _model_ok(model, u_region):
        model = model0
    if model[3] < 0:
        # Below the refined vanishing point (u = −B / D) only.
        u_top = min(float(hs - 1), params.max_vp_frac * model[1] / -model[3])
    ks = _rows_in_frame(model, float(ws), u_region)
    if len(ks) == 0:
        return None
    if params.own_degree > 0:
        u_own = min(u_top, params.own_region_frac * (hs - 1))
        own_band = params.own_band_frac if params.own_band_frac > 0 else params.band_frac
        rows_u = own_rows(x, u, model, ks.astype(np.float64), u_own, own_band, int(params.own_degree),
                          params.refine_rounds, params.min_bend_pixels, params.own_prior_weight,
                          params.own_depth_power, params.own_tukey)
        if params.bend_min_frac > 0 and params.own_degree == 1:
            bent = own_rows(x, u, model, ks.astype(np.float64), u_own, own_band, 2, params.refine_rounds,
                            params.min_bend_pixels, params.bend_prior_weight, params.own_depth_power,
                            params.own_tukey)
            # A quadratic's largest distance from its chord over [0, u_own] is |r2|·u_own² / 4.
            curved = np.abs(bent[:, 2]) * u_own * u_own / 4.0 > params.bend_min_frac * model[1]
            rows_u = np.where(curved[:, None], bent, rows_u)
    else:
        rows_u = np.stack([model[0] + ks * model[1], model[2] + ks * model[3], np.full(len(ks), model[4])], axis=1)
    own = cx if not np.isfinite(own_b) else own_b
    c = int(np.argmin(np.abs(rows_u[:, 0] - own)))
    support = row_support(x, u, model, float(ks[c]), params.band_frac, u_region, params.support_bands)
    return Pencil(model, ks, rows_u, c, contrast, support, cover, scale, u_top, width, height, mask)


def _model_ok(model: np.ndarray, u_region: float) -> bool:
    """A lattice whose rows meet above the region that fixed the pencil (rows crossing inside it are no field's)."""
    return bool(np.all(np.isfinite(model)) and model[1] > 1.0 and model[1] + u_region * model[3] > 0.0)


def _rows_in_frame(model: np.ndarray, ws: float, u_region: float) -> np.ndarray:
    """Lattice indices of the rows that cross the frame in the lower region."""
    u = np.linspace(0.0, u_region, 8)
    spacing = model[1] + u * model[3]
    base = model[0] + u * model[2] + model[4] * u * u
    k_lo = int(np.floor(np.min(-base / spacing))) - 1
    k_hi = int(np.ceil(np.max((ws - 1 - base) / spacing))) + 1
    ks = np.arange(k_lo, k_hi + 1)
    xs = base[None, :] + ks[:, None] * spacing[None, :]
    inside = np.any((xs >= 0) & (xs <= ws - 1), axis=1)
    return ks[inside]


def row_x(model: np.ndarray, k, u):
    """Column (working pixels) of lattice row k at height u above the bottom row."""
    return model[0] + k * model[1] + u * (model[2] + k * model[3]) + model[4] * u * u


def row_polynomial(pencil: Pencil, i: int) -> tuple[np.ndarray, tuple[float, float]]:
    """Row i of the pencil as x(y) in full-frame pixels: quadratic coefficients (np.polyval order), its y range.
    Exact: the working frame's u = α + β·y and x = s·x_small + (s − 1)/2 are affine maps of the full frame's."""
    hs = pencil.mask.shape[0]
    p0, p1, e = pencil.rows_u[i]
    sy = pencil.height_px / hs
    beta = -1.0 / sy
    alpha = hs - 0.5 - 0.5 / sy
    s = pencil.scale
    c0 = p0 + p1 * alpha + e * alpha * alpha
    c1 = p1 * beta + 2 * e * alpha * beta
    c2 = e * beta * beta
    coeffs = np.array([s * c2, s * c1, s * c0 + 0.5 * s - 0.5])
    y_top = (hs - 1 - pencil.u_top + 0.5) * sy - 0.5
    return coeffs, (float(y_top), float(pencil.height_px - 1))


def prior_from_camera(camera, *, row_spacing_m: float, lateral_offset_m: float = 0.0) -> RowPrior:
    """The pencil a camera on a robot parallel to its rows must see: rows of a flat field, row_spacing_m apart,
    the robot's own row lateral_offset_m to its left (0: straddling it)."""
    h = camera.height_px
    # Two ground points far along and near the own row give the vanishing point; the bottom row's ground depth
    # gives the spacing in pixels.
    bottom = camera.pixels_to_ground(np.array([[camera.cx, h - 1.0]]))[0]
    near = bottom[0]
    far = near + 1000.0
    pts, _ = camera.ground_to_pixels(np.array([[near, lateral_offset_m], [far, lateral_offset_m],
                                               [near, lateral_offset_m + row_spacing_m]]))
    v_vp = pts[1, 1]
    converge = (h - 1) / max(1e-6, (h - 1) - v_vp)
    return RowPrior(converge=float(converge), spacing_px=float(abs(pts[2, 0] - pts[0, 0])),
                    own_row_px=float(pts[0, 0]))
