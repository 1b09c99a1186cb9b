"""The robot's pose relative to its own row: the centre row mapped to the ground through the camera model.

The centre row is sampled over the image rows where it was fitted, each sample is cast onto the ground plane
(robot frame: x forward, y left), and a straight line y = a + b·x is fitted through the ground points. The lateral
offset is that line at the robot's centre (x = 0, extrapolated), the heading error its angle atan(b); both follow
`RowGuidance`'s signs (offset > 0: the row is to the left; heading > 0: the row points to the left).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.perception.ground_fit import GroundFitParams, GroundLine, fit_row_on_ground
from agritwin.perception.rows import RowDetection
from agritwin.types import RowGuidance


@dataclass(frozen=True)
class GuidanceParams:
    """n_samples: points taken along the centre row. max_forward_m: ground points farther ahead are left out,
    as a pixel's footprint grows with range. min_ground_points: fewest usable points for a line."""

    n_samples: int = 24
    max_forward_m: float = 10.0
    min_ground_points: int = 3
    refine_on_ground: bool = True
    ground: GroundFitParams = GroundFitParams()


NO_GUIDANCE = RowGuidance(lateral_offset_m=0.0, heading_error_rad=0.0, confidence=0.0)


def row_guidance(detection: RowDetection, camera: CameraModel, *, params: GuidanceParams | None = None) -> RowGuidance:
    """Lateral offset (m) and heading error (rad) of the robot relative to the detected centre row.

    When the frame's size differs from the camera model's, pixels are scaled to the model (a resized image of the
    same camera). No centre row, or a row that does not reach the ground ahead: zero guidance, confidence 0.
    """
    p = params or GuidanceParams()
    row = detection.center
    if row is None:
        return NO_GUIDANCE
    y_img = np.linspace(row.y_range_px[0], row.y_range_px[1], p.n_samples)
    x_img = row.x_at(y_img)
    scale = np.array([camera.width_px / detection.width_px, camera.height_px / detection.height_px])
    # Pixel centres sit at integers in both images, so scaling maps centre to centre: (i + 0.5)·s − 0.5.
    uv = (np.stack([x_img, y_img], axis=1) + 0.5) * scale - 0.5
    ground = camera.pixels_to_ground(uv)
    ok = np.isfinite(ground).all(axis=1) & (ground[:, 0] <= p.max_forward_m)
    if ok.sum() < p.min_ground_points or np.ptp(ground[ok, 0]) <= 0:
        return NO_GUIDANCE
    slope, intercept = np.polyfit(ground[ok, 0], ground[ok, 1], 1)
    confidence = float(detection.confidence)
    crop_ahead = float("inf")
    if p.refine_on_ground and detection.excess_green is not None:
        # The robot straddles its row, so "straight ahead" is always worth a try beside the detected row.
        starts = [GroundLine(float(intercept), float(slope), 0.0), GroundLine(0.0, 0.0, 0.0)]
        refined = fit_row_on_ground(detection.excess_green, camera, starts, params=p.ground)
        if refined is not None:
            intercept, slope = refined.offset_m, refined.slope
            crop_ahead = refined.crop_ahead_m
            confidence = max(confidence, refined.coverage) if refined.coverage > 0 else confidence
    return RowGuidance(lateral_offset_m=float(intercept), heading_error_rad=float(math.atan(slope)),
                       confidence=confidence, crop_ahead_m=crop_ahead)
