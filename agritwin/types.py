"""Frozen dataclasses shared by every stage. Units are in the field names."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# The pose lives in the model layer; re-exported here because some 30 modules and tests import it from types.
from agritwin.model.pose import Pose2D  # noqa: F401


@dataclass(frozen=True)
class Frame:
    """One camera image: H×W×3 uint8 RGB, stamped with simulated (or real) time."""

    rgb: np.ndarray
    stamp_s: float
    camera_id: str = "front"


@dataclass(frozen=True)
class RowGuidance:
    """The robot's pose relative to the row it straddles, from the navigation unit.

    lateral_offset_m > 0: the row centre-line lies to the robot's left (the robot is right of its row).
    heading_error_rad > 0: the row points to the left of the robot's heading (turn left to align).
    """

    lateral_offset_m: float
    heading_error_rad: float
    confidence: float
    # Forward distance from the robot centre to the last crop seen in its row, when the row ends inside the view
    # (inf: the crop reaches the far edge of the view).
    crop_ahead_m: float = float("inf")
