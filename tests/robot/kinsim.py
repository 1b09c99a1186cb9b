"""A small kinematic twin for the on-board loop: a unicycle at 100 Hz with a yaw-rate scale error and a command
delay, a 15 fps camera whose "navigation unit" is synthetic (the true row seen from the true pose at the frame's
time, fitted with a straight line over the camera's ground window, plus noise), and odometry (exact, or with a
constant frame error to stand for drift)."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.robot.control import ControlParams
from agritwin.robot.loop import OnboardLoop
from agritwin.robot.mission import Mission, RowLeg
from agritwin.robot.path import Path
from agritwin.types import Frame, Pose2D, RowGuidance

ROW_SPACING_M = 0.75
# This unicycle does not slide in turns (the PyBullet robot does, and the loop's defaults allow for it).
KINEMATIC_PARAMS = ControlParams(turn_slip_m=0.0)
SIM_DT_S = 0.01
CAMERA_FPS = 15.0
# The synthetic navigation unit fits its line over this ground window (robot frame), a little different from the
# loop's own estimate of the camera window, so the loop's curvature correction is not trivially exact.
SYNTH_WINDOW_X_M = np.linspace(0.5, 1.65, 20)


def straight_row(length_m: float, *, y_m: float = 0.0, step_m: float = 0.1) -> np.ndarray:
    x = np.arange(0.0, length_m + 1e-9, step_m)
    return np.stack([x, np.full_like(x, y_m)], axis=1)


def sine_row(length_m: float, *, amplitude_m: float = 0.3, period_m: float = 10.0, y_m: float = 0.0,
             step_m: float = 0.05) -> np.ndarray:
    x = np.arange(0.0, length_m + 1e-9, step_m)
    return np.stack([x, y_m + amplitude_m * np.sin(2 * math.pi * x / period_m)], axis=1)


def arc_row(radius_m: float, angle_rad: float, *, step_m: float = 0.05) -> np.ndarray:
    """Left arc starting at the origin heading +x."""
    a = np.linspace(0.0, angle_rad, int(radius_m * angle_rad / step_m) + 1)
    return np.stack([radius_m * np.sin(a), radius_m * (1 - np.cos(a))], axis=1)


@dataclass
class SynthVision:
    """Guidance from the true pose against the true rows: the row nearest ahead of the robot, fitted like the
    navigation unit does; confidence is the share of the window with crop (gaps and row ends remove it)."""

    rows: list[np.ndarray]
    rng: np.random.Generator
    lateral_sigma_m: float = 0.005
    heading_sigma_rad: float = math.radians(0.3)
    gaps_m: list[tuple[int, float, float]] = field(default_factory=list)  # (row index, from s, to s)
    bias_m: float = 0.0
    poses: dict = field(default_factory=dict)

    def __post_init__(self):
        self._paths = [Path.from_polyline(r) for r in self.rows]

    def __call__(self, frame: Frame, camera: CameraModel, prior: RowGuidance | None = None) -> RowGuidance:
        pose = self.poses[frame.stamp_s]
        c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
        ahead = np.array([pose.x_m + c, pose.y_m + s])
        feet = [p.project(ahead) for p in self._paths]
        k = int(np.argmin([abs(f.offset_m) for f in feet]))
        path, foot = self._paths[k], feet[k]
        sv = np.arange(foot.s_m - 2.0, foot.s_m + 2.0, 0.02)
        inside = (sv >= 0) & (sv <= path.end_s_m)
        for row, a, b in self.gaps_m:
            if row == k:
                inside &= ~((sv >= a) & (sv <= b))
        rel = path.position(sv) - np.array([pose.x_m, pose.y_m])
        xr, yr = c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]
        in_window = (xr >= SYNTH_WINDOW_X_M[0]) & (xr <= SYNTH_WINDOW_X_M[-1])
        conf = float((inside & in_window).sum() / max(in_window.sum(), 1))
        if conf <= 0.05:
            return RowGuidance(0.0, 0.0, 0.0)
        order = np.argsort(xr)  # the row may run either way relative to the robot
        y = np.interp(SYNTH_WINDOW_X_M, xr[order], yr[order])
        slope, intercept = np.polyfit(SYNTH_WINDOW_X_M, y, 1)
        return RowGuidance(float(intercept + self.bias_m + self.rng.normal(0, self.lateral_sigma_m)),
                           float(math.atan(slope) + self.rng.normal(0, self.heading_sigma_rad)), conf)


@dataclass
class Trace:
    t: list = field(default_factory=list)
    pose: list = field(default_factory=list)
    mode: list = field(default_factory=list)
    row_id: list = field(default_factory=list)
    cmd: list = field(default_factory=list)

    def xy(self) -> np.ndarray:
        return np.array([[p.x_m, p.y_m] for p in self.pose])


def run(legs_lines: list[np.ndarray], *, speed_mps: float, headland_m: float = 3.0, start: Pose2D | None = None,
        yaw_scale: float = 1.0, delay_s: float = 0.05, seed: int = 0, vision: SynthVision | None = None,
        rows: list[np.ndarray] | None = None, params: ControlParams = KINEMATIC_PARAMS, max_time_s: float = 200.0,
        odom_offset: tuple[float, float, float] = (0.0, 0.0, 0.0), dispatched: bool = False,
        turn_zone_m: float | None = None, on_tick=None, side_drift_mps: float = 0.0) -> tuple[Trace, OnboardLoop]:
    """Drive the mission's legs (given in driving order) until done or max_time_s; returns every loop tick.
    dispatched: on_tick(loop, t) is called before each loop step (to release rows, as a fleet harness does).
    side_drift_mps: the body slides to its left at this speed while it drives (a side slope, wheels held by furrows);
    odometry does not see it."""
    legs = tuple(RowLeg(row_id=i, centerline=l) for i, l in enumerate(legs_lines))
    mission = Mission("r1", legs, speed_mps=speed_mps, headland_width_m=headland_m)
    if start is None:
        d = legs_lines[0][1] - legs_lines[0][0]
        start = Pose2D(*legs_lines[0][0], math.atan2(d[1], d[0]))
    vision = vision or SynthVision(rows or legs_lines, np.random.default_rng(seed))
    # Odometry = truth seen through a fixed frame error (dx, dy, dyaw), standing for accumulated drift.
    ox, oy, oyaw = odom_offset

    def odom(p: Pose2D) -> Pose2D:
        c, s = math.cos(oyaw), math.sin(oyaw)
        return Pose2D(c * p.x_m - s * p.y_m + ox, s * p.x_m + c * p.y_m + oy, p.yaw_rad + oyaw)

    loop = OnboardLoop(mission, CameraModel(), odom(start), params=params, guidance_fn=vision, dispatched=dispatched,
                       turn_zone_m=turn_zone_m)
    x, y, yaw = start.x_m, start.y_m, start.yaw_rad
    pending: deque = deque()
    applied = (0.0, 0.0)
    frame = None
    trace = Trace()
    n_ctl = int(round(1.0 / (params.rate_hz * SIM_DT_S)))
    n_cam = 1.0 / (CAMERA_FPS * SIM_DT_S)
    next_cam = 0.0
    for i in range(int(max_time_s / SIM_DT_S)):
        t = round(i * SIM_DT_S, 6)
        pose = Pose2D(x, y, yaw)
        if i >= next_cam - 1e-9:
            frame = Frame(rgb=np.zeros((1, 1, 3), np.uint8), stamp_s=t)
            vision.poses[t] = pose
            next_cam += n_cam
        if i % n_ctl == 0:
            if on_tick is not None:
                on_tick(loop, t)
            cmd = loop.step(t, frame, odom(pose))
            trace.t.append(t); trace.pose.append(pose); trace.mode.append(cmd.mode)
            trace.row_id.append(cmd.row_id); trace.cmd.append(cmd)
            pending.append((t + delay_s, (cmd.speed_mps, cmd.yaw_rate_radps)))
            if loop.done:
                break
        while pending and pending[0][0] <= t + 1e-9:
            applied = pending.popleft()[1]
        v, w = applied[0], applied[1] * yaw_scale
        drift = side_drift_mps if v != 0.0 else 0.0
        x += (v * math.cos(yaw) - drift * math.sin(yaw)) * SIM_DT_S
        y += (v * math.sin(yaw) + drift * math.cos(yaw)) * SIM_DT_S
        yaw += w * SIM_DT_S
    return trace, loop


def cross_track(trace: Trace, line: np.ndarray, *, row_id: int, skip_m: float = 0.0) -> np.ndarray:
    """Signed distance of the true centre from the row line, on ticks in mode "row" on that row, between skip_m
    from its start and its end."""
    path = Path.from_polyline(line)
    out = []
    for pose, mode, rid in zip(trace.pose, trace.mode, trace.row_id):
        if mode != "row" or rid != row_id:
            continue
        f = path.project((pose.x_m, pose.y_m))
        if skip_m <= f.s_m <= path.end_s_m:
            out.append(f.offset_m)
    return np.array(out)
