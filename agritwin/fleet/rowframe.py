"""The row frame: u along the rows, v across them (to the left), origin at the rows' start point.

The planner works in this frame so that every crop row is a line v = const and the sweep runs along v.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely import affinity
from shapely.geometry.base import BaseGeometry


@dataclass(frozen=True)
class RowFrame:
    origin_xy_m: tuple[float, float]
    direction_deg: float

    def to_row(self, geom: BaseGeometry) -> BaseGeometry:
        moved = affinity.translate(geom, -self.origin_xy_m[0], -self.origin_xy_m[1])
        return affinity.rotate(moved, -self.direction_deg, origin=(0.0, 0.0))

    def to_local(self, geom: BaseGeometry) -> BaseGeometry:
        turned = affinity.rotate(geom, self.direction_deg, origin=(0.0, 0.0))
        return affinity.translate(turned, self.origin_xy_m[0], self.origin_xy_m[1])

    def points_to_local(self, uv: np.ndarray) -> np.ndarray:
        """N×2 row-frame points → N×2 local metres (x east, y north)."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        a = math.radians(self.direction_deg)
        ca, sa = math.cos(a), math.sin(a)
        x = self.origin_xy_m[0] + ca * uv[:, 0] - sa * uv[:, 1]
        y = self.origin_xy_m[1] + sa * uv[:, 0] + ca * uv[:, 1]
        return np.stack([x, y], axis=1)
