"""Crop plants crushed by one robot's wheels over a run: the field's spatial index feeds count_new_damage."""

from __future__ import annotations

import numpy as np

from agritwin.sim.damage import count_new_damage
from agritwin.sim.field import KIND_CROP, FieldModel

# Plants further than this from the robot centre cannot be under a wheel (half-diagonal of the wheel base + margin).
DAMAGE_QUERY_RADIUS_M = 1.2


class CropDamage:
    """Crop plants crushed by one robot's wheels, swept between calls (weeds run over are no harm to the crop),
    the same for the runner and the gymnasium environment."""

    def __init__(self, field: FieldModel, wheel_xy: np.ndarray):
        self._field = field
        self._last_wheels = np.asarray(wheel_xy, dtype=float)
        self.damaged: set[int] = set()

    def update(self, robot_xy: np.ndarray, wheel_xy: np.ndarray) -> int:
        """Record the wheels' new positions; returns how many crop plants they crushed since the last call."""
        fm = self._field
        near = fm.index.query_radius(fm.plants.xy, np.asarray(robot_xy, dtype=float), DAMAGE_QUERY_RADIUS_M)
        near = near[fm.plants.kind[near] == KIND_CROP]
        new = 0
        if len(near):
            already = np.array([int(i) in self.damaged for i in near], dtype=bool)
            hit = count_new_damage(wheel_xy, fm.plants.xy[near], fm.plants.radius_m[near], already,
                                   previous_wheel_xy=self._last_wheels)
            self.damaged.update(int(near[i]) for i in hit)
            new = len(hit)
        self._last_wheels = np.asarray(wheel_xy, dtype=float)
        return new
