"""Vision's correction to odometry + map on one row, frame by frame.

Each accepted frame gives a correction = guidance − what the guidance would be if odometry and map were exact
(evaluated where odometry had the robot when the frame was taken). It is gated against the current correction (a
jump to a neighbour row is rejected), smoothed over frames, and kept for re-anchoring odometry at the row end. The
camera also tells where the robot's own row ends. One instance per robot, reset at each new row: a correction
belongs to one row. Pure state and arithmetic: no I/O, no simulation.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Optional

import numpy as np

from agritwin.model.angles import wrap_angle
from agritwin.robot.control import ControlParams
from agritwin.types import RowGuidance

# Vision corrections kept for re-anchoring odometry at the row end (a few seconds of frames).
REANCHOR_FRAMES = 64


class VisionCorrection:
    def __init__(self, params: ControlParams, window_x: np.ndarray, *, start_s_m: float) -> None:
        """window_x: the camera's ground view along the robot (near, far edge, m ahead of the robot centre)."""
        self.params = params
        self._window_x = window_x
        self.reset(start_s_m)

    def reset(self, s_m: float) -> None:
        """A new row, the robot at s_m along it: nothing seen yet."""
        self.bias_m, self.bias_rad, self.valid = 0.0, 0.0, False
        self.corrections: deque[tuple[float, float, float]] = deque(maxlen=REANCHOR_FRAMES)
        self.row_heading_bias_rad = 0.0
        self.lost_frames = 0
        self.s_end_seen: Optional[float] = None
        self.last_good_s = s_m

    def prior(self, expected: RowGuidance) -> RowGuidance:
        """Where the row should appear in the frame: the prediction plus the current correction."""
        bias_m, bias_rad = (self.bias_m, self.bias_rad) if self.valid else (0.0, 0.0)
        return RowGuidance(expected.lateral_offset_m + bias_m, expected.heading_error_rad + bias_rad, 1.0)

    def update(self, g: RowGuidance, s_frame_m: float, expected: RowGuidance, *, row_length_m: float) -> None:
        """Take one frame's guidance g, seen from s_frame_m along the row, where odometry + map expected `expected`."""
        p = self.params
        if self.s_end_seen is not None and s_frame_m + float(self._window_x[0]) > self.s_end_seen:
            # The row's last plant has passed below the image: whatever the camera sees now is not this row.
            return
        d_m = g.lateral_offset_m - expected.lateral_offset_m
        d_rad = wrap_angle(g.heading_error_rad - expected.heading_error_rad)
        ok = g.confidence >= p.min_confidence
        if ok:
            ref_m, ref_rad = (self.bias_m, self.bias_rad) if self.valid else (0.0, 0.0)
            gate_m = p.vision_gate_m if self.valid else p.acquire_gate_m
            ok = abs(d_m - ref_m) <= gate_m and abs(d_rad - ref_rad) <= p.vision_gate_rad
        if not ok:
            self.lost_frames += 1
            return
        if self.valid:
            self.bias_m += p.vision_smoothing * (d_m - self.bias_m)
            self.bias_rad += p.vision_smoothing * (d_rad - self.bias_rad)
        else:
            self.bias_m, self.bias_rad, self.valid = d_m, d_rad, True
        self.lost_frames = 0
        self.last_good_s = max(self.last_good_s, s_frame_m)
        self._note_row_end(g, s_frame_m, row_length_m)
        self.corrections.append((s_frame_m, d_m, d_rad))

    def _note_row_end(self, g: RowGuidance, s_frame_m: float, row_length_m: float) -> None:
        """Where the camera sees the robot's own row end (accepted frames only: once past its end the robot's row
        is gone and the guidance jumps to a neighbour, which the gate rejects)."""
        p = self.params
        if math.isfinite(g.crop_ahead_m):
            end = s_frame_m + g.crop_ahead_m
            # Only near the mapped end: a gap mid-row also ends the crop in view, for a while.
            # The earliest sighting wins: as the end nears the bottom of the image the row's last plants fill
            # less of the view and the fit may reach for weeds or a neighbour's leaves beyond it.
            if abs(end - row_length_m) <= p.end_window_m:
                self.s_end_seen = end if self.s_end_seen is None else min(self.s_end_seen, end)
        elif (self.s_end_seen is not None
              and s_frame_m + float(self._window_x[-1]) > self.s_end_seen + p.end_reseen_m
              and self.s_end_seen - s_frame_m > float(self._window_x[0]) + p.end_reseen_m):
            # Crop now reaches past the supposed end to the far edge of the view, while that end is still well in
            # view: it was a gap. (Once the end nears the bottom of the image the row is too short to judge.)
            self.s_end_seen = None

    def reanchor(self, row_length_m: float) -> Optional[float]:
        """At the row end: how much further right of the row the robot really is than odometry placed it (the
        median correction of the last good frames taken while the crop still filled the view: near the row end it
        leaves the view and readings degrade), now folded out of the correction; None if no frame qualifies.
        Also keeps the row's direction in the odometry frame (row_heading_bias_rad), for driving along its line
        beyond the crop."""
        p = self.params
        recent = [(d, h) for s_m, d, h in self.corrections
                  if row_length_m - p.reanchor_window_m - p.reanchor_end_margin_m <= s_m
                  <= row_length_m - p.reanchor_end_margin_m]
        if not recent:
            self.row_heading_bias_rad = 0.0
            return None
        lateral = float(np.median([d for d, _ in recent]))
        self.row_heading_bias_rad = float(np.median([h for _, h in recent]))
        self.bias_m -= lateral
        return lateral
