"""Synthetic single-plant images for the weed unit's tests: broad rosettes of ellipses, narrow tufts of blades."""

from __future__ import annotations

import math

import cv2
import numpy as np

SOIL_RGB = (120, 92, 68)
LEAF_RGB = (50, 140, 35)


def plant_image(kind: str, *, size_px: int = 80, rng: np.random.Generator) -> np.ndarray:
    img = np.empty((size_px, size_px, 3), dtype=np.uint8)
    img[:] = SOIL_RGB
    c = size_px // 2
    n = int(rng.integers(4, 8))
    for j in range(n):
        a = 2 * math.pi * j / n + rng.uniform(-0.3, 0.3)
        length = size_px * rng.uniform(0.3, 0.42)
        tip = (int(c + length * math.cos(a)), int(c + length * math.sin(a)))
        if kind == "broad":
            mid = (int(c + 0.55 * length * math.cos(a)), int(c + 0.55 * length * math.sin(a)))
            cv2.ellipse(img, mid, (int(0.5 * length), int(0.32 * length)), math.degrees(a), 0, 360, LEAF_RGB, -1)
        else:
            cv2.line(img, (c, c), tip, LEAF_RGB, 2)
    noise = rng.integers(-6, 7, img.shape)
    return np.clip(img.astype(int) + noise, 0, 255).astype(np.uint8)
