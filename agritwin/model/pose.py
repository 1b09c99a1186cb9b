"""The one pose on the field plane, shared by the on-board code, the simulation, the fleet and the tools."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Pose2D:
    """A pose on the field plane: x/y in local metres, yaw counter-clockwise from +x."""

    x_m: float
    y_m: float
    yaw_rad: float
