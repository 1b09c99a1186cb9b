"""Second opinions on a row detection: its stability under perturbed inputs, and the choice between detectors.

Stability: the detector is run again on perturbed versions of the frame or with a perturbed setting (another
vegetation index, a narrower row band, a mirrored frame, the paper's pipeline, ...); the share of those
re-detections that have a row on the centre row (within a tenth of the row spacing and 2° over the lower part of
the frame, the tolerance of the CRDLD scorer) is a feature of the confidence (`confidence.py`). A row that only
one setting finds is more often a wrong one. Each perturbation costs one more detection, so the list is chosen by
`benchmarks/nav_confidence_cv.py` and stored with the confidence weights.

Choice (method "auto"): both detectors run; each detection gets its own calibrated confidence (the pencil's model
and `ConfidenceParams.grid`) and the more confident one is kept.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from agritwin.perception.confidence import ConfidenceParams, calibrated, confidence_features


@dataclass(frozen=True)
class StabilityParams:
    """region_frac: the lower part of the frame where rows are compared (the robot's own rows); n_samples: heights
    sampled there; max_offset_spacing_frac / max_angle_deg: a re-detection agrees within these (CRDLD's hit rule);
    crop_frac: the share of the width or height cut off by the crop perturbations."""

    region_frac: float = 0.6
    n_samples: int = 12
    max_offset_spacing_frac: float = 0.1
    max_angle_deg: float = 2.0
    crop_frac: float = 0.1


def _pencil(**changes):
    return lambda rgb, p, sp: (rgb, replace(p, pencil=replace(p.pencil, **changes)), None, None)


def _method(method):
    return lambda rgb, p, sp: (rgb, replace(p, method=method), None, None)


def _flip(rgb, p, sp):
    w = rgb.shape[1]
    return np.ascontiguousarray(rgb[:, ::-1]), p, (lambda x: w - 1 - x), None


def _crop_left(rgb, p, sp):
    c = int(round(sp.crop_frac * rgb.shape[1]))
    return np.ascontiguousarray(rgb[:, c:]), p, (lambda x: x + c), None


def _crop_right(rgb, p, sp):
    c = int(round(sp.crop_frac * rgb.shape[1]))
    return np.ascontiguousarray(rgb[:, :rgb.shape[1] - c]), p, None, None


# name → (rgb, RowParams, StabilityParams) → (rgb', RowParams', x back to the frame or None, y into rgb' or None)
PERTURBATIONS: dict[str, Callable] = {
    "nexg": _pencil(index="nexg"),
    "exgr": _pencil(index="exgr"),
    "band0.15": _pencil(band_frac=0.15),
    "band0.3": _pencil(band_frac=0.3),
    "slant0": _pencil(slant_penalty=0.0),
    "region0.5": _pencil(region_frac=0.5),
    "width96": _pencil(work_width_px=96),
    "paper": _method("paper"),
    "grid": _method("grid"),
    "flip": _flip,
    "crop_left": _crop_left,
    "crop_right": _crop_right,
}


def _slope(y: np.ndarray, x: np.ndarray) -> float:
    """dx/dy of the least-squares line through (y, x) (np.polyfit's degree-1 slope, without its overhead)."""
    yc = y - y.mean()
    return float(np.dot(yc, x - x.mean()) / np.dot(yc, yc))


def _centre_line(det, y: np.ndarray):
    """The centre row's columns at heights y, its slope there, and the bottom row spacing (the frame width with
    one row)."""
    xs = np.asarray(det.center.x_at(y), float)
    bottom = [r.x_at(det.height_px - 1.0) for r in det.rows]
    spacing = float(np.median(np.diff(bottom))) if len(bottom) > 1 else float(det.width_px)
    return xs, _slope(y, xs), max(spacing, 1.0)


def _agrees_with(line, other, y: np.ndarray, xmap, ymap, params: StabilityParams) -> bool:
    if other.center is None:
        return False
    x0, slope0, spacing = line
    yy = y if ymap is None else ymap(y)
    xs = np.stack([np.asarray(r.x_at(yy), float) for r in other.rows])
    if xmap is not None:
        xs = xmap(xs)
    dev = np.mean(np.abs(xs - x0[None]), axis=1)
    j = int(np.argmin(dev))
    angle = abs(np.degrees(np.arctan(slope0) - np.arctan(_slope(y, xs[j]))))
    return bool(dev[j] <= params.max_offset_spacing_frac * spacing and angle <= params.max_angle_deg)


def agrees(det, other, *, y: np.ndarray, xmap=None, ymap=None, params: StabilityParams = StabilityParams()) -> bool:
    """Whether `other` (a detection of a perturbed frame; xmap / ymap map its columns back and the frame's heights
    into it) has a row on det's centre row."""
    if det.center is None:
        return False
    return _agrees_with(_centre_line(det, y), other, y, xmap, ymap, params)


def stability(rgb: np.ndarray, det, row_params, detect: Callable, *, names: tuple[str, ...],
              params: StabilityParams = StabilityParams()) -> float:
    """Share of the perturbations `names` whose re-detection (`detect(rgb', params')`, without confidence) agrees
    with det's centre row; 0 when det has no centre row."""
    if det.center is None or not names:
        return 0.0
    unknown = [n for n in names if n not in PERTURBATIONS]
    if unknown:
        raise ValueError(f"unknown stability perturbation(s) {', '.join(unknown)} (have: {', '.join(PERTURBATIONS)})")
    h = det.height_px
    y = np.linspace(h - 1.0, (1.0 - params.region_frac) * (h - 1.0), params.n_samples)
    line = _centre_line(det, y)
    base = replace(row_params, confidence=ConfidenceParams(), consensus=())
    votes = 0
    for name in names:
        rgb2, p2, xmap, ymap = PERTURBATIONS[name](rgb, base, params)
        votes += _agrees_with(line, detect(rgb2, p2), y, xmap, ymap, params)
    return votes / len(names)


def consensus(rgb: np.ndarray, det, row_params, detect: Callable, *, names: tuple[str, ...],
              params: StabilityParams = StabilityParams()):
    """Of det and its re-detections under the perturbations `names` (settings of the same frame only: another
    index, band, method...), the detection whose centre row most of the others agree with; det on a tie. A
    setting that fails on one frame (a shadow that one index reads as soil) is outvoted by those that do not."""
    if not names:
        return det
    unknown = [n for n in names if n not in PERTURBATIONS]
    if unknown:
        raise ValueError(f"unknown consensus perturbation(s) {', '.join(unknown)} (have: {', '.join(PERTURBATIONS)})")
    h = det.height_px
    y = np.linspace(h - 1.0, (1.0 - params.region_frac) * (h - 1.0), params.n_samples)
    base = replace(row_params, confidence=ConfidenceParams(), consensus=())
    dets = [det]
    for name in names:
        rgb2, p2, xmap, ymap = PERTURBATIONS[name](rgb, base, params)
        if rgb2 is not rgb or xmap is not None or ymap is not None:
            raise ValueError(f"consensus perturbation {name!r} changes the frame; use a setting perturbation")
        dets.append(detect(rgb, p2))
    lines = [_centre_line(d, y) if d.center is not None else None for d in dets]
    votes = [0 if lines[i] is None else sum(_agrees_with(lines[i], dets[j], y, None, None, params)
                                            for j in range(len(dets)) if j != i) for i in range(len(dets))]
    best = int(np.argmax(votes))  # the first of the most agreed: det on a tie
    return dets[best]


def scored(rgb: np.ndarray, det, row_params, detect: Callable, conf: ConfidenceParams):
    """det with its calibrated confidence under `conf` (stability measured when conf names perturbations)."""
    stab = stability(rgb, det, row_params, detect, names=conf.perturbations) if conf.perturbations else 0.0
    return replace(det, confidence=calibrated(confidence_features(det, stability=stab), conf))


def choose(rgb: np.ndarray, pencil, grid, row_params, detect: Callable):
    """Method "auto": each detection scored by its own model (`row_params.confidence` for the pencil, its `.grid`
    for the strips/grid pipeline); the more confident one, the pencil's on a tie."""
    conf = row_params.confidence
    a = scored(rgb, pencil, replace(row_params, method="pencil"), detect, conf)
    b = scored(rgb, grid, replace(row_params, method="grid"), detect, conf.grid)
    return b if b.confidence > a.confidence else a
