"""Dispatched robots park deep in the headland while they wait, and reverse out to turn (issue 6): a waiting robot
must not stand at its row end, where it would block the neighbouring rows (a robot is wider than the row spacing)."""

import math

import numpy as np
import pytest

from agritwin.robot.control import ControlParams
from agritwin.robot.mission import MissionError, RowLeg

from .kinsim import ROW_SPACING_M, run, straight_row

LENGTH_M = 8.0
PARK_M = 2.4
TURN_ZONE_M = 1.0


def _dispatch(rows_ids, lines, *, park_m, hold_until_s=0.0):
    """Release the rows in order, each as soon as the robot waits (after hold_until_s for the second)."""
    queue = list(rows_ids)
    released = []

    def on_tick(loop, t):
        if not loop.waiting:
            return
        if not queue:
            loop.finish()
            return
        if loop.legs_completed > 0 and t < hold_until_s:
            return
        k = queue.pop(0)
        line = lines[k] if len(released) % 2 == 0 else lines[k][::-1].copy()
        loop.release(RowLeg(row_id=k, centerline=line), park_m=park_m)
        released.append((t, k))
    return on_tick, released


def _drive(park_m, *, hold_until_s=0.0, rows_apart=1):
    lines = [straight_row(LENGTH_M, y_m=k * ROW_SPACING_M) for k in range(rows_apart + 1)]
    on_tick, released = _dispatch([0, rows_apart], lines, park_m=park_m, hold_until_s=hold_until_s)
    trace, loop = run([lines[0]], speed_mps=0.5, rows=lines, dispatched=True, turn_zone_m=TURN_ZONE_M,
                      on_tick=on_tick, max_time_s=120.0)
    return trace, loop, released


def test_waits_parked_beyond_the_turn_zone_then_reverses_out_and_turns():
    trace, loop, released = _drive(PARK_M, hold_until_s=40.0)
    assert loop.done and [k for _, k in released] == [0, 1]
    modes = trace.mode
    # After the first row: exit → park → wait (held) → unpark → turn → row.
    seq = [m for i, m in enumerate(modes) if i == 0 or m != modes[i - 1]]
    assert seq[:7] == ["row", "exit", "park", "wait", "unpark", "turn", "row"]
    waiting = [p for p, m, t in zip(trace.pose, modes, trace.t) if m == "wait" and 20.0 < t < 40.0]
    assert waiting
    xs = np.array([p.x_m for p in waiting])
    ys = np.array([p.y_m for p in waiting])
    assert np.all(np.abs(xs - (LENGTH_M + PARK_M)) < 0.1) and np.all(np.abs(ys) < 0.03)
    unpark = [c for c, m in zip(trace.cmd, modes) if m == "unpark"]
    assert unpark and all(c.speed_mps < 0 for c in unpark)
    # The turn stays inside the turn zone; the robot is back on its row line when it reaches the turn.
    turn_xy = np.array([[p.x_m, p.y_m] for p, m in zip(trace.pose, modes) if m == "turn"])
    assert turn_xy[:, 0].max() <= LENGTH_M + TURN_ZONE_M + 0.05
    assert loop.turn_plans[-1].forward_extent_m <= TURN_ZONE_M - ControlParams().exit_clearance_m + 1e-6
    # And it parks again at the far end of its second row, heading back, park_m beyond that row's end (x = 0).
    last = trace.pose[-1]
    assert abs(last.x_m + PARK_M) < 0.1 and abs(last.y_m - ROW_SPACING_M) < 0.05
    assert abs(math.cos(last.yaw_rad) + 1.0) < 0.01


def test_without_a_parking_spot_it_waits_at_the_exit_point():
    trace, loop, _ = _drive(None)
    assert loop.done and "park" not in trace.mode and "unpark" not in trace.mode
    first_wait = next(p for p, m, t in zip(trace.pose, trace.mode, trace.t) if m == "wait" and t > 1.0)
    assert abs(first_wait.x_m - (LENGTH_M + ControlParams().exit_clearance_m)) < 0.1


