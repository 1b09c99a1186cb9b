"""Driving a headland turn on board: where to aim it, how far it may reach, how fast to enter it, and the
command that tracks its path on odometry. Pure functions (the loop holds the state); planning the turn's shape is
agritwin.robot.turns.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

from agritwin.model.angles import wrap_angle
from agritwin.robot.control import Command, ControlParams, tracking_yaw_rate
from agritwin.robot.path import Path
from agritwin.robot.turns import TurnPlan
from agritwin.types import Pose2D

# Rows "two smallest radii apart" allow this much rounding (0.75 m rows, 0.375 m radius).
_TIGHT_TOLERANCE_M = 1e-6


def aim_short(start: Pose2D, goal: Pose2D, params: ControlParams) -> tuple[Pose2D, np.ndarray]:
    """The turn's goal moved turn_slip_m back across the next row towards the start (at most half the way), and
    that shift, undone on odometry when the turn ends. Only for the tight turns between rows at most two smallest
    radii apart, where the inner wheels nearly stall and the robot slides outwards every time; wider turns slide
    less, and not always the same way."""
    p = params
    normal = np.array([-math.sin(goal.yaw_rad), math.cos(goal.yaw_rad)])
    back = float(np.dot([start.x_m - goal.x_m, start.y_m - goal.y_m], normal))
    slip = p.turn_slip_m if abs(back) <= 2.0 * p.min_turn_radius_m + _TIGHT_TOLERANCE_M else 0.0
    shift = math.copysign(min(slip, abs(back) / 2.0), back) * normal
    return Pose2D(goal.x_m + shift[0], goal.y_m + shift[1], goal.yaw_rad), -shift


def turn_budget_m(overrun_m: float, *, headland_width_m: float, turn_zone_m: Optional[float],
                  params: ControlParams) -> float:
    """How far ahead of its start (overrun_m beyond the mapped row end, in odometry) a turn may reach."""
    p = params
    budget = headland_width_m - p.robot_half_length_m - p.turn_overshoot_margin_m - overrun_m
    if turn_zone_m is not None:
        # Turns start exit_clearance_m past the row end as the camera saw it: odometry may place that decimetres
        # off the mapped end, while the zone is about where the robot really is.
        budget = min(budget, turn_zone_m - p.exit_clearance_m)
    return budget


def turn_entry_speed(plans: Sequence[TurnPlan], leg: int, params: ControlParams) -> float:
    """The speed to arrive at the turn after `leg` with, so its first arc is not overshot."""
    p = params
    v = p.turn_speed_mps
    if leg < len(plans):
        v = min(v, p.turn_yaw_rate_share * p.max_yaw_rate_radps * plans[leg].radius_m)
    return v


def turn_command(path: Path, s_m: float, pose: Pose2D, foot_offset_m: float, foot_heading_rad: float, *,
                 mission_speed_mps: float, leg_index: int, params: ControlParams) -> Command:
    """Track the turn path at s_m (the robot's foot on it, offset and path heading there) on odometry: pivot on
    the spot when far off the path's direction, else drive at the turn speed, slower where the path curves more
    than the yaw-rate share allows."""
    p = params
    lateral = -foot_offset_m
    heading = wrap_angle(foot_heading_rad - pose.yaw_rad)
    if abs(heading) > p.pivot_heading_rad:
        # Far off the path's direction: turn on the spot first (a skid-steer can), then drive on.
        yaw_rate = math.copysign(p.turn_yaw_rate_share * p.max_yaw_rate_radps, heading)
        return Command(speed_mps=0.0, yaw_rate_radps=yaw_rate, mode="turn", steer_source="odometry",
                       leg_index=leg_index, lateral_m=lateral, heading_rad=heading)
    v = min(p.turn_speed_mps, mission_speed_mps)
    ahead = path.curvature(np.linspace(s_m, s_m + v * p.curvature_preview_s + p.turn_path_step_m, 4))
    kappa_max = float(np.max(np.abs(ahead)))
    if kappa_max > 0:
        v = min(v, p.turn_yaw_rate_share * p.max_yaw_rate_radps / kappa_max)
    kappa = path.curvature(s_m + v * p.curvature_preview_s)
    yaw_rate = tracking_yaw_rate(lateral, heading, curvature_1pm=kappa, speed_mps=v, gains=p.turn_gains)
    return Command(speed_mps=v, yaw_rate_radps=yaw_rate, mode="turn", steer_source="odometry",
                   leg_index=leg_index, lateral_m=lateral, heading_rad=heading)
