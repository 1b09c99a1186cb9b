"""The on-board loop closed over the kinematic twin (synthetic guidance: σ 5 mm, 0.3°; yaw-rate error ±10 %;
50 ms command delay; 15 fps camera; 10 Hz loop)."""

import math

import numpy as np
import pytest

from agritwin.robot.control import ControlParams
from agritwin.types import Pose2D

from .kinsim import ROW_SPACING_M, SynthVision, arc_row, cross_track, run, sine_row, straight_row

ROW_LENGTH_M = 20.0


def stats(e: np.ndarray) -> tuple[float, float]:
    return float(np.sqrt(np.mean(e**2))), float(np.percentile(np.abs(e), 95))


@pytest.mark.parametrize("speed", [0.5, 1.0])
@pytest.mark.parametrize("yaw_scale", [0.9, 1.1])
def test_straight_row_cross_track(speed, yaw_scale):
    line = straight_row(ROW_LENGTH_M)
    trace, loop = run([line], speed_mps=speed, yaw_scale=yaw_scale, seed=1)
    rms, p95 = stats(cross_track(trace, line, row_id=0))
    assert rms <= 0.02 and p95 <= 0.04
    assert loop.done


@pytest.mark.parametrize("speed", [0.5, 1.0])
@pytest.mark.parametrize("yaw_scale", [0.9, 1.1])
@pytest.mark.parametrize("shape", ["sine", "arc"])
def test_curved_row_cross_track(shape, speed, yaw_scale):
    line = sine_row(ROW_LENGTH_M) if shape == "sine" else arc_row(10.0, ROW_LENGTH_M / 10.0)
    trace, loop = run([line], speed_mps=speed, yaw_scale=yaw_scale, seed=2)
    rms, _ = stats(cross_track(trace, line, row_id=0))
    assert rms <= 0.03
    assert loop.done


@pytest.mark.parametrize("speed", [0.5, 1.0])
def test_converges_from_10cm_and_5deg(speed):
    line = straight_row(ROW_LENGTH_M)
    trace, _ = run([line], speed_mps=speed, start=Pose2D(0.0, -0.10, math.radians(-5)))
    e = cross_track(trace, line, row_id=0)
    assert abs(e[0]) == pytest.approx(0.10, abs=0.01)
    settled = cross_track(trace, line, row_id=0, skip_m=3.0)
    assert np.abs(settled).max() <= 0.02


def test_vision_is_in_command_not_odometry():
    # A navigation unit that reads the row 5 cm further left than it is: the robot follows vision off the map.
    line = straight_row(ROW_LENGTH_M)
    vision = SynthVision([line], np.random.default_rng(3), bias_m=0.05)
    trace, _ = run([line], speed_mps=1.0, vision=vision)
    e = cross_track(trace, line, row_id=0, skip_m=5.0)
    assert np.mean(e) == pytest.approx(0.05, abs=0.01)


def test_vision_corrects_drifted_odometry():
    # Odometry off by 8 cm and 1° (drift): vision brings the robot back onto the true row.
    line = straight_row(ROW_LENGTH_M)
    trace, loop = run([line], speed_mps=1.0, odom_offset=(0.0, 0.08, math.radians(1.0)))
    rms, _ = stats(cross_track(trace, line, row_id=0, skip_m=3.0))
    assert rms <= 0.02 and loop.done


def test_one_metre_gap_does_not_lose_the_row():
    line = straight_row(ROW_LENGTH_M)
    vision = SynthVision([line], np.random.default_rng(4), gaps_m=[(0, 8.0, 9.0)])
    trace, loop = run([line], speed_mps=1.0, vision=vision, yaw_scale=1.1)
    sources = [c.steer_source for c in trace.cmd if c.mode == "row"]
    assert "odometry" in sources  # the gap was noticed and bridged
    assert "lost" not in trace.mode and loop.done
    rms, p95 = stats(cross_track(trace, line, row_id=0))
    assert rms <= 0.02 and p95 <= 0.04


def test_long_blackout_stops_the_robot():
    line = straight_row(ROW_LENGTH_M)
    vision = SynthVision([line], np.random.default_rng(5), gaps_m=[(0, 5.0, 15.0)])
    trace, loop = run([line], speed_mps=1.0, vision=vision, max_time_s=30.0)
    assert trace.mode[-1] == "lost" and trace.cmd[-1].speed_mps == 0.0 and not loop.done
    stop_x = trace.pose[-1].x_m
    assert 5.0 < stop_x < 5.0 + ControlParams().max_blind_m + 2.0


def test_end_of_row_is_detected_then_done_after_the_last_leg():
    line = straight_row(10.0)
    trace, loop = run([line], speed_mps=1.0)
    modes = trace.mode
    first_exit = modes.index("exit")
    x_exit = trace.pose[first_exit].x_m
    assert 10.0 <= x_exit <= 10.2  # end declared at the mapped end, crop gone from view
    assert modes[-1] == "done" and loop.done and trace.cmd[-1].speed_mps == 0.0
    clear = trace.pose[-1].x_m - 10.0
    assert ControlParams().exit_clearance_m <= clear <= ControlParams().exit_clearance_m + 0.15


