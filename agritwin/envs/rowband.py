"""The robot against its row, from the truth: cross-track and heading error, progress, the row band, crop damage.

What the environment rewards and ends episodes on. The row's centre-line is extended straight beyond both ends so
that a robot before the row start or past its end is still measured *across* the row (project_onto_polyline
clamps to a line's ends, where the distance to the end point is not a cross-track error).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agritwin.model.angles import wrap_angle
from agritwin.scoring.follow import project_onto_polyline
from agritwin.sim.field import FieldModel
from agritwin.types import Pose2D


@dataclass(frozen=True)
class RowBandParams:
    """extension_m: straight extension of the centre-line beyond each end (more than a robot drives past the
    start or the end before the episode ends). half_width_m: the band is this far either side of the centre-line;
    None takes half the row spacing (beyond it the wheels run on the neighbouring rows)."""

    extension_m: float = 10.0
    half_width_m: float | None = None


@dataclass(frozen=True)
class RowState:
    """cte_m > 0: the robot is left of the centre-line (looking along the row); heading_error_rad: robot yaw minus
    the row direction, wrapped; along_m: distance along the row from its start (negative before it)."""

    cte_m: float
    heading_error_rad: float
    along_m: float


class RowBand:
    """One row, in the direction it is driven, and the band around it the robot must stay in."""

    def __init__(self, centerline: np.ndarray, *, half_width_m: float, params: RowBandParams = RowBandParams()):
        line = np.asarray(centerline, dtype=float)
        if line.ndim != 2 or line.shape[1] != 2 or len(line) < 2:
            raise ValueError(f"a row centre-line must be N×2 with N >= 2, got shape {line.shape}")
        seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
        self.length_m = float(seg.sum())
        self.half_width_m = float(half_width_m)
        self._ext = params.extension_m
        t0 = (line[1] - line[0]) / max(seg[0], 1e-12)
        t1 = (line[-1] - line[-2]) / max(seg[-1], 1e-12)
        self._line = np.vstack([line[0] - t0 * self._ext, line, line[-1] + t1 * self._ext])

    def state(self, pose: Pose2D) -> RowState:
        proj = project_onto_polyline(np.array([[pose.x_m, pose.y_m]]), self._line)
        return RowState(cte_m=float(proj.signed_m[0]),
                        heading_error_rad=float(wrap_angle(pose.yaw_rad - proj.tangent_rad[0])),
                        along_m=float(proj.along_m[0]) - self._ext)

    def left_sideways(self, state: RowState) -> bool:
        return abs(state.cte_m) > self.half_width_m

    def past_end(self, state: RowState) -> bool:
        return state.along_m > self.length_m


def row_half_width_m(field: FieldModel, params: RowBandParams) -> float:
    return field.spec.rows.spacing_m / 2.0 if params.half_width_m is None else params.half_width_m