def test_far_rows_get_a_turn_inside_the_zone():
    trace, loop, _ = _drive(PARK_M, rows_apart=3)
    assert loop.done
    plan = loop.turn_plans[-1]
    assert plan.kind == "U" and plan.radius_m <= TURN_ZONE_M - ControlParams().exit_clearance_m + 1e-9


def test_turn_zone_too_small_for_any_turn_is_refused():
    lines = [straight_row(LENGTH_M, y_m=k * ROW_SPACING_M) for k in range(2)]

    def on_tick(loop, t):
        if loop.waiting and loop.legs_completed == 0:
            loop.release(RowLeg(row_id=0, centerline=lines[0]), park_m=PARK_M)
    trace, loop = run([lines[0]], speed_mps=0.5, rows=lines, dispatched=True, turn_zone_m=0.55, on_tick=on_tick,
                      max_time_s=40.0)
    with pytest.raises(MissionError, match="no headland turn fits"):
        loop.preview_turn(RowLeg(row_id=1, centerline=lines[1][::-1].copy()))


def test_shift_backs_into_the_row_just_done_and_drives_out_forward_to_turn():
    """A waiting robot moved out of a neighbour's way (the fleet's make-way move) reverses back into its row, waits
    there, and on its next release drives forward to the exit point before turning."""
    lines = [straight_row(LENGTH_M, y_m=k * ROW_SPACING_M) for k in range(2)]
    retreat_m = 1.5
    state = {"shifted": None}

    def on_tick(loop, t):
        if not loop.waiting:
            return
        if loop.legs_completed == 0:
            loop.release(RowLeg(row_id=0, centerline=lines[0]), park_m=PARK_M)
        elif state["shifted"] is None:
            loop.shift(-retreat_m)
            state["shifted"] = t
        elif loop.legs_completed == 1 and t > state["shifted"] + 20.0:
            loop.release(RowLeg(row_id=1, centerline=lines[1][::-1].copy()), park_m=PARK_M)
        elif loop.legs_completed == 2:
            loop.finish()
    trace, loop = run([lines[0]], speed_mps=0.5, rows=lines, dispatched=True, turn_zone_m=TURN_ZONE_M,
                      on_tick=on_tick, max_time_s=120.0)
    assert loop.done and loop.legs_completed == 2
    modes = trace.mode
    seq = [m for i, m in enumerate(modes) if i == 0 or m != modes[i - 1]]
    assert seq[:9] == ["row", "exit", "park", "wait", "shift", "wait", "unpark", "turn", "row"]
    shift = [c.speed_mps for c, m in zip(trace.cmd, modes) if m == "shift"]
    assert shift and all(v < 0 for v in shift)
    waited = [p for p, m, t in zip(trace.pose, modes, trace.t) if m == "wait" and state["shifted"] + 2 < t]
    waited = waited[:50]
    assert waited and all(abs(p.x_m - (LENGTH_M - retreat_m)) < 0.1 and abs(p.y_m) < 0.03 for p in waited)
    unpark = [c.speed_mps for c, m in zip(trace.cmd, modes) if m == "unpark"]
    assert unpark and all(v > 0 for v in unpark)
    turn_xy = np.array([[p.x_m, p.y_m] for p, m in zip(trace.pose, modes) if m == "turn"])
    assert turn_xy[:, 0].min() >= LENGTH_M + ControlParams().exit_clearance_m - 0.1


def test_shift_is_refused_at_the_start_and_while_driving():
    lines = [straight_row(LENGTH_M)]
    seen = []

    def on_tick(loop, t):
        if loop.waiting and not seen:
            with pytest.raises(MissionError, match="at its start"):
                loop.shift(-1.0)
            loop.release(RowLeg(row_id=0, centerline=lines[0]), park_m=PARK_M)
            seen.append(t)
        elif loop.mode == "row" and len(seen) == 1:
            with pytest.raises(MissionError, match="shift while row"):
                loop.shift(-1.0)
            seen.append(t)
    run([lines[0]], speed_mps=0.5, rows=lines, dispatched=True, turn_zone_m=TURN_ZONE_M, on_tick=on_tick,
        max_time_s=5.0)
    assert len(seen) == 2
