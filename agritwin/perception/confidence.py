"""A calibrated confidence for a row detection: a logistic model on a few features of the detection.

The weights are chosen by cross-validation over crbd-train ∪ crdld-shared (`benchmarks/nav_cv.py`, folds by photo)
and stored in `ConfidenceParams`; the fit itself (`fit_logistic`) is here so the benchmark and the constants agree.
Features (all scale-free, so any image size works): the detector's own support measure (share of heights where
the centre row was seen), the lattice contrast of the mask along the rows against between them, the vegetation
cover of the mask, the number of rows found (capped), and how far the centre row's bottom is from the image
centre-line as a fraction of the row spacing, and (method "auto") how closely two unlike detectors agree on the
centre row: the strips pipeline and the pencil fail in different ways, so agreement is strong evidence; the
centre row's lean (|dx/dy| over the lower part of the frame: a robot driving along its row sees its own row nearly
upright, so a strongly leaning one is more often a wrong row or a wrong direction), and the rows' convergence (the
frame height over the height of their vanishing point, from how the rows' slopes change across the frame: a
camera looking ahead over a field sees rows converge; parallel or diverging rows are more often a false lattice),
(issue 14, round 5) how much of the centre row lies on green (`on_green`), and (issue 14, round 3) the centre
row's stability: the share of re-detections on perturbed inputs (another vegetation index, another row band, the
paper's pipeline, ...; `row_fallback.py`) that find the same row.

The field weights live in `confidence_field.json` next to this module, written by
`benchmarks/nav_confidence_cv.py --write-weights` (re-run it after any change to the detector).
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agritwin.perception.row_columns import mask_contrast

FEATURE_NAMES = ("support", "contrast", "cover", "n_rows", "center_off", "agreement", "lean", "converge",
                 "on_green", "stability")  # stability last: the benchmark swaps it per perturbation choice
FIELD_WEIGHTS_PATH = Path(__file__).with_name("confidence_field.json")
MAX_ROWS_FEATURE = 6.0
MAX_LEAN = 2.0  # |dx/dy|; beyond it a row lies closer to horizontal than to upright
CONVERGE_RANGE = (-1.0, 2.0)  # frame heights over vanishing-point height; clipped so a stray row cannot dominate
LEAN_REGION_FRAC = 0.4  # the lower part of the frame where lean and convergence are read (the robot's rows)
ON_GREEN_REGION_FRAC = 0.6  # the lower part of the frame where the centre row is checked against the green
ON_GREEN_SAMPLES = 12
ON_GREEN_HALF_WIDTH_PX = 2  # each sample: the mean excess green of 5 pixels across the row
ON_GREEN_MIN_EXG = 1.0  # the floor of the frame's mean excess green (an all-soil frame has none)
L2_PENALTY = 1e-3
NEWTON_STEPS = 50


@dataclass(frozen=True)
class ConfidenceParams:
    """bias and weights (order of FEATURE_NAMES) of the logistic model; chosen by `benchmarks/nav_confidence_cv.py`.
    perturbations: the names (`row_fallback.PERTURBATIONS`) of the re-detections whose agreement with the centre
    row is the stability feature; none: stability 0 and no extra cost. grid: the model of the strips/grid
    detector's confidence, used by method "auto" to choose between the detectors (None: auto keeps the pencil's
    contrast rule)."""

    bias: float = 0.0
    weights: tuple[float, ...] = (0.0,) * len(FEATURE_NAMES)
    perturbations: tuple[str, ...] = ()
    grid: ConfidenceParams | None = None

    def __post_init__(self):
        # Weights stored for an older feature list would silently pair with the wrong features.
        if len(self.weights) != len(FEATURE_NAMES):
            raise ValueError(f"ConfidenceParams needs {len(FEATURE_NAMES)} weights ({', '.join(FEATURE_NAMES)}), "
                             f"got {len(self.weights)}")


def load_confidence(path: Path = FIELD_WEIGHTS_PATH) -> ConfidenceParams:
    """The ConfidenceParams stored as JSON ({"bias", "weights", "perturbations", "grid": {...} | null})."""
    try:
        data = json.loads(Path(path).read_text())
        return _from_dict(data)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"confidence weights {path}: {exc}") from None


def _from_dict(d: dict) -> ConfidenceParams:
    return ConfidenceParams(bias=float(d["bias"]), weights=tuple(float(v) for v in d["weights"]),
                            perturbations=tuple(str(v) for v in d.get("perturbations", ())),
                            grid=_from_dict(d["grid"]) if d.get("grid") else None)


def confidence_dict(p: ConfidenceParams) -> dict:
    """The JSON form `load_confidence` reads."""
    return {"bias": round(p.bias, 6), "weights": [round(v, 6) for v in p.weights],
            "perturbations": list(p.perturbations), "grid": confidence_dict(p.grid) if p.grid else None}


def confidence_features(det, *, stability: float = 0.0) -> np.ndarray:
    """The features of a RowDetection (a fixed-length float vector, FEATURE_NAMES order); stability from
    `row_fallback.stability` (0 when not measured)."""
    if det.center is None:
        return np.array([0.0, 0.0, det.cover, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    y_bottom = det.height_px - 1.0
    y_up = (1.0 - LEAN_REGION_FRAC) * y_bottom
    x_bottom = np.array([r.x_at(y_bottom) for r in det.rows])
    slopes = (x_bottom - np.array([r.x_at(y_up) for r in det.rows])) / max(y_bottom - y_up, 1.0)  # dx/dy
    c = det.center_index
    spacing = float(np.median(np.diff(x_bottom))) if len(x_bottom) > 1 else float(det.width_px)
    off = abs(x_bottom[c] - (det.width_px - 1) / 2) / max(spacing, 1.0)
    converge = 0.0
    if len(x_bottom) > 1 and np.ptp(x_bottom) > 1.0:
        # Rows through one vanishing point v above the bottom have dx/dy = (x_bottom − x_vp) / v: the slope's
        # change across the frame is 1 / v, and height / v says how far up the frame they meet.
        xc = x_bottom - x_bottom.mean()
        converge = float(np.dot(xc, slopes - slopes.mean()) / np.dot(xc, xc)) * det.height_px
    return np.array([det.support, det.contrast, det.cover, min(len(det.rows), MAX_ROWS_FEATURE) / MAX_ROWS_FEATURE,
                     min(off, 1.0), det.agreement, min(abs(float(slopes[c])), MAX_LEAN),
                     float(np.clip(converge, *CONVERGE_RANGE)), on_green(det), float(stability)])


def on_green(det) -> float:
    """Share of the centre row's samples over the lower part of the frame that lie on more excess green than the
    frame's mean. A row traced through soil between two rows (a lattice off by half a spacing, a false direction)
    lies on bare ground for much of its length; the robot's own row, even sparse, mostly on leaves. 0 without
    a centre row or an excess-green image."""
    exg = det.excess_green
    if det.center is None or exg is None:
        return 0.0
    h, w = exg.shape
    thr = max(float(exg.mean()), ON_GREEN_MIN_EXG)
    ys = np.linspace(h - 1, (1.0 - ON_GREEN_REGION_FRAC) * (h - 1), ON_GREEN_SAMPLES)
    xs = np.round(np.asarray(det.center.x_at(ys), float)).astype(np.int64)
    yi = np.round(ys).astype(np.int64)
    inside = (xs >= 0) & (xs < w)
    if not inside.any():
        return 0.0
    on = [exg[y, max(x - ON_GREEN_HALF_WIDTH_PX, 0):x + ON_GREEN_HALF_WIDTH_PX + 1].mean() > thr
          for x, y in zip(xs[inside], yi[inside])]
    return float(np.mean(on))


def calibrated(features: np.ndarray, params: ConfidenceParams) -> float:
    z = params.bias + float(np.dot(np.asarray(params.weights), features))
    return float(1.0 / (1.0 + np.exp(-z)))


def fit_for_precision(features: np.ndarray, labels: np.ndarray, *, precision: float, inner_folds: int = 5,
                      seed: int = 0, min_confident: int = 10) -> np.ndarray:
    """Logistic weights whose bias is moved so that 0.5 means "on photos not used for the fit, the detections at
    ≥ 0.5 were hits at least `precision` of the time" (the loop must be able to trust a confident row).
    The cut is chosen on inner out-of-fold scores (folds by row, seeded; `_precise_prefix`): a cut read off the
    fit's own training scores is optimistic at the top, where few photos decide it (round 4: 95 % in sample,
    86 % held out). The share of out-of-fold photos above that cut is carried over to the model fitted on all
    photos as a quantile of its scores. With no cut that meets the precision on at least `min_confident` photos (a cut that one or two
    lucky photos decide is no evidence), nothing reaches 0.5."""
    x, y = np.asarray(features, float), np.asarray(labels, bool)
    w = fit_logistic(x, y)
    oof = np.zeros(len(y))
    fold = np.empty(len(y), np.int64)
    fold[np.random.default_rng(seed).permutation(len(y))] = np.arange(len(y)) % inner_folds
    for j in range(inner_folds):
        wj = fit_logistic(x[fold != j], y[fold != j])
        oof[fold == j] = wj[0] + x[fold == j] @ wj[1:]
    n_sure = _precise_prefix(oof, y, precision, min_confident)
    z = w[0] + x @ w[1:]
    if n_sure < min_confident:
        w[0] -= float(np.max(z)) + 1.0
        return w
    ranked = np.sort(z)[::-1]
    lo = ranked[n_sure] if n_sure < len(z) else ranked[-1] - 1.0
    w[0] -= (ranked[n_sure - 1] + lo) / 2
    return w


def _precise_prefix(score: np.ndarray, y: np.ndarray, precision: float, min_count: int) -> int:
    """How many of the highest scores are hits at least `precision` of the time: the photos ranked above the
    first point (from min_count photos on) where the running share of hits falls below `precision`, ties kept
    together; 0 when it falls below at once. Not the longest such prefix: that is the best of many noisy
    cuts, optimistic on new photos (held out 92.3 % at a 95 % target, against 95.4 % for this one;
    docs/navigation.md)."""
    order = np.argsort(-score, kind="stable")
    prec = np.cumsum(y[order]) / np.arange(1, len(y) + 1)
    below = np.nonzero(prec[min_count - 1:] < precision)[0]
    n = len(y) if len(below) == 0 else min_count - 1 + int(below[0])
    while 0 < n < len(y) and score[order[n]] == score[order[n - 1]]:
        n -= 1
    return n


def fit_logistic(features: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Bias and weights of an L2-regularised logistic regression (Newton's method): P(hit | features)."""
    x = np.column_stack([np.ones(len(features)), np.asarray(features, float)])
    y = np.asarray(labels, float)
    w = np.zeros(x.shape[1])
    reg = L2_PENALTY * len(y) * np.eye(x.shape[1])
    reg[0, 0] = 0.0
    for _ in range(NEWTON_STEPS):
        p = 1.0 / (1.0 + np.exp(-(x @ w)))
        grad = x.T @ (p - y) + reg @ w
        hess = (x * (p * (1 - p))[:, None]).T @ x + reg + 1e-9 * np.eye(x.shape[1])
        step = np.linalg.solve(hess, grad)
        w -= step
        if np.max(np.abs(step)) < 1e-8:
            break
    return w


