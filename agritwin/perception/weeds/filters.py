"""The weed unit's filter stage: the paper's five kernel scales a–e and ideal frequency-domain filters.

Scale a..e is n = 2..6: the horizontal kernel is n rows of [1 −1] (it responds to vertical edges, a change along
x), the vertical kernel is [1 … 1; −1 … −1] of n columns (a change along y). Longer kernels average along the
edge, so larger scales keep long straight edges and drop short, curved ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

SCALES = ("a", "b", "c", "d", "e")
# Scale a has kernels of 2 rows/columns; each next letter adds one.
SMALLEST_KERNEL_PX = 2


@dataclass(frozen=True)
class FilterParams:
    """frequency: an ideal low-pass ("lowpass") or high-pass ("highpass") filter of the greyscale before the
    kernels, with cut-off radius cutoff_d0_cycles (cycles per image side); "none" skips it.
    edge_threshold_grey: a pixel is an edge where the kernel's mean difference (grey levels) exceeds this."""

    frequency: Literal["none", "lowpass", "highpass"] = "none"
    cutoff_d0_cycles: float = 12.0
    edge_threshold_grey: float = 24.0


def kernel_px(scale: str) -> int:
    """n, the kernels' length in pixels, of scale 'a'..'e'."""
    if scale not in SCALES:
        raise ValueError(f"filter scale must be one of {', '.join(SCALES)}, got {scale!r}")
    return SMALLEST_KERNEL_PX + SCALES.index(scale)


def scale_kernels(scale: str) -> tuple[np.ndarray, np.ndarray]:
    """(horizontal, vertical) float32 kernels of scale 'a'..'e', each normalised to a mean difference."""
    n = kernel_px(scale)
    horizontal = np.tile(np.array([[1.0, -1.0]], dtype=np.float32), (n, 1)) / n
    vertical = np.stack([np.ones(n, dtype=np.float32), -np.ones(n, dtype=np.float32)]) / n
    return horizontal, vertical


def sum_kernels(scale: str) -> tuple[np.ndarray, np.ndarray, int]:
    """scale_kernels times n (entries ±1, float32) and n: filtered in integers they give exact sums of
    differences, which exceed n × a threshold exactly where the normalised mean difference exceeds it."""
    horizontal, vertical = scale_kernels(scale)
    n = horizontal.shape[0]
    return np.rint(horizontal * n), np.rint(vertical * n), n


def ideal_filter(grey: np.ndarray, *, kind: Literal["lowpass", "highpass"], cutoff_d0_cycles: float) -> np.ndarray:
    """Ideal low- or high-pass filter of a 2-D image in the frequency domain (float32 out): frequencies within
    (low-pass) or beyond (high-pass) the radius D0 are kept. The high-pass keeps the mean (DC term) so that the
    image stays in grey levels and the edge threshold keeps its meaning."""
    if kind not in ("lowpass", "highpass"):
        raise ValueError(f"ideal filter kind must be 'lowpass' or 'highpass', got {kind!r}")
    img = np.asarray(grey, dtype=np.float32)
    h, w = img.shape
    spectrum = np.fft.rfft2(img)
    fy = np.fft.fftfreq(h)[:, None] * h
    fx = np.fft.rfftfreq(w)[None, :] * w
    # Radius in cycles per image side, so D0 means the same on a 30-pixel patch and a 150-pixel photo.
    radius = np.hypot(fy * (max(h, w) / h), fx * (max(h, w) / w))
    keep = radius <= cutoff_d0_cycles if kind == "lowpass" else radius > cutoff_d0_cycles
    keep[0, 0] = True
    return np.fft.irfft2(spectrum * keep, s=(h, w)).astype(np.float32)


def edge_image(grey: np.ndarray, *, scale: str, params: FilterParams) -> np.ndarray:
    """Binary edge image (bool H×W) of a greyscale image at one scale: either kernel's mean difference above the
    threshold."""
    img = np.asarray(grey, dtype=np.float32)
    if params.frequency != "none":
        img = ideal_filter(img, kind=params.frequency, cutoff_d0_cycles=params.cutoff_d0_cycles)
    horizontal, vertical = scale_kernels(scale)
    # BORDER_REPLICATE: the image border is not an edge.
    gx = cv2.filter2D(img, cv2.CV_32F, horizontal, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.filter2D(img, cv2.CV_32F, vertical, borderType=cv2.BORDER_REPLICATE)
    return np.maximum(np.abs(gx), np.abs(gy)) > params.edge_threshold_grey
