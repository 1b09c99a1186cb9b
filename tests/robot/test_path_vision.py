import math

import numpy as np
import pytest

from agritwin.camera_model import CameraModel
from agritwin.robot.mission import Mission, MissionError, RowLeg
from agritwin.robot.path import Path
from agritwin.robot.vision import expected_guidance, view_window_x
from agritwin.types import Pose2D

from .kinsim import arc_row, straight_row


def test_projection_gives_progress_signed_offset_and_heading():
    path = Path.from_polyline(straight_row(10.0), extend_m=2.0)
    f = path.project((3.0, 0.2))
    assert (f.s_m, f.offset_m, f.heading_rad, f.curvature_1pm) == pytest.approx((3.0, 0.2, 0.0, 0.0))
    assert path.project((11.5, -0.1)).s_m == pytest.approx(11.5)  # the straight extension past the end
    assert path.project((-1.0, 0.0)).s_m == pytest.approx(-1.0)


def test_arc_curvature_and_windowed_projection():
    path = Path.from_polyline(arc_row(10.0, 1.0))
    assert np.median(path.curvatures_1pm[1:-1]) == pytest.approx(0.1, rel=1e-3)
    f = path.project((0.0, 0.0), s_hint_m=5.0, window_back_m=0.5, window_ahead_m=0.5)
    assert f.s_m == pytest.approx(4.5, abs=1e-3)  # the window keeps the search near the hint


def test_view_window_matches_the_camera_footprint():
    x = view_window_x(CameraModel())
    assert x[0] == pytest.approx(0.445, abs=0.01) and x[-1] == pytest.approx(1.73, abs=0.02)


def test_expected_guidance_on_a_straight_row_is_the_pose_error():
    path = Path.from_polyline(straight_row(10.0))
    g = expected_guidance(path, Pose2D(2.0, -0.05, math.radians(-3)), 2.0, view_window_x(CameraModel()))
    assert g.heading_error_rad == pytest.approx(math.radians(3), abs=1e-6)
    assert g.lateral_offset_m == pytest.approx(0.05 / math.cos(math.radians(3)), abs=1e-4)


def test_expected_guidance_on_a_curve_shows_the_secant_bias():
    path = Path.from_polyline(arc_row(10.0, 1.0))
    pose = path.pose(3.0)
    g = expected_guidance(path, pose, 3.0, view_window_x(CameraModel()))
    # Exactly on the row, a straight line through what the camera sees still reads left and offset.
    assert g.heading_error_rad == pytest.approx(0.1075, abs=0.01)
    assert g.lateral_offset_m == pytest.approx(-0.05, abs=0.01)


def test_mission_validation():
    with pytest.raises(MissionError):
        RowLeg(row_id=0, centerline=np.zeros((1, 2)))
    with pytest.raises(MissionError):
        Mission("r", (), speed_mps=1.0, headland_width_m=3.0)
    with pytest.raises(MissionError):
        Mission("r", (RowLeg(0, straight_row(5.0)),), speed_mps=0.0, headland_width_m=3.0)
    assert RowLeg(0, straight_row(5.0)).length_m == pytest.approx(5.0)
