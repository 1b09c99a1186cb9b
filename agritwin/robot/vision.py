"""The navigation unit as the loop uses it, and what it should report if odometry and the map were exact.

The navigation unit fits a straight line to the row over the ground the camera sees (~0.45–1.7 m ahead) and
extrapolates it to the robot's centre. On a curved row that line is a secant, not the tangent at the robot: on a
10 m radius it reads ~5 cm and ~6° off while the robot is exactly on the row. The loop therefore compares the
guidance with the same line fitted through the *map's* centre-line seen from the odometry pose
(`expected_guidance`); the difference is the correction that vision makes to odometry + map, free of that bias.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.perception.guidance import GuidanceParams
from agritwin.robot.frame_perception import FramePerception
from agritwin.robot.path import Path
from agritwin.types import Frame, Pose2D, RowGuidance

# Called as fn(frame, camera, prior=...): prior is where the loop expects its row (RowGuidance's signs), or None.
GuidanceFn = Callable[..., RowGuidance]


def camera_guidance(frame: Frame, camera: CameraModel, *, prior: RowGuidance | None = None) -> RowGuidance:
    """The navigation unit on one frame: detect the rows, then the robot's pose relative to its own row (the
    detected row nearest the prior's lateral offset, or without one the row nearest the image centre-line).
    The on-board robot shares one FramePerception per frame instead of calling this."""
    return FramePerception(frame, camera).guidance(prior=prior)


@dataclass(frozen=True)
class ViewWindowParams:
    """samples: ground points taken down the image's centre column (the navigation unit samples its row the same
    way, evenly in image rows); max_forward_m as in GuidanceParams."""

    samples: int = GuidanceParams().n_samples
    max_forward_m: float = GuidanceParams().max_forward_m


def view_window_x(camera: CameraModel, *, params: ViewWindowParams = ViewWindowParams()) -> np.ndarray:
    """Forward distances (m, robot frame) of ground points sampled evenly in image rows down the centre column."""
    v = np.linspace(0.0, camera.height_px - 1.0, params.samples)
    uv = np.stack([np.full_like(v, camera.cx), v], axis=1)
    x = camera.pixels_to_ground(uv)[:, 0]
    x = x[np.isfinite(x) & (x <= params.max_forward_m)]
    if len(x) < 2:
        raise ValueError("the camera sees too little ground ahead to guide on")
    return np.sort(x)


@dataclass(frozen=True)
class LineFit:
    lateral_offset_m: float
    heading_error_rad: float


# Map points are taken this much beyond the window on each side, so the interpolation never runs off them.
_WINDOW_MARGIN_M = 0.5
_WINDOW_STEP_M = 0.05


def expected_guidance(path: Path, pose: Pose2D, s_m: float, window_x_m: np.ndarray) -> LineFit:
    """The line y = a + b·x (robot frame) fitted through the path over the camera window, seen from `pose` whose
    projection on the path is at s_m: a is reported as the offset, atan(b) as the heading (RowGuidance's signs)."""
    s = np.arange(s_m + window_x_m[0] - _WINDOW_MARGIN_M, s_m + window_x_m[-1] + _WINDOW_MARGIN_M, _WINDOW_STEP_M)
    rel = path.position(s) - np.array([pose.x_m, pose.y_m])
    c, sn = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    xr = c * rel[:, 0] + sn * rel[:, 1]
    yr = -sn * rel[:, 0] + c * rel[:, 1]
    order = np.argsort(xr)
    y_at = np.interp(window_x_m, xr[order], yr[order])
    slope, intercept = np.polyfit(window_x_m, y_at, 1)
    return LineFit(lateral_offset_m=float(intercept), heading_error_rad=float(math.atan(slope)))
