"""The per-pixel loops of frame_features.py compiled with numba: one pass for the edges, one walk per edge pixel for
continuity, one pass over the vegetation for the sums per blob.

Before, each per-blob sum was an `np.bincount` over the gathered vegetation pixels and continuity eight shifted
ANDs of the whole frame per angle: a dozen full-frame passes and temporaries (16 ms a frame on a quiet machine,
most of detect_weeds). Here only the pixels of the blobs asked for are visited, and the results are the same
numbers: the edge test is exact in integers (the kernels' mean difference of grey levels is a multiple of 1/n)
and the sums run over the same pixels in the same raster order as `np.bincount` did.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# (row step, column step) per angle, in continuity.ANGLES_DEG order (0°, 45°, 90°, 135°; rows grow downwards).
ANGLE_STEPS = np.array([[0, 1], [-1, 1], [-1, 0], [-1, -1]], dtype=np.int64)


@njit(cache=True, nogil=True)
def box_edges(grey: np.ndarray, lab_near: np.ndarray, region: np.ndarray, n_px: int,
              threshold_sum: float) -> np.ndarray:
    """uint8 edge image (1 = edge) at the pixels of `region` (uint8) that lie on or next to vegetation (lab_near >
    0): the paper's kernels of n_px rows of [1 −1] and n_px columns of [1 … 1; −1 … −1] as cv2.filter2D applies
    them (anchor at the kernel's centre, border replicated), an edge where either sum of differences exceeds
    threshold_sum (= the threshold in grey levels × n_px)."""
    h, w = grey.shape
    out = np.zeros((h, w), np.uint8)
    half = n_px // 2
    for y in range(h):
        for x in range(w):
            if region[y, x] == 0 or lab_near[y, x] == 0:
                continue
            # Horizontal kernel, 2 wide × n_px high, anchor (1, half): columns x−1 and x, rows y−half … .
            xl = max(x - 1, 0)
            sx = 0
            for j in range(n_px):
                yy = min(max(y + j - half, 0), h - 1)
                sx += np.int64(grey[yy, xl]) - np.int64(grey[yy, x])
            # Vertical kernel, n_px wide × 2 high, anchor (half, 1): rows y−1 and y, columns x−half … .
            yu = max(y - 1, 0)
            sy = 0
            for i in range(n_px):
                xx = min(max(x + i - half, 0), w - 1)
                sy += np.int64(grey[yu, xx]) - np.int64(grey[y, xx])
            if abs(sx) > threshold_sum or abs(sy) > threshold_sum:
                out[y, x] = 1
    return out


@njit(cache=True, nogil=True)
def continuity_sums(edges: np.ndarray, lab_near: np.ndarray, want: np.ndarray, n: int,
                    max_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Per wanted label: edge-pixel count and, per angle, the summed steps its edge pixels continue (4 × n)."""
    h, w = edges.shape
    count = np.zeros(n)
    sums = np.zeros((4, n))
    for y in range(h):
        for x in range(w):
            if edges[y, x] == 0:
                continue
            lab = lab_near[y, x]
            if not want[lab]:
                continue
            count[lab] += 1.0
            for a in range(4):
                dy, dx = ANGLE_STEPS[a, 0], ANGLE_STEPS[a, 1]
                k = 0
                yy, xx = y + dy, x + dx
                while k < max_steps and 0 <= yy < h and 0 <= xx < w and edges[yy, xx] != 0:
                    k += 1
                    yy += dy
                    xx += dx
                sums[a, lab] += k
    return count, sums


@njit(cache=True, nogil=True)
def vegetation_sums(labels: np.ndarray, want: np.ndarray, dist: np.ndarray, opened: np.ndarray,
                    safe_area: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per wanted label, over its pixels in raster order: Σ distance to soil, the second central moments
    (xx, yy, xy; 3 × n, around the label's mean = Σ / safe_area), and per opening radius the pixels that survive
    it (R × n)."""
    h, w = labels.shape
    r = opened.shape[0]
    n = len(safe_area)
    dsum = np.zeros(n)
    sx = np.zeros(n)
    sy = np.zeros(n)
    kept = np.zeros((r, n))
    for y in range(h):
        for x in range(w):
            lab = labels[y, x]
            if lab == 0 or not want[lab]:
                continue
            dsum[lab] += dist[y, x]
            sx[lab] += x
            sy[lab] += y
            for i in range(r):
                kept[i, lab] += opened[i, y, x]
    mx = sx / safe_area
    my = sy / safe_area
    mom = np.zeros((3, n))
    for y in range(h):
        for x in range(w):
            lab = labels[y, x]
            if lab == 0 or not want[lab]:
                continue
            dx = x - mx[lab]
            dy = y - my[lab]
            mom[0, lab] += dx * dx
            mom[1, lab] += dy * dy
            mom[2, lab] += dx * dy
    return dsum, mom, kept