@pytest.mark.parametrize("rows_apart", [1, 2])
@pytest.mark.parametrize("speed", [0.5, 1.0])
@pytest.mark.parametrize("headland_m", [1.5, 3.0])
def test_u_turn_stays_in_the_headland_and_lands_on_the_next_row(rows_apart, speed, headland_m):
    length = 10.0
    rows = [straight_row(length, y_m=k * ROW_SPACING_M) for k in range(2 * rows_apart + 1)]
    order = [0, rows_apart, 2 * rows_apart]
    legs = [rows[k] if i % 2 == 0 else rows[k][::-1].copy() for i, k in enumerate(order)]
    trace, loop = run(legs, speed_mps=speed, headland_m=headland_m, rows=rows, yaw_scale=0.9)
    assert loop.done and trace.mode[-1] == "done"
    xy = trace.xy()
    beyond = max(xy[:, 0].max() - length, -xy[:, 0].min())
    assert beyond <= headland_m - ControlParams().robot_half_length_m
    assert [p.kind for p in loop.turn_plans] == ["U", "U"]
    for i, leg in enumerate(legs):
        e = cross_track(trace, leg, row_id=i)
        assert len(e) > 0.8 * length * ControlParams().rate_hz / speed
        rms, p95 = stats(e)
        assert rms <= 0.02 and p95 <= 0.04


def test_narrow_headland_turn_still_fits():
    length = 10.0
    rows = [straight_row(length, y_m=k * ROW_SPACING_M) for k in range(2)]
    legs = [rows[0], rows[1][::-1].copy()]
    trace, loop = run(legs, speed_mps=1.0, headland_m=1.0, rows=rows)
    xy = trace.xy()
    assert xy[:, 0].max() - length <= 1.0 - ControlParams().robot_half_length_m
    assert loop.turn_plans[0].kind == "tight" and loop.done
    e = cross_track(trace, legs[1], row_id=1, skip_m=3.0)
    assert stats(e)[0] <= 0.02


def test_headland_too_narrow_is_refused_up_front():
    from agritwin.robot.mission import MissionError

    rows = [straight_row(10.0, y_m=k * ROW_SPACING_M) for k in range(2)]
    with pytest.raises(MissionError):
        run([rows[0], rows[1][::-1].copy()], speed_mps=1.0, headland_m=0.6, rows=rows)


def test_default_navigation_unit_runs_on_a_camera_frame():
    from agritwin.camera_model import CameraModel
    from agritwin.robot.loop import OnboardLoop
    from agritwin.robot.mission import Mission, RowLeg
    from agritwin.types import Frame

    cam = CameraModel()
    v, u = np.mgrid[0:cam.height_px, 0:cam.width_px]
    ground = cam.pixels_to_ground(np.stack([u.ravel(), v.ravel()], axis=1))
    lateral = ground[:, 1] - 0.03  # rows 3 cm to the robot's left
    plant = np.abs((lateral + ROW_SPACING_M / 2) % ROW_SPACING_M - ROW_SPACING_M / 2) < 0.06
    rgb = np.where(plant[:, None], [[50, 160, 40]], [[125, 95, 65]]).reshape(cam.height_px, cam.width_px, 3)
    mission = Mission("r1", (RowLeg(0, straight_row(10.0)),), speed_mps=0.5, headland_width_m=3.0)
    loop = OnboardLoop(mission, cam, Pose2D(0.0, 0.0, 0.0))
    cmd = loop.step(0.0, Frame(rgb=rgb.astype(np.uint8), stamp_s=0.0), Pose2D(0.0, 0.0, 0.0))
    assert cmd.mode == "row" and cmd.guidance is not None and cmd.guidance.confidence >= 0.5
    assert cmd.steer_source == "vision" and cmd.lateral_m == pytest.approx(0.03, abs=0.015) and cmd.yaw_rate_radps > 0


def test_integral_action_takes_out_a_persistent_side_drift():
    """A body sliding 2 cm/s sideways (a side slope, wheels held by furrows) holds the proportional law a few
    centimetres off the row; the integral action (row_integral_time_s) brings the second half of the row back."""
    line = straight_row(10.0)
    errors = {}
    for ti in (0.0, 2.0):
        params = ControlParams(turn_slip_m=0.0, row_integral_time_s=ti)
        trace, loop = run([line], speed_mps=0.5, seed=3, params=params, side_drift_mps=0.02)
        e = cross_track(trace, line, row_id=0, skip_m=5.0)
        errors[ti] = float(np.mean(e))
        assert loop.done
    assert abs(errors[0.0]) > 0.01
    assert abs(errors[2.0]) < 0.3 * abs(errors[0.0])
