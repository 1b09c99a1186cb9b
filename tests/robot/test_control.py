import math

import pytest

from agritwin.robot.control import ControlParams, TrackingGains, tracking_yaw_rate

GAINS = TrackingGains(settle_distance_m=0.8, damping_ratio=0.9, max_approach_rad=0.5, max_yaw_rate_radps=1.5)


def test_on_a_straight_path_no_error_means_no_turn():
    assert tracking_yaw_rate(0.0, 0.0, curvature_1pm=0.0, speed_mps=1.0, gains=GAINS) == 0.0


def test_curvature_is_fed_forward():
    assert tracking_yaw_rate(0.0, 0.0, curvature_1pm=0.1, speed_mps=0.5, gains=GAINS) == pytest.approx(0.05)


@pytest.mark.parametrize("lateral, heading", [(0.05, 0.0), (0.0, 0.05)])
def test_turns_towards_a_row_on_the_left(lateral, heading):
    assert tracking_yaw_rate(lateral, heading, curvature_1pm=0.0, speed_mps=1.0, gains=GAINS) > 0
    assert tracking_yaw_rate(-lateral, -heading, curvature_1pm=0.0, speed_mps=1.0, gains=GAINS) < 0


def test_small_errors_follow_the_linear_law_scheduled_on_speed():
    v, L, z = 0.7, GAINS.settle_distance_m, GAINS.damping_ratio
    got = tracking_yaw_rate(0.002, 0.003, curvature_1pm=0.0, speed_mps=v, gains=GAINS)
    assert got == pytest.approx(2 * z * v / L * 0.003 + v / L**2 * 0.002, rel=1e-3)


def test_approach_angle_saturates_and_yaw_rate_is_clamped():
    far = tracking_yaw_rate(5.0, 0.0, curvature_1pm=0.0, speed_mps=0.5, gains=GAINS)
    k_heading = 2 * GAINS.damping_ratio * 0.5 / GAINS.settle_distance_m
    assert far == pytest.approx(k_heading * GAINS.max_approach_rad, rel=1e-3)
    assert tracking_yaw_rate(0.0, 3.0, curvature_1pm=0.0, speed_mps=2.0, gains=GAINS) == GAINS.max_yaw_rate_radps


def test_control_params_give_the_gains_and_reject_bad_values():
    p = ControlParams()
    assert p.row_gains.settle_distance_m == p.row_settle_distance_m
    assert p.turn_gains.settle_distance_m == p.turn_settle_distance_m
    with pytest.raises(ValueError):
        ControlParams(vision_smoothing=0.0)
    with pytest.raises(ValueError):
        ControlParams(min_turn_radius_m=2.0)
    assert math.isclose(ControlParams().rate_hz, 10.0)
