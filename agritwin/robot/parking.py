"""Parking, unparking and making way (fleet robots, in the headland): where along the finished row's line the
robot waits, when it has arrived, and the command that drives it straight along that line. Pure functions (the
loop holds the state).

The camera sees no crop out here, and odometry may be decimetres off across the row and degrees off in heading
after a slipping turn: the robot keeps the row's direction as vision saw it over the row's last metres and does
not steer on its lateral estimate, so it stays on the line it left the row on.
"""

from __future__ import annotations

from typing import Optional

from agritwin.robot.control import Command, ControlParams, tracking_yaw_rate


def park_target_m(s_end_m: float, park_m: Optional[float], *, exit_clearance_m: float) -> float:
    """Where on the current leg the robot waits: park_m beyond the row end where the camera saw it (s_end_m;
    odometry may be decimetres off along the row by now, the seen end is in odometry's own frame), never short of
    the exit point; negative park_m: back inside the row (a spot given by a make-way shift); None: the exit point."""
    exit_s = s_end_m + exit_clearance_m
    if park_m is None:
        return exit_s
    if park_m < 0:
        return s_end_m + park_m
    return max(exit_s, s_end_m + park_m)


def arrived(mode: str, s_m: float, target_m: float, *, tolerance_m: float) -> bool:
    """"park" only goes forward (it stops at or past its spot); "unpark" and "shift" go either way to theirs."""
    if mode == "park":
        return s_m >= target_m - tolerance_m
    return abs(s_m - target_m) <= tolerance_m


def line_command(mode: str, s_m: float, target_m: float, heading_rad: float, *, mission_speed_mps: float,
                 leg_index: int, params: ControlParams) -> Command:
    """Straight along the row's line towards target_m, slowly, forward or in reverse (heading_rad: the heading
    error to the line as vision last saw it; no lateral steering)."""
    p = params
    lateral = 0.0
    v = min(p.turn_speed_mps, mission_speed_mps)
    if s_m < target_m:
        yaw_rate = tracking_yaw_rate(lateral, heading_rad, curvature_1pm=0.0, speed_mps=v, gains=p.turn_gains)
        return Command(speed_mps=v, yaw_rate_radps=yaw_rate, mode=mode, steer_source="odometry",
                       leg_index=leg_index, lateral_m=lateral, heading_rad=heading_rad)
    # Reversing is driving forward, facing backwards, on the reversed path: the heading error is the same and
    # left and right swap.
    yaw_rate = tracking_yaw_rate(-lateral, heading_rad, curvature_1pm=0.0, speed_mps=v, gains=p.turn_gains)
    return Command(speed_mps=-v, yaw_rate_radps=yaw_rate, mode=mode, steer_source="odometry",
                   leg_index=leg_index, lateral_m=lateral, heading_rad=heading_rad)
