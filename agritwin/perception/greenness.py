"""Stage 1–2 of the row detector: excess-green greyscale (the paper's eq. 1) and its binary image."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from numba import njit


@dataclass(frozen=True)
class GreennessParams:
    """How the greyscale image becomes a vegetation mask.

    threshold: "mean" is the paper's k = mean grey level; "otsu" picks k by Otsu's method.
    k_scale: multiplies the mean (k = k_scale · mean), so a mostly-soil frame is not split at its noise floor.
    k_min_grey: lower bound on k (grey levels), so a frame with almost no green gives an empty mask.
    """

    threshold: Literal["mean", "otsu"] = "mean"
    k_scale: float = 1.5
    k_min_grey: float = 8.0


def excess_green(rgb: np.ndarray) -> np.ndarray:
    """Excess-green greyscale, eq. 1: a = 2G − R − B clipped to [0, 255] (uint8, H×W)."""
    rgb = np.ascontiguousarray(rgb)
    return _excess_green_kernel(rgb.reshape(-1)).reshape(rgb.shape[:2])


@njit(cache=True, nogil=True)
def _excess_green_kernel(flat_rgb: np.ndarray) -> np.ndarray:
    # One pass over the interleaved pixels in 16-bit integers (−510…510 fits), which the compiler vectorises.
    n = len(flat_rgb) // 3
    out = np.empty(n, np.uint8)
    for i in range(n):
        v = (np.int16(flat_rgb[3 * i + 1]) << 1) - np.int16(flat_rgb[3 * i]) - np.int16(flat_rgb[3 * i + 2])
        out[i] = np.uint8(min(max(v, np.int16(0)), np.int16(255)))
    return out


def binarize(grey: np.ndarray, *, params: GreennessParams) -> np.ndarray:
    """Vegetation mask (uint8, 1 = plant) of a uint8 greyscale image: pixels brighter than the threshold k."""
    if params.threshold == "otsu":
        k, _ = cv2.threshold(grey, 0, 1, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    elif params.threshold == "mean":
        k = params.k_scale * cv2.mean(grey)[0]
    else:
        raise ValueError(f"threshold must be 'mean' or 'otsu', got {params.threshold!r}")
    k = max(float(k), params.k_min_grey)
    _, mask = cv2.threshold(grey, k, 1, cv2.THRESH_BINARY)
    return mask
