"""The steering law, its gains, the loop's parameters and the command it emits.

Steering law (path tracking, shared by rows and headland turns). With e the path's lateral offset from the robot
(left > 0), ψ the path's heading relative to the robot (left > 0) and κ the path curvature (left > 0):

    yaw_rate = v·κ + k_ψ · (ψ + θ(e)),   k_ψ = 2ζ·v/L,   θ(e) = θ_max·tanh(e / (2ζ·L·θ_max))

For small errors this is the linear law yaw_rate = v·κ + k_ψ·ψ + (v/L²)·e, under which the lateral error obeys
ë + (2ζ v/L) ė + (v/L)² e = 0: a second-order response over a *distance* L, the same at every speed
(spatial natural frequency 1/L, damping ζ). θ(e) is the approach angle asked for; the tanh bounds it to θ_max
so a large offset is closed along a straight, Stanley-like approach instead of a sharp swerve. The curvature
term is the feed-forward that keeps the robot on a curved row with zero steady-state error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from agritwin.types import RowGuidance


@dataclass(frozen=True)
class ControlParams:
    """Every gain and limit of the on-board loop (a scenario's `control:` mapping overrides these by name).

    Loop: rate_hz is the rate step() is called at.
    Row tracking: row_settle_distance_m (L) and row_damping_ratio (ζ) of the steering law; row_max_approach_rad
    bounds the approach angle; curvature_preview_s looks the map curvature up that far ahead (loop period plus
    drive lag) so the feed-forward is not late; max_yaw_rate_radps clamps every command.
    Vision: min_confidence accepts a guidance; vision_gate_m / vision_gate_rad reject guidance that disagrees with
    the odometry prediction by more (a neighbour row is 0.75 m away); acquire_gate_m replaces vision_gate_m until
    the first frame of a row is accepted (after a headland turn odometry may be a few decimetres off, skid-steer
    slip; under half the row spacing the nearest row is still the robot's own); vision_smoothing is the per-frame gain of
    the vision-vs-odometry correction (1 = take each frame as is); max_blind_m is how far the robot drives on
    odometry alone inside a row before it stops in mode "lost"; end_window_m is the stretch before a row end where
    losing the crop is expected (the camera sees up to ~1.7 m ahead). Re-anchoring: at a row end odometry is moved
    across the row by the median vision correction of the frames taken over reanchor_window_m of row ending
    reanchor_end_margin_m before the row end (later frames see the crop leave the view). The row end is where the
    camera saw the crop end (RowGuidance.crop_ahead_m) near the mapped end; crop seen end_reseen_m past that point
    again cancels it (it was a gap).
    Row end: end_lost_frames consecutive frames without crop confirm the end; max_overrun_m is how far past the
    mapped end the robot follows a row vision still sees; exit_clearance_m is driven past the end before turning
    (half the robot length plus a margin, so the rear wheels clear the last plants); robot_half_length_m is kept
    free between the turn path and the headland's outer edge, plus turn_overshoot_margin_m for the robot running wide
    of the path (drive lag).
    Turn: turn_speed_mps caps the turn speed; turn_radius_m is the preferred largest arc radius, min_turn_radius_m
    the smallest for a U-turn (narrower row gaps get an Ω turn), tight_turn_radius_m the near-pivot radius used only
    when the headland is too narrow for either; entry_approach_m of straight path on the next row's line before its
    start; turn_settle_distance_m / turn_damping_ratio the law's gains on the turn path; turn_yaw_rate_share caps
    v·κ to that share of max_yaw_rate_radps; pivot_heading_rad: beyond this heading error the robot turns in place;
    antiparallel_tolerance_rad: how far from opposite directions consecutive legs may be; turn_path_step_m is the
    turn path's sampling; turn_end_tolerance_m ends the turn that close to the path's end. turn_slip_m: a skid-steer
    slides outwards in a headland turn, beyond where its odometry says it is; such a tight turn aims that much short
    of the next row and, at its end, odometry is moved that much on, so the robot lands on the row and believes so
    (vision takes the rest). How far it lands off depends on the odometry (U-turns of 0.375 m radius between
    neighbouring rows at 0.5 m/s in the PyBullet world, outwards positive, 20 turns in 6 scenarios,
    benchmarks/turn_landing.py: aiming 0 m short, +0.13…+0.31 m with a gyro and −0.10…+0.14 m on wheels alone;
    0.1 m short, −0.13…+0.15 m for both; 0.2 m short, −0.34…+0.10 m): 0.1 m keeps every landing well inside the
    first frame's acquisition gate. Wider turns are left alone: they slide less, and not always the same way.
    Geometry: leg_extension_m extends each row's line straight beyond its ends (exit, entry, the camera window);
    projection_window_m is how far ahead of the last progress the path is searched.
    Attitude: attitude_aided_projection casts the camera's pixels with the IMU's roll and pitch (agritwin.robot.attitude).
    """

    rate_hz: float = 10.0
    row_settle_distance_m: float = 0.5
    row_damping_ratio: float = 0.9
    row_max_approach_rad: float = 0.5
    curvature_preview_s: float = 0.15
    max_yaw_rate_radps: float = 1.5
    min_speed_for_gains_mps: float = 0.05
    min_confidence: float = 0.5
    vision_gate_m: float = 0.25
    vision_gate_rad: float = 0.25
    acquire_gate_m: float = 0.35
    vision_smoothing: float = 0.5
    max_blind_m: float = 3.0
    end_window_m: float = 2.0
    reanchor_window_m: float = 3.0
    reanchor_end_margin_m: float = 1.0
    end_reseen_m: float = 0.3
    end_lost_frames: int = 3
    max_overrun_m: float = 1.0
    exit_clearance_m: float = 0.5
    robot_half_length_m: float = 0.3
    turn_overshoot_margin_m: float = 0.05
    turn_speed_mps: float = 0.5
    turn_radius_m: float = 1.0
    min_turn_radius_m: float = 0.375
    tight_turn_radius_m: float = 0.1
    entry_approach_m: float = 0.5
    turn_settle_distance_m: float = 0.5
    turn_damping_ratio: float = 0.9
    turn_yaw_rate_share: float = 0.8
    pivot_heading_rad: float = 1.0
    antiparallel_tolerance_rad: float = 0.35
    turn_path_step_m: float = 0.02
    turn_end_tolerance_m: float = 0.05
    turn_slip_m: float = 0.1
    leg_extension_m: float = 10.0
    projection_window_m: float = 2.0
    # Issue 18: project the image onto the ground with the IMU's roll and pitch relative to the ground (needs an IMU).
    attitude_aided_projection: bool = False
    # Issue 18: integral action on the row's lateral error while vision steers. A persistent side force holds the
    # proportional law off the row: wheels running in the furrows of beds formed on the planned lines while the
    # plants stand centimetres off them, a side slope. The integral (time constant row_integral_time_s; 0: off)
    # adds the lateral error's running mean, at most row_integral_limit_m, and is reset at each row.
    row_integral_time_s: float = 0.0
    row_integral_limit_m: float = 0.05

    def __post_init__(self) -> None:
        if not self.rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {self.rate_hz}")
        if not 0 < self.vision_smoothing <= 1:
            raise ValueError(f"vision_smoothing must be in (0, 1], got {self.vision_smoothing}")
        if not self.tight_turn_radius_m <= self.min_turn_radius_m <= self.turn_radius_m:
            raise ValueError("turn radii must satisfy tight_turn_radius_m <= min_turn_radius_m <= turn_radius_m")
        if not (self.row_settle_distance_m > 0 and self.turn_settle_distance_m > 0):
            raise ValueError("settle distances must be > 0")

    @property
    def row_gains(self) -> "TrackingGains":
        return TrackingGains(settle_distance_m=self.row_settle_distance_m, damping_ratio=self.row_damping_ratio,
                             max_approach_rad=self.row_max_approach_rad, max_yaw_rate_radps=self.max_yaw_rate_radps,
                             min_speed_mps=self.min_speed_for_gains_mps)

    @property
    def turn_gains(self) -> "TrackingGains":
        return TrackingGains(settle_distance_m=self.turn_settle_distance_m, damping_ratio=self.turn_damping_ratio,
                             max_approach_rad=self.row_max_approach_rad, max_yaw_rate_radps=self.max_yaw_rate_radps,
                             min_speed_mps=self.min_speed_for_gains_mps)


@dataclass(frozen=True)
class TrackingGains:
    """Parameters of `tracking_yaw_rate`: L (settle_distance_m), ζ (damping_ratio), θ_max (max_approach_rad), the
    yaw-rate clamp, and the lowest speed the gains are scheduled with (so a crawling robot still corrects)."""

    settle_distance_m: float = 0.8
    damping_ratio: float = 0.9
    max_approach_rad: float = 0.5
    max_yaw_rate_radps: float = 1.5
    min_speed_mps: float = 0.05


@dataclass(frozen=True, kw_only=True)
class Command:
    """What the loop asks of the drive this tick. mode: "row" (following row_id), "exit" (past the row end, wheels
    clearing the last plants), "turn" (headland U-turn), "lost" (stopped: vision lost inside a row for too long),
    "done". guidance: what perception said this tick (None when it was not run). steer_source: "vision",
    "odometry" (fallback: the mission's centre-line through odometry, with the last vision correction) or "none".
    lateral_m / heading_rad: the path's offset and heading relative to the robot the law steered on."""

    speed_mps: float
    yaw_rate_radps: float
    mode: str
    row_id: int | None = None
    guidance: RowGuidance | None = None
    steer_source: str = "none"
    leg_index: int | None = None
    progress_m: float | None = None
    lateral_m: float | None = None
    heading_rad: float | None = None


def tracking_yaw_rate(lateral_m: float, heading_rad: float, *, curvature_1pm: float, speed_mps: float,
                      gains: TrackingGains) -> float:
    """Yaw rate (rad/s) that brings the robot onto the path (law in the module docstring), clamped."""
    v_gain = max(abs(speed_mps), gains.min_speed_mps)
    k_heading = 2.0 * gains.damping_ratio * v_gain / gains.settle_distance_m
    approach_scale = 2.0 * gains.damping_ratio * gains.settle_distance_m * gains.max_approach_rad
    approach = gains.max_approach_rad * math.tanh(lateral_m / approach_scale)
    yaw_rate = speed_mps * curvature_1pm + k_heading * (heading_rad + approach)
    return float(min(max(yaw_rate, -gains.max_yaw_rate_radps), gains.max_yaw_rate_radps))
