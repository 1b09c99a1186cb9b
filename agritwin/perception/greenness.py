"""Stage 1–2 of the row detector: excess-green greyscale (the paper's eq. 1) and its binary image."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np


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
    """Excess-green greyscale, eq. 1: a = 2G − R − B clipped to [0, 255] (uint8, H×W).

    OpenCV's saturating 8-bit output does the clipping in one pass; the 16-bit sums keep 2G and R+B exact.
    """
    r, g, b = cv2.split(rgb)
    two_g = cv2.add(g, g, dtype=cv2.CV_16S)
    r_plus_b = cv2.add(r, b, dtype=cv2.CV_16S)
    return cv2.subtract(two_g, r_plus_b, dtype=cv2.CV_8U)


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
