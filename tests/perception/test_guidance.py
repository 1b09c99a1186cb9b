import math

import numpy as np
import pytest

from agritwin.camera_model import CameraModel
from agritwin.perception.guidance import row_guidance
from agritwin.perception.rows import detect_rows

ROW_SPACING_M = 0.75
ROW_HALF_WIDTH_M = 0.06


def field_image(camera: CameraModel, *, offset_m: float, heading_rad: float) -> np.ndarray:
    """Rows on the ground, y = offset + k·spacing + tan(heading)·x in the robot frame, seen through the camera."""
    v, u = np.mgrid[0:camera.height_px, 0:camera.width_px]
    ground = camera.pixels_to_ground(np.stack([u.ravel(), v.ravel()], axis=1))
    lateral = (ground[:, 1] - offset_m - math.tan(heading_rad) * ground[:, 0]) * math.cos(heading_rad)
    dist = np.abs((lateral + ROW_SPACING_M / 2) % ROW_SPACING_M - ROW_SPACING_M / 2)
    plant = (dist < ROW_HALF_WIDTH_M) & (ground[:, 0] < 12.0)
    img = np.where(plant[:, None], [[50, 160, 40]], [[125, 95, 65]]).reshape(camera.height_px, camera.width_px, 3)
    return img.astype(np.uint8)


@pytest.mark.parametrize("offset_m, heading_deg", [(0.0, 0.0), (0.08, 0.0), (-0.1, 4.0), (0.05, -6.0)])
def test_guidance_recovers_offset_and_heading(offset_m, heading_deg):
    cam = CameraModel()
    det = detect_rows(field_image(cam, offset_m=offset_m, heading_rad=math.radians(heading_deg)))
    g = row_guidance(det, cam)
    assert g.lateral_offset_m == pytest.approx(offset_m, abs=0.02)
    assert math.degrees(g.heading_error_rad) == pytest.approx(heading_deg, abs=1.0)
    assert 0.5 <= g.confidence <= 1.0


def test_guidance_without_rows_has_zero_confidence():
    cam = CameraModel()
    g = row_guidance(detect_rows(np.zeros((300, 400, 3), np.uint8)), cam)
    assert (g.lateral_offset_m, g.heading_error_rad, g.confidence) == (0.0, 0.0, 0.0)


def test_guidance_scales_a_resized_frame():
    import cv2

    cam = CameraModel()
    img = field_image(cam, offset_m=0.06, heading_rad=0.0)
    small = cv2.resize(img, (200, 150), interpolation=cv2.INTER_AREA)
    g = row_guidance(detect_rows(small), cam)
    assert g.lateral_offset_m == pytest.approx(0.06, abs=0.03)


def test_attitude_aided_projection_undoes_a_tilted_body():
    """Ground points seen by the camera of a rolled and pitched body come back where they are when the guidance
    projects with that attitude, and land centimetres off when it assumes the body level."""
    from agritwin.perception.guidance import body_tilt, tilted_pixels_to_ground

    camera = CameraModel()
    tilt = body_tilt(math.radians(3.0), math.radians(-2.0))
    ground = np.array([[x, y] for x in (0.6, 1.0, 1.4) for y in (-0.2, 0.0, 0.2)])
    # Pixels of those level-frame ground points from the tilted camera.
    eye = tilt @ camera.position_robot
    r_cam = tilt @ camera.rotation_cam_to_robot
    cam = (np.column_stack([ground, np.zeros(len(ground))]) - eye) @ r_cam
    uv = np.stack([camera.fx * cam[:, 0] / cam[:, 2] + camera.cx, camera.fy * cam[:, 1] / cam[:, 2] + camera.cy], 1)
    np.testing.assert_allclose(tilted_pixels_to_ground(camera, uv, tilt), ground, atol=1e-9)
    assert np.abs(camera.pixels_to_ground(uv) - ground).max() > 0.03
