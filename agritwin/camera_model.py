"""Pinhole model of the robot's camera: intrinsics plus its pose on the robot. Pure numpy.

Frames: the robot frame has x forward, y left, z up, origin on the ground under the robot's centre.
The camera frame follows OpenCV: x right, y down, z along the optical axis. Pixel coordinates are
continuous with the centre of pixel (row r, column c) at (u=c, v=r), so cx = (W-1)/2, cy = (H-1)/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class CameraModel:
    width_px: int = 400
    height_px: int = 300
    vfov_deg: float = 45.0
    height_m: float = 1.10
    tilt_from_vertical_deg: float = 30.0
    forward_m: float = 0.30
    lateral_m: float = 0.0
    fps: float = 15.0
    near_m: float = 0.05
    far_m: float = 20.0
    # Radial lens distortion (OpenCV's k1, k2): x_d = x (1 + k1 r² + k2 r⁴) in normalised coordinates. The
    # projection methods here are the ideal pinhole; a renderer distorts its frames with these, and a navigation
    # unit undistorts pixels with `undistort_pixels` before using them.
    distortion_k1: float = 0.0
    distortion_k2: float = 0.0
    _r_cam_to_robot: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.width_px < 1 or self.height_px < 1:
            raise ValueError("camera image size must be at least 1×1 pixel")
        if not 1.0 < self.vfov_deg < 170.0:
            raise ValueError(f"camera vfov_deg must be in (1, 170), got {self.vfov_deg}")
        if self.height_m <= 0:
            raise ValueError(f"camera height_m must be > 0, got {self.height_m}")
        if not 0.0 <= self.tilt_from_vertical_deg < 90.0:
            raise ValueError(f"camera tilt_from_vertical_deg must be in [0, 90), got {self.tilt_from_vertical_deg}")
        t = math.radians(self.tilt_from_vertical_deg)
        z_axis = np.array([math.sin(t), 0.0, -math.cos(t)])
        x_axis = np.array([0.0, -1.0, 0.0])
        y_axis = np.cross(z_axis, x_axis)
        object.__setattr__(self, "_r_cam_to_robot", np.stack([x_axis, y_axis, z_axis], axis=1))

    @property
    def fy(self) -> float:
        return (self.height_px / 2.0) / math.tan(math.radians(self.vfov_deg) / 2.0)

    @property
    def fx(self) -> float:
        return self.fy

    @property
    def cx(self) -> float:
        return (self.width_px - 1) / 2.0

    @property
    def cy(self) -> float:
        return (self.height_px - 1) / 2.0

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def position_robot(self) -> np.ndarray:
        """Optical centre in the robot frame (m)."""
        return np.array([self.forward_m, self.lateral_m, self.height_m])

    @property
    def rotation_cam_to_robot(self) -> np.ndarray:
        """3×3 matrix whose columns are the camera's x, y, z axes in the robot frame."""
        return self._r_cam_to_robot.copy()

    def undistort_pixels(self, uv: np.ndarray) -> np.ndarray:
        """N×2 pixels of the (distorted) camera image -> where the ideal pinhole camera would see them."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        if self.distortion_k1 == 0.0 and self.distortion_k2 == 0.0:
            return uv.copy()
        import cv2

        dist = np.array([self.distortion_k1, self.distortion_k2, 0.0, 0.0])
        return cv2.undistortPoints(uv[:, None, :], self.K, dist, P=self.K).reshape(-1, 2)

    def project_robot_points(self, points_robot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project N×3 robot-frame points to pixels. Returns (N×2 pixel coordinates, N bool in front)."""
        pts = np.atleast_2d(np.asarray(points_robot, dtype=float))
        cam = (pts - self.position_robot) @ self._r_cam_to_robot
        z = cam[:, 2]
        in_front = z > 1e-9
        zs = np.where(in_front, z, np.nan)
        u = self.fx * cam[:, 0] / zs + self.cx
        v = self.fy * cam[:, 1] / zs + self.cy
        return np.stack([u, v], axis=1), in_front

    def pixels_to_ground(self, uv: np.ndarray) -> np.ndarray:
        """Intersect the rays through N×2 pixels with the ground (z=0). Returns N×2 robot-frame (x, y);
        rows are NaN for pixels whose ray does not reach the ground ahead."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        rays_cam = np.stack(
            [(uv[:, 0] - self.cx) / self.fx, (uv[:, 1] - self.cy) / self.fy, np.ones(len(uv))], axis=1
        )
        rays = rays_cam @ self._r_cam_to_robot.T
        dz = rays[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(dz < -1e-9, -self.height_m / dz, np.nan)
        ground = self.position_robot[None, :2] + s[:, None] * rays[:, :2]
        return ground

    def ground_to_pixels(self, xy_robot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project N×2 ground points (robot frame, z=0) to pixels; also returns whether each is in front."""
        xy = np.atleast_2d(np.asarray(xy_robot, dtype=float))
        pts = np.concatenate([xy, np.zeros((len(xy), 1))], axis=1)
        return self.project_robot_points(pts)

    def ground_homography(self) -> np.ndarray:
        """3×3 homography mapping robot-frame ground (x, y, 1) to pixel (u, v, 1)."""
        r_robot_to_cam = self._r_cam_to_robot.T
        t = -r_robot_to_cam @ self.position_robot
        h = self.K @ np.stack([r_robot_to_cam[:, 0], r_robot_to_cam[:, 1], t], axis=1)
        return h / h[2, 2]
