"""The robot's pose relative to its own row: the centre row mapped to the ground through the camera model.

The centre row is sampled over the image rows where it was fitted, each sample is cast onto the ground plane
(robot frame: x forward, y left), and a straight line y = a + b·x is fitted through the ground points. The lateral
offset is that line at the robot's centre (x = 0, extrapolated), the heading error its angle atan(b); both follow
`RowGuidance`'s signs (offset > 0: the row is to the left; heading > 0: the row points to the left).

With `attitude_rad` (the body's roll and pitch relative to the ground it stands on, from the IMU) the pixels
are cast from the tilted camera, and the excess-green image is warped to the view a level camera would have of
the ground before the ground refinement, so a rut or a clod under one wheel does not move the row sideways.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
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


def body_tilt(roll_rad: float, pitch_rad: float) -> np.ndarray:
    """Rotation from the tilted body to the level frame of the same heading (pitch about y after roll about x)."""
    cr, sr, cp, sp = math.cos(roll_rad), math.sin(roll_rad), math.cos(pitch_rad), math.sin(pitch_rad)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return ry @ rx


def tilted_pixels_to_ground(camera: CameraModel, uv: np.ndarray, tilt: np.ndarray) -> np.ndarray:
    """Like CameraModel.pixels_to_ground, for the camera on a body tilted by `tilt` (body → level rotation)
    about the ground point under the robot's centre: N×2 level-frame ground (x, y), NaN off the ground."""
    rays_cam = np.stack([(uv[:, 0] - camera.cx) / camera.fx, (uv[:, 1] - camera.cy) / camera.fy,
                         np.ones(len(uv))], axis=1)
    rays = rays_cam @ (tilt @ camera.rotation_cam_to_robot).T
    eye = tilt @ camera.position_robot
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(rays[:, 2] < -1e-9, -eye[2] / rays[:, 2], np.nan)
    return eye[None, :2] + s[:, None] * rays[:, :2]


def _ground_homography(camera: CameraModel, tilt: np.ndarray) -> np.ndarray:
    r_world_cam = tilt @ camera.rotation_cam_to_robot
    eye = tilt @ camera.position_robot
    r_cam_world = r_world_cam.T
    h = camera.K @ np.stack([r_cam_world[:, 0], r_cam_world[:, 1], -r_cam_world @ eye], axis=1)
    return h / h[2, 2]


def level_view(image: np.ndarray, camera: CameraModel, tilt: np.ndarray) -> np.ndarray:
    """The image warped to what the untilted camera would see of the ground plane."""
    to_level = _ground_homography(camera, np.eye(3)) @ np.linalg.inv(_ground_homography(camera, tilt))
    return cv2.warpPerspective(image, to_level, (image.shape[1], image.shape[0]), flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def row_guidance(detection: RowDetection, camera: CameraModel, *, params: GuidanceParams | None = None,
                 attitude_rad: tuple[float, float] | None = None) -> RowGuidance:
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
    tilt = None if attitude_rad is None else body_tilt(*attitude_rad)
    ground = camera.pixels_to_ground(uv) if tilt is None else tilted_pixels_to_ground(camera, uv, tilt)
    ok = np.isfinite(ground).all(axis=1) & (ground[:, 0] <= p.max_forward_m)
    if ok.sum() < p.min_ground_points or np.ptp(ground[ok, 0]) <= 0:
        return NO_GUIDANCE
    slope, intercept = np.polyfit(ground[ok, 0], ground[ok, 1], 1)
    confidence = float(detection.confidence)
    crop_ahead = float("inf")
    if p.refine_on_ground and detection.excess_green is not None:
        # The robot straddles its row, so "straight ahead" is always worth a try beside the detected row.
        starts = [GroundLine(float(intercept), float(slope), 0.0), GroundLine(0.0, 0.0, 0.0)]
        exg = detection.excess_green
        if tilt is not None and exg.shape == (camera.height_px, camera.width_px):
            exg = level_view(exg, camera, tilt)
        refined = fit_row_on_ground(exg, camera, starts, params=p.ground)
        if refined is not None:
            intercept, slope = refined.offset_m, refined.slope
            crop_ahead = refined.crop_ahead_m
            confidence = max(confidence, refined.coverage) if refined.coverage > 0 else confidence
    return RowGuidance(lateral_offset_m=float(intercept), heading_error_rad=float(math.atan(slope)),
                       confidence=confidence, crop_ahead_m=crop_ahead)
