"""Continuity estimation (CE): how far filtered (edge) pixels continue along straight lines at 0°, 45°, 90°, 135°.

For a direction d, a pixel continues k steps when it and its k next pixels along d are all edges. The CE value of
an angle is the mean number of steps an edge pixel continues (capped at max_steps): narrow leaves are long
straight strips, so their edges continue far along their own direction; the curved outlines of broad leaves break
off after a few pixels at every angle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ANGLES_DEG = (0, 45, 90, 135)
# (row step, column step) of one pixel along each angle; image rows grow downwards, so 45° is up and to the right.
STEPS = {0: (0, 1), 45: (-1, 1), 90: (-1, 0), 135: (-1, -1)}


@dataclass(frozen=True)
class ContinuityParams:
    """max_steps: how many pixels along the line are looked at (longer runs count as this many)."""

    max_steps: int = 8


def continuity(edges: np.ndarray, *, angle_deg: int, params: ContinuityParams) -> float:
    """CE of a bool edge image along one angle: mean steps an edge pixel continues (0 when there are no edges)."""
    if angle_deg not in STEPS:
        raise ValueError(f"continuity angle must be one of {ANGLES_DEG}, got {angle_deg!r}")
    e = np.asarray(edges, dtype=bool)
    total = int(np.count_nonzero(e))
    if total == 0:
        return 0.0
    dy, dx = STEPS[angle_deg]
    k_max = params.max_steps
    h, w = e.shape
    padded = np.zeros((h + 2 * k_max, w + 2 * k_max), dtype=bool)
    padded[k_max:k_max + h, k_max:k_max + w] = e
    run = e.copy()
    steps = 0
    for k in range(1, k_max + 1):
        r0, c0 = k_max + k * dy, k_max + k * dx
        run &= padded[r0:r0 + h, c0:c0 + w]
        n = int(np.count_nonzero(run))
        if n == 0:
            break
        steps += n
    return steps / total


def continuity_features(edges: np.ndarray, *, params: ContinuityParams) -> np.ndarray:
    """The CE feature vector of one region: one value per angle of ANGLES_DEG."""
    return np.array([continuity(edges, angle_deg=a, params=params) for a in ANGLES_DEG])
