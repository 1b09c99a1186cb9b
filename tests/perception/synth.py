"""Synthetic crop-row frames with known rows: perspective rows of green blobs on brown soil (numpy + OpenCV)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

SOIL_RGB = (125, 95, 65)
PLANT_RGB = (55, 150, 45)
SOIL_NOISE = 10


@dataclass(frozen=True)
class SynthRows:
    """Row k's centre: x_k(y) = cx + shift·s + (k·spacing + bend·u²)·s with s the perspective scale at y
    (1 at the bottom, smaller upwards) and u = 1 − y/(H−1) the height above the bottom as a fraction."""

    width_px: int = 400
    height_px: int = 300
    n_rows: int = 5
    spacing_px: float = 80.0
    shift_px: float = 0.0
    slant_px: float = 0.0
    bend_px: float = 0.0
    horizon_px: float = -250.0
    blob_radius_px: float = 7.0
    blob_step_px: float = 6.0

    def scale(self, y):
        return (np.asarray(y, float) - self.horizon_px) / (self.height_px - 1 - self.horizon_px)

    def x_true(self, k: int, y):
        y = np.asarray(y, float)
        u = 1 - y / (self.height_px - 1)
        s = self.scale(y)
        offset = (k - (self.n_rows - 1) / 2) * self.spacing_px + self.shift_px + self.slant_px * u
        return (self.width_px - 1) / 2 + (offset + self.bend_px * u**2) * s


def render(rows: SynthRows, *, rng: np.random.Generator, gaps: dict[int, tuple[float, float]] | None = None,
           n_weeds: int = 0) -> np.ndarray:
    """H×W×3 uint8 frame. gaps: row k → (y0, y1) band with no plants. n_weeds: green blobs between the rows."""
    img = np.empty((rows.height_px, rows.width_px, 3), np.int16)
    img[:] = SOIL_RGB
    img += rng.integers(-SOIL_NOISE, SOIL_NOISE + 1, img.shape, dtype=np.int16)
    img = np.clip(img, 0, 255).astype(np.uint8)
    ys = np.arange(0, rows.height_px, rows.blob_step_px)
    for k in range(rows.n_rows):
        xs = rows.x_true(k, ys)
        for x, y in zip(xs, ys):
            if gaps and k in gaps and gaps[k][0] <= y <= gaps[k][1]:
                continue
            r = max(1, int(round(rows.blob_radius_px * rows.scale(y) * rng.uniform(0.8, 1.2))))
            jitter = rng.uniform(-1, 1)
            cv2.circle(img, (int(round(x + jitter)), int(round(y))), r, PLANT_RGB, -1)
    for _ in range(n_weeds):
        y = rng.uniform(0.1, 0.9) * rows.height_px
        k = rng.integers(0, rows.n_rows - 1)
        x = (rows.x_true(k, y) + rows.x_true(k + 1, y)) / 2 + rng.uniform(-0.1, 0.1) * rows.spacing_px
        cv2.circle(img, (int(round(x)), int(round(y))), int(rows.blob_radius_px * rows.scale(y)), PLANT_RGB, -1)
    return img


def max_row_error_px(detection, rows: SynthRows) -> float:
    """Largest |detected − true| column over every true row and strip centre (rows matched by nearest at the
    bottom). Rows whose true centre leaves the image are skipped."""
    ys = (detection.strip_bounds_px[:-1] + detection.strip_bounds_px[1:] - 1) / 2.0
    worst = 0.0
    for k in range(rows.n_rows):
        truth = rows.x_true(k, ys)
        if truth.min() < 0 or truth.max() > rows.width_px - 1:
            continue
        if not detection.rows:
            return np.inf
        found = min(detection.rows, key=lambda r: abs(r.x_at(ys[-1]) - truth[-1]))
        worst = max(worst, float(np.abs(found.x_at(ys) - truth).max()))
    return worst
