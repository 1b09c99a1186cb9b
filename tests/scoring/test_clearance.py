"""Scoring outside the runner (issue 17): robots touching, and one pose scored against its planted row."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from agritwin.scoring.clearance import RobotClearance
from agritwin.scoring.follow import row_sample
from agritwin.types import Pose2D

GEOMETRY = SimpleNamespace(chassis_length_m=0.6, track_width_m=0.75, wheel_width_m=0.08)


def test_side_by_side_closer_than_the_outer_width_is_a_contact():
    c = RobotClearance()
    c.update([(Pose2D(0.0, 0.0, 0.0), GEOMETRY), (Pose2D(0.0, 0.9, 0.0), GEOMETRY)])
    assert c.contacts == 0 and c.min_distance_m == pytest.approx(0.9)
    c.update([(Pose2D(0.0, 0.0, 0.0), GEOMETRY), (Pose2D(0.0, 0.8, 0.0), GEOMETRY)])
    assert c.contacts == 1 and c.as_dict() == {"min_robot_distance_m": 0.8, "contacts": 1}


def test_a_pose_against_its_row_either_direction():
    line = np.array([[0.0, 0.0], [10.0, 0.0]])
    ahead = row_sample(np.array([3.0, 0.02]), 0.01, line)
    assert ahead.cte_m == pytest.approx(0.02) and ahead.heading_rad == pytest.approx(0.01)
    assert ahead.progress_m == pytest.approx(3.0)
    back = row_sample(np.array([3.0, -0.02]), math.pi + 0.01, line)  # driven the other way
    assert back.cte_m == pytest.approx(-0.02) and back.heading_rad == pytest.approx(0.01)
    assert back.progress_m == pytest.approx(7.0)
    assert row_sample(np.array([-1.0, 0.0]), 0.0, line).cte_m is None  # beyond the row's start
