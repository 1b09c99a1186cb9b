"""Angle helpers: the one wrap_angle."""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(a):
    """Angle(s) in radians wrapped to [-π, π): a float for a scalar, an array for an array."""
    if isinstance(a, (int, float)):
        return (a + math.pi) % math.tau - math.pi
    w = (np.asarray(a, dtype=float) + math.pi) % math.tau - math.pi
    return float(w) if w.ndim == 0 else w