CONTRAST_SAMPLES = 24
CONTRAST_REGION_FRAC = 0.7


def row_contrast(mask: np.ndarray, rows) -> float:
    """Vegetation share of a 0/1 mask along the rows minus halfway between neighbouring rows, in the lower part of
    the frame (rows far away merge). 0 with fewer than two rows."""
    if len(rows) < 2:
        return 0.0
    # One compiled pass over rows × heights (row_columns.py): the same columns and pixels as x_at and rounding.
    return mask_contrast(mask, rows, _contrast_heights(mask.shape[0]))


@functools.lru_cache(maxsize=16)
def _contrast_heights(h: int) -> np.ndarray:
    y = np.linspace(h - 1, (1 - CONTRAST_REGION_FRAC) * (h - 1), CONTRAST_SAMPLES)
    y.flags.writeable = False
    return y


AGREEMENT_REGION_FRAC = 0.6
AGREEMENT_SPACING_FRAC = 0.1


def center_agreement(a, b) -> float:
    """1 − mean |x_a − x_b| / (a tenth of the row spacing) of two detections' centre rows over the lower part of
    the frame, clipped to [0, 1]; 0 when either has no centre row."""
    if a.center is None or b.center is None:
        return 0.0
    h = a.height_px
    y = np.linspace(h - 1, (1 - AGREEMENT_REGION_FRAC) * (h - 1), 12)
    dev = float(np.mean(np.abs(np.asarray(a.center.x_at(y)) - np.asarray(b.center.x_at(y)))))
    spacings = [np.median(np.diff([r.x_at(h - 1) for r in d.rows])) for d in (a, b) if len(d.rows) > 1]
    spacing = float(np.median(spacings)) if spacings else float(a.width_px)
    return float(np.clip(1.0 - dev / (AGREEMENT_SPACING_FRAC * max(spacing, 1.0)), 0.0, 1.0))
