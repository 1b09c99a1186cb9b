"""What a robot is asked to do: its rows, in order and direction, the speed and the headland it may turn in."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agritwin.errors import AgritwinError


class MissionError(AgritwinError):
    """A mission the on-board code cannot execute (malformed legs, a turn that cannot fit the headland…)."""


@dataclass(frozen=True)
class RowLeg:
    """One row to drive: centerline is N×2 field-frame metres, ordered in the driving direction (start → end)."""

    row_id: int
    centerline: np.ndarray

    def __post_init__(self) -> None:
        line = np.asarray(self.centerline, dtype=float)
        if line.ndim != 2 or line.shape[1] != 2 or len(line) < 2:
            raise MissionError(f"row {self.row_id}: centerline must be N×2 with N >= 2, got shape {line.shape}")
        if not np.isfinite(line).all():
            raise MissionError(f"row {self.row_id}: centerline has non-finite points")
        object.__setattr__(self, "centerline", line)

    @property
    def length_m(self) -> float:
        return float(np.linalg.norm(np.diff(self.centerline, axis=0), axis=1).sum())


@dataclass(frozen=True)
class Mission:
    """legs: rows in the order to do them (consecutive legs are driven in opposite directions and joined by a
    U-turn in the headland). headland_width_m: free ground beyond each row end where the turn must fit."""

    robot_id: str
    legs: tuple[RowLeg, ...]
    speed_mps: float
    headland_width_m: float

    def __post_init__(self) -> None:
        if not self.legs:
            raise MissionError(f"robot {self.robot_id}: a mission needs at least one row leg")
        if not self.speed_mps > 0:
            raise MissionError(f"robot {self.robot_id}: speed_mps must be > 0, got {self.speed_mps}")
        if self.headland_width_m < 0:
            raise MissionError(f"robot {self.robot_id}: headland_width_m must be >= 0, got {self.headland_width_m}")
        object.__setattr__(self, "legs", tuple(self.legs))
