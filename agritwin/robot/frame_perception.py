"""Perception once per frame: the rows, the guidance to the robot's own row and the weeds of one camera frame,
worked out once and shared by the mission loop, the sprayer and the mirror feed.

Each result is computed the first time it is asked for and kept: the loop asks for the guidance with its prior
(which detected row is its own), the sprayer for the guidance to the centre row and for the weeds off the
detected rows, the mirror feed for the rows to draw. Before, each of them ran `detect_rows` again.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Optional

from agritwin.camera_model import CameraModel
from agritwin.perception.guidance import GuidanceParams, row_guidance
from agritwin.perception.rows import RowDetection, detect_rows
from agritwin.types import Frame, RowGuidance

# Coarse guidance (no refinement on the ground) is enough to tell which detected row the prior points at.
COARSE = GuidanceParams(refine_on_ground=False)


class FramePerception:
    def __init__(self, frame: Frame, camera: CameraModel, *, attitude_rad: Optional[tuple[float, float]] = None) -> None:
        self.frame = frame
        self.camera = camera
        # The body's roll and pitch relative to its ground at the frame's time: the guidance projects with it.
        self.attitude_rad = attitude_rad
        self.rows: RowDetection = detect_rows(frame.rgb)
        self._coarse: Optional[list[RowGuidance]] = None
        self._guidance: dict[Optional[int], RowGuidance] = {}
        self._weeds = None

    @property
    def stamp_s(self) -> float:
        return self.frame.stamp_s

    def own_row(self, prior: Optional[RowGuidance]) -> Optional[int]:
        """Index of the robot's own row in rows.rows: the detected row nearest the prior's lateral offset (after a
        headland turn odometry may put the robot decimetres off its new row, the prior still lies nearer its own);
        None: the detection's centre row (nearest the image centre-line)."""
        d = self.rows
        if prior is None or len(d.rows) <= 1:
            return None
        if self._coarse is None:
            self._coarse = [row_guidance(replace(d, center=row), self.camera, params=COARSE,
                                         attitude_rad=self.attitude_rad) for row in d.rows]
        seen = [(abs(g.lateral_offset_m - prior.lateral_offset_m), i) for i, g in enumerate(self._coarse)
                if g.confidence > 0]
        return min(seen)[1] if seen else None

    def guidance(self, *, prior: Optional[RowGuidance] = None) -> RowGuidance:
        """The robot's pose relative to its own row (see own_row)."""
        index = self.own_row(prior)
        if index is not None and self.rows.rows[index] is self.rows.center:
            index = None
        if index not in self._guidance:
            d = self.rows if index is None else replace(self.rows, center=self.rows.rows[index])
            self._guidance[index] = row_guidance(d, self.camera, attitude_rad=self.attitude_rad)
        return self._guidance[index]

    def weeds(self):
        """The weeds of the frame, off the detected crop rows (perception.weeds.detect_weeds)."""
        if self._weeds is None:
            from agritwin.perception.weeds import detect_weeds

            self._weeds = detect_weeds(self.frame.rgb, rows=self.rows)
        return self._weeds
