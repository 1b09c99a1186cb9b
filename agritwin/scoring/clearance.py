"""How close the robots of a run came to each other (centre to centre), from their true poses. Pure arithmetic."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from agritwin.types import Pose2D


@dataclass
class RobotClearance:
    """Checked at the control rate. Two robots closer than one robot's outer width (track + tyre) across, or its
    length along, have touched."""

    min_distance_m: float = float("inf")
    contacts: int = 0

    def update(self, robots: Sequence[tuple[Pose2D, object]]) -> None:
        """robots: each robot's true pose and its geometry (chassis_length_m, track_width_m, wheel_width_m)."""
        for i in range(len(robots)):
            for j in range(i + 1, len(robots)):
                (pa, g), (pb, _) = robots[i], robots[j]
                d = math.hypot(pa.x_m - pb.x_m, pa.y_m - pb.y_m)
                self.min_distance_m = min(self.min_distance_m, d)
                dx, dy = pb.x_m - pa.x_m, pb.y_m - pa.y_m
                c, s_ = math.cos(pa.yaw_rad), math.sin(pa.yaw_rad)
                along, across = abs(c * dx + s_ * dy), abs(-s_ * dx + c * dy)
                if along < g.chassis_length_m and across < g.track_width_m + g.wheel_width_m:
                    self.contacts += 1

    def as_dict(self) -> dict:
        return {"min_robot_distance_m": round(self.min_distance_m, 4), "contacts": self.contacts}
