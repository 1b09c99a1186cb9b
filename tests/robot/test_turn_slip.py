"""Skid-steer slip in headland turns: the loop aims turn_slip_m short of the next row and moves odometry on by as
much when the turn ends (the PyBullet robot slides outwards ~0.2 m in a U-turn; the kinematic twin does not)."""

import math

import numpy as np

from agritwin.robot.control import ControlParams

from .kinsim import ROW_SPACING_M, run, straight_row

LENGTH_M = 8.0


def _two_rows(slip_m):
    rows = [straight_row(LENGTH_M, y_m=k * ROW_SPACING_M) for k in range(2)]
    legs = [rows[0], rows[1][::-1].copy()]
    return run(legs, speed_mps=0.5, rows=rows, params=ControlParams(turn_slip_m=slip_m), max_time_s=80.0)


def test_turn_aims_short_by_the_slip_and_odometry_is_moved_on_at_its_end():
    trace, loop = _two_rows(0.2)
    end = loop.turn_plans[0].path.points[-1]
    assert abs(end[1] - (ROW_SPACING_M - 0.2)) < 1e-6  # aimed 0.2 m short, towards row 0
    first_row_tick = next(i for i, (m, r) in enumerate(zip(trace.mode, trace.row_id)) if m == "row" and r == 1)
    # This robot does not slide: it truly ends the turn 0.2 m short; moved on, odometry is 0.2 m off the truth
    # until vision pulls the robot onto its row (the acquisition gate accepts that first correction).
    assert abs(trace.pose[first_row_tick].y_m - (ROW_SPACING_M - 0.2)) < 0.06
    late = [p.y_m for p, m, r in zip(trace.pose, trace.mode, trace.row_id) if m == "row" and r == 1 and p.x_m < 4.0]
    assert late and np.max(np.abs(np.array(late) - ROW_SPACING_M)) < 0.03
    assert loop.done


def test_no_slip_lands_on_the_row():
    trace, loop = _two_rows(0.0)
    end = loop.turn_plans[0].path.points[-1]
    assert abs(end[1] - ROW_SPACING_M) < 1e-6
    assert loop.done


def test_slip_never_aims_past_half_way():
    rows = [straight_row(LENGTH_M, y_m=k * 0.3) for k in range(2)]
    legs = [rows[0], rows[1][::-1].copy()]
    trace, loop = run(legs, speed_mps=0.5, rows=rows, params=ControlParams(turn_slip_m=0.5, min_turn_radius_m=0.15,
                                                                             tight_turn_radius_m=0.1),
                      max_time_s=80.0)
    end = loop.turn_plans[0].path.points[-1]
    assert math.isclose(end[1], 0.15, abs_tol=1e-6)


def test_wider_turns_are_not_shifted():
    rows = [straight_row(LENGTH_M, y_m=k * ROW_SPACING_M) for k in range(4)]
    legs = [rows[0], rows[3][::-1].copy()]
    trace, loop = run(legs, speed_mps=0.5, rows=rows, params=ControlParams(turn_slip_m=0.2), max_time_s=80.0)
    end = loop.turn_plans[0].path.points[-1]
    assert abs(end[1] - 3 * ROW_SPACING_M) < 1e-6 and loop.done
