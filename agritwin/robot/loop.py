"""The on-board loop: at rate_hz it takes the latest frame and the odometry pose and returns a drive command.

Modes: "row" → (row end) "exit" → "turn" → "row" on the next leg … → "done"; "lost" stops the robot inside a row.

Where the lateral and heading errors on a row come from. Odometry places the robot against the mission's
centre-line; vision says where the row really is. Each new frame gives a correction = guidance − what the guidance
would be if odometry and map were exact (`expected_guidance`, evaluated at the odometry pose of the frame's
timestamp, so the camera's and the loop's latency are taken out by odometry). The law steers on
odometry-vs-map errors plus that correction, smoothed over frames. While vision is good the correction follows it
frame by frame, so the robot goes where vision says (a vision bug shows up as a robot off its row, it is not
masked); when vision is lost (a gap, low confidence, or a guidance that jumps more than the gate, e.g. to a
neighbour row) the last correction is held and the robot keeps to the map by odometry — for at most max_blind_m,
then it stops in mode "lost" until vision returns. The last stretch of a row (end_window_m) is exempt: the crop is
expected to leave the camera's view there.

End of row: odometry progress reaching the leg's length, confirmed by end_lost_frames frames without crop; if vision
still sees crop the row is followed up to max_overrun_m further. The robot then drives exit_clearance_m straight
on (mode "exit", wheels clearing the last plants) and plans the headland turn from there to entry_approach_m before
the next leg's start, inside headland_width_m − robot_half_length_m of the row end; the turn is tracked on
odometry with the same law. The correction is reset at each new leg: it belongs to one row.

Fleet (dispatched) robots park while they wait: past the exit point they drive on along the row's line (mode
"park") to a spot park_m beyond the mapped row end, chosen by the fleet harness at release, and wait there. On the
next release they reverse (mode "unpark") to the exit point and turn from there. Parked robots stand deeper in the
headland than any turn reaches (turn_zone_m caps how far beyond the row end a turn may go), so a robot that waits, is
done, or has broken down does not block its neighbours' row ends: a robot is wider than the row spacing. A waiting
robot can also be moved along its row's line to another spot (`shift`, mode "shift"), back into the row it has just
done included, to make way for a neighbour; from inside the row it drives forward to the exit point to turn.

The loop holds the state and sequences the modes (robot/modes.py); the jobs are apart: the vision correction in
robot/vision_correction.py, driving the headland turns in robot/turn_follow.py (their shape: robot/turns.py), the
moves along a finished row's line in robot/parking.py.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Callable, Optional, Union

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.model.angles import wrap_angle
from agritwin.robot import parking
from agritwin.robot.control import Command, ControlParams, tracking_yaw_rate
from agritwin.robot.mission import Mission, MissionError, RowLeg
from agritwin.robot.modes import LINE_MOVES
from agritwin.robot.path import Path, PathPoint
from agritwin.robot.turn_follow import aim_short, turn_budget_m, turn_command, turn_entry_speed
from agritwin.robot.turns import TurnParams, TurnPlan, plan_turn
from agritwin.robot.vision import GuidanceFn, camera_guidance, expected_guidance, view_window_x
from agritwin.robot.vision_correction import VisionCorrection
from agritwin.types import Frame, Pose2D, RowGuidance

# A step's frame: the frame itself, or a function that reads the camera, called only if the step looks at a frame
# (in modes row and lost, which a turn's last tick enters too), so a waiting or turning robot reads none.
FrameArg = Union[Frame, None, Callable[[], Optional[Frame]]]
# Modes in which the loop looks at camera frames.
VISION_MODES = ("row", "lost")

# Odometry kept to place late frames: two seconds is far more than any camera latency.
_HISTORY_S = 2.0
# Behind the last progress, the projection looks back this far (the robot never reverses on a path).
_PROJECTION_BACK_M = 0.3


class OnboardLoop:
    def __init__(self, mission: Mission, camera: CameraModel, start_pose: Pose2D, *,
                 params: ControlParams = ControlParams(), guidance_fn: GuidanceFn = camera_guidance,
                 dispatched: bool = False, turn_zone_m: float | None = None):
        """dispatched: rows are released one at a time from outside (the fleet's central unit, through the robot's
        link agent): the robot waits (mode "wait") at its start and at each row end until `release()`.
        turn_zone_m: headland turns reach at most this far beyond the mapped row end (None: the whole headland)."""
        self.mission = mission
        self._legs = list(mission.legs)
        self.dispatched = dispatched
        self.turn_zone_m = turn_zone_m
        self._park_m: float | None = None
        self._turn_slip_xy = np.zeros(2)
        self.camera = camera
        self.params = params
        self._guidance_fn = guidance_fn
        self._paths = [Path.from_polyline(leg.centerline, extend_m=params.leg_extension_m) for leg in mission.legs]
        self._lengths = [leg.length_m for leg in mission.legs]
        self._window_x = view_window_x(camera)
        self._turn_params = TurnParams(turn_radius_m=params.turn_radius_m, min_turn_radius_m=params.min_turn_radius_m,
                                       tight_turn_radius_m=params.tight_turn_radius_m, step_m=params.turn_path_step_m,
                                       antiparallel_tolerance_rad=params.antiparallel_tolerance_rad)
        self._history: deque[tuple[float, Pose2D]] = deque(maxlen=max(2, int(math.ceil(_HISTORY_S * params.rate_hz))))
        self._leg = 0
        self._mode = "wait" if dispatched else "row"
        self._turn: TurnPlan | None = None
        self._turn_s = 0.0
        self._s_end = 0.0
        self._last_stamp: float | None = None
        self.turn_plans: list[TurnPlan] = []
        self.legs_completed = 0
        # Fail now, not in the headland: every turn of the mission must fit from its nominal exit point.
        for k in range(len(self._paths) - 1):
            self._plan_turn_after(k, self._lengths[k] + params.exit_clearance_m)
        self._s = self._paths[0].project((start_pose.x_m, start_pose.y_m)).s_m
        # Rigid correction applied to odometry (rotation, translation): re-anchored on the row at each row end, so
        # the headland turn and the next row start from where vision says the robot is, not from drifted odometry.
        self._corr_rad, self._corr_xy = 0.0, np.zeros(2)
        self._vision = VisionCorrection(params, self._window_x, start_s_m=self._s)
        self._lateral_integral_ms = 0.0  # ∫ lateral error dt over this row while vision steers (ControlParams)

    @property
    def done(self) -> bool:
        return self._mode == "done"

    @property
    def mode(self) -> str:
        return self._mode

    @property
    def leg_index(self) -> int:
        return self._leg

    @property
    def vision_correction(self) -> tuple[float, float]:
        """The current correction vision makes to odometry + map: (lateral m, heading rad)."""
        return (self._vision.bias_m, self._vision.bias_rad)

    def _corrected(self, odom: Pose2D) -> Pose2D:
        c, s_ = math.cos(self._corr_rad), math.sin(self._corr_rad)
        x = c * odom.x_m - s_ * odom.y_m + self._corr_xy[0]
        y = s_ * odom.x_m + c * odom.y_m + self._corr_xy[1]
        return Pose2D(x, y, wrap_angle(odom.yaw_rad + self._corr_rad))

    def _reanchor(self, odom: Pose2D, pose: Pose2D, foot: PathPoint) -> None:
        """Fold the row's vision correction into the odometry correction: the robot is really `lateral` further
        right of the row than odometry placed it (VisionCorrection.reanchor)."""
        lateral = self._vision.reanchor(self._lengths[self._leg])
        if lateral is None:
            return
        normal = np.array([-math.sin(foot.heading_rad), math.cos(foot.heading_rad)])
        target = np.array([pose.x_m, pose.y_m]) - lateral * normal
        # Heading is left to odometry: over the short stretch vision sees, its heading correction mixes in the
        # row's curvature and is far noisier than the wheels' heading.
        c, s_ = math.cos(self._corr_rad), math.sin(self._corr_rad)
        self._corr_xy = target - np.array([c * odom.x_m - s_ * odom.y_m, s_ * odom.x_m + c * odom.y_m])
        self._history.clear()

    def step(self, t_s: float, frame: FrameArg, odom_pose: Pose2D) -> Command:
        p = self.params
        raw_odom = odom_pose
        odom_pose = self._corrected(odom_pose)
        self._history.append((t_s, odom_pose))
        xy = (odom_pose.x_m, odom_pose.y_m)
        if self._mode == "done":
            return Command(speed_mps=0.0, yaw_rate_radps=0.0, mode="done")
        if self._mode == "wait":
            return Command(speed_mps=0.0, yaw_rate_radps=0.0, mode="wait", leg_index=self._leg)
        if self._mode in LINE_MOVES:
            return self._park_step(odom_pose)
        if self._mode == "turn":
            cmd = self._turn_step(odom_pose)
            if cmd is not None:
                return cmd
            odom_pose = self._corrected(raw_odom)  # the turn's end moved odometry on
            xy = (odom_pose.x_m, odom_pose.y_m)
        path = self._paths[self._leg]
        foot = path.project(xy, s_hint_m=self._s, window_back_m=_PROJECTION_BACK_M,
                            window_ahead_m=p.projection_window_m)
        prev_s, self._s = self._s, foot.s_m
        guidance = None
        if self._mode in VISION_MODES and callable(frame):
            frame = frame()
        if self._mode in VISION_MODES and frame is not None and frame.stamp_s != self._last_stamp:
            self._last_stamp = frame.stamp_s
            seen_from = self._frame_view(frame.stamp_s)
            _, foot_f, expected = seen_from
            guidance = self._guidance_fn(frame, self.camera, prior=self._vision.prior(expected))
            self._vision.update(guidance, foot_f.s_m, expected, row_length_m=self._lengths[self._leg])
        vision = self._vision
        length = self._lengths[self._leg]
        blind_m = self._s - vision.last_good_s
        if self._mode == "row":
            near_end = self._s >= length - p.end_window_m
            if near_end and vision.s_end_seen is not None:
                # The camera saw where the crop ends: that places the row end, not odometry, which slips in turns.
                if self._s >= vision.s_end_seen:
                    self._mode = "exit"
                    self._s_end = vision.s_end_seen
            elif self._s >= length and (vision.lost_frames >= p.end_lost_frames or self._s >= length + p.max_overrun_m):
                # Crop already gone on reaching the mapped end: the row ends there; else where vision lost it.
                self._mode = "exit"
                self._s_end = length if prev_s < length else self._s
            if self._mode == "row" and self._s >= length + p.max_overrun_m:
                self._mode = "exit"
                self._s_end = self._s
            elif self._s < length - p.end_window_m and blind_m > p.max_blind_m:
                self._mode = "lost"
        elif self._mode == "lost" and vision.lost_frames == 0:
            self._mode = "row"
        if self._mode == "exit" and self._s >= self._s_end + p.exit_clearance_m:
            self._reanchor(raw_odom, odom_pose, foot)
            self._history.append((t_s, self._corrected(raw_odom)))
            self.legs_completed = self._leg + 1
            if self.dispatched:
                self._mode = "park" if self._park_target_m() > self._s else "wait"
                return Command(speed_mps=0.0, yaw_rate_radps=0.0, mode=self._mode, guidance=guidance,
                               leg_index=self._leg)
            if self._leg == len(self._paths) - 1:
                self._mode = "done"
                return Command(speed_mps=0.0, yaw_rate_radps=0.0, mode="done", guidance=guidance)
            odom_pose = self._corrected(raw_odom)
            self._start_turn()
            return self._turn_step(odom_pose) or self.step(t_s, frame, raw_odom)
        return self._row_command(odom_pose, foot, guidance)

    # --- dispatch (fleet) --------------------------------------------------------------------------------------

    @property
    def waiting(self) -> bool:
        return self._mode == "wait"

    def release(self, leg: RowLeg, *, park_m: float | None = None) -> None:
        """Go on with `leg` (driven in its centre-line's direction): the first row from the start, or the next one
        after the row just finished, through a headland turn (reversing out of the parking spot first).
        park_m: at the end of `leg`, wait that far beyond its mapped end (None: at the exit point)."""
        if self._mode != "wait":
            raise MissionError(f"robot {self.mission.robot_id}: release while {self._mode}")
        if self.legs_completed == 0:
            if leg.row_id != self._legs[0].row_id:
                raise MissionError(f"robot {self.mission.robot_id}: starts at row {self._legs[0].row_id}, "
                                   f"released row {leg.row_id}")
            self._park_m = park_m
            self._mode = "row"
            return
        del self._legs[self._leg + 1:], self._paths[self._leg + 1:], self._lengths[self._leg + 1:]
        self._legs.append(leg)
        self._paths.append(Path.from_polyline(leg.centerline, extend_m=self.params.leg_extension_m))
        self._lengths.append(leg.length_m)
        self._park_m = park_m
        if abs(self._s - self._exit_s()) > self.params.turn_end_tolerance_m:
            self._mode = "unpark"
        else:
            self._start_turn()

    def shift(self, spot_m: float) -> None:
        """While waiting after a row: move along its line to wait spot_m beyond the row end where the camera saw it
        (negative: back inside the row just done, which the robot straddles as it did driving it)."""
        if self._mode != "wait" or self.legs_completed == 0:
            raise MissionError(f"robot {self.mission.robot_id}: shift while {self._mode}"
                               + (" at its start" if self.legs_completed == 0 else ""))
        self._park_m = spot_m
        self._mode = "shift"

    def _exit_s(self) -> float:
        return self._s_end + self.params.exit_clearance_m

    def _park_target_m(self) -> float:
        return parking.park_target_m(self._s_end, self._park_m, exit_clearance_m=self.params.exit_clearance_m)

    def _park_step(self, pose: Pose2D) -> Command:
        """Straight along the row's line (robot/parking.py): forward to the parking spot ("park"), back to the exit
        point ("unpark", then the headland turn), or to another spot ("shift"), keeping the row's direction as
        vision saw it over the row's last metres (the median heading correction of the re-anchoring frames)."""
        p = self.params
        path = self._paths[self._leg]
        foot = path.project((pose.x_m, pose.y_m), s_hint_m=self._s, window_back_m=p.projection_window_m,
                            window_ahead_m=p.projection_window_m)
        self._s = foot.s_m
        heading = wrap_angle(foot.heading_rad - pose.yaw_rad + self._vision.row_heading_bias_rad)
        target = self._exit_s() if self._mode == "unpark" else self._park_target_m()
        if parking.arrived(self._mode, self._s, target, tolerance_m=p.turn_end_tolerance_m):
            if self._mode == "unpark":
                self._start_turn()
                return self._turn_step(pose) or Command(speed_mps=0.0, yaw_rate_radps=0.0, mode="turn",
                                                        steer_source="odometry", leg_index=self._leg)
            self._mode = "wait"
            return Command(speed_mps=0.0, yaw_rate_radps=0.0, mode="wait", leg_index=self._leg)
        return parking.line_command(self._mode, self._s, target, heading, mission_speed_mps=self.mission.speed_mps,
                                    leg_index=self._leg, params=p)

    def preview_turn(self, leg: RowLeg) -> TurnPlan:
        """The headland turn `release(leg)` would drive now (field frame, on the loop's corrected odometry), without
        committing to it: a fleet harness checks the path is clear before it releases the row."""
        if self._mode != "wait" or self.legs_completed == 0:
            raise MissionError(f"robot {self.mission.robot_id}: no headland turn to preview while {self._mode}")
        p = self.params
        start = self._paths[self._leg].pose(self._s_end + p.exit_clearance_m)
        goal = Path.from_polyline(leg.centerline, extend_m=p.leg_extension_m).pose(-p.entry_approach_m)
        overrun = self._s_end + p.exit_clearance_m - self._lengths[self._leg]
        budget = self._turn_budget_m(overrun)
        try:
            return plan_turn(start, aim_short(start, goal, p)[0], max_forward_m=budget, params=self._turn_params)
        except MissionError as exc:
            raise MissionError(f"robot {self.mission.robot_id}: turn from row {self._legs[self._leg].row_id} to row "
                               f"{leg.row_id}: {exc}") from exc

    @property
    def pose_estimate(self) -> Pose2D | None:
        """Where the robot believes it is (odometry with the row-end corrections) at its last step; None before."""
        return self._history[-1][1] if self._history else None

    def finish(self) -> None:
        """Nothing more to do: stop for good."""
        self._mode = "done"

    def _start_turn(self) -> None:
        # Planned from the nominal exit point, not from where this tick found the robot (up to one tick's travel
        # further): the headland budget then does not depend on the loop's timing.
        self._turn = self._plan_turn_after(self._leg, self._s_end + self.params.exit_clearance_m)
        self._turn_s = 0.0
        self._mode = "turn"

    # --- rows -------------------------------------------------------------------------------------------------

    def _row_command(self, pose: Pose2D, foot: PathPoint, guidance: RowGuidance | None) -> Command:
        p = self.params
        row_id = self._legs[self._leg].row_id
        vision = self._vision
        lateral = -foot.offset_m + vision.bias_m
        heading = wrap_angle(foot.heading_rad - pose.yaw_rad) + vision.bias_rad
        source = "vision" if vision.valid and vision.lost_frames == 0 else "odometry"
        if self._mode == "lost":
            return Command(speed_mps=0.0, yaw_rate_radps=0.0, mode="lost", row_id=row_id, guidance=guidance,
                           leg_index=self._leg, progress_m=self._s, lateral_m=lateral, heading_rad=heading)
        v = self.mission.speed_mps
        if self._mode == "exit":
            # Arrive at the turn at the speed it will be driven, so the first arc is not overshot.
            v = min(v, turn_entry_speed(self.turn_plans, self._leg, p))
        kappa = self._paths[self._leg].curvature(self._s + v * p.curvature_preview_s)
        steer_lateral = lateral
        if p.row_integral_time_s > 0:
            if self._mode == "row" and source == "vision":
                # Integrated only on what vision measures: on odometry alone the error is unknown, not zero.
                bound = p.row_integral_limit_m * p.row_integral_time_s
                self._lateral_integral_ms = min(max(self._lateral_integral_ms + lateral / p.rate_hz, -bound), bound)
            steer_lateral = lateral + self._lateral_integral_ms / p.row_integral_time_s
        yaw_rate = tracking_yaw_rate(steer_lateral, heading, curvature_1pm=kappa, speed_mps=v, gains=p.row_gains)
        return Command(speed_mps=v, yaw_rate_radps=yaw_rate, mode=self._mode, row_id=row_id, guidance=guidance,
                       steer_source=source, leg_index=self._leg, progress_m=self._s, lateral_m=lateral,
                       heading_rad=heading)

    def _frame_view(self, stamp_s: float):
        """Where odometry had the robot when the frame was taken, its foot on the row's path, and the guidance
        odometry + map predict from there."""
        p = self.params
        pose_f = self._pose_at(stamp_s)
        path = self._paths[self._leg]
        foot_f = path.project((pose_f.x_m, pose_f.y_m), s_hint_m=self._s, window_back_m=p.projection_window_m,
                              window_ahead_m=p.projection_window_m)
        return pose_f, foot_f, expected_guidance(path, pose_f, foot_f.s_m, self._window_x)

    def _pose_at(self, t_s: float) -> Pose2D:
        """Odometry pose at t_s, interpolated in the history (clamped to its ends)."""
        hist = self._history
        if t_s >= hist[-1][0]:
            return hist[-1][1]
        if t_s <= hist[0][0]:
            return hist[0][1]
        for (t0, a), (t1, b) in zip(list(hist)[:-1], list(hist)[1:]):
            if t0 <= t_s <= t1:
                w = (t_s - t0) / (t1 - t0) if t1 > t0 else 1.0
                return Pose2D(a.x_m + w * (b.x_m - a.x_m), a.y_m + w * (b.y_m - a.y_m),
                              a.yaw_rad + w * wrap_angle(b.yaw_rad - a.yaw_rad))
        return hist[-1][1]

    # --- headland turns ---------------------------------------------------------------------------------------

    def _plan_turn_after(self, leg: int, s_m: float) -> TurnPlan:
        p = self.params
        start = self._paths[leg].pose(s_m)
        goal, self._turn_slip_xy = aim_short(start, self._paths[leg + 1].pose(-p.entry_approach_m), p)
        overrun = s_m - self._lengths[leg]
        budget = self._turn_budget_m(overrun)
        try:
            plan = plan_turn(start, goal, max_forward_m=budget, params=self._turn_params)
        except MissionError as exc:
            raise MissionError(f"robot {self.mission.robot_id}: turn from row {self._legs[leg].row_id} to row "
                               f"{self._legs[leg + 1].row_id}: {exc}") from exc
        if len(self.turn_plans) <= leg:
            self.turn_plans.append(plan)
        else:
            self.turn_plans[leg] = plan
        return plan

    def _turn_budget_m(self, overrun_m: float) -> float:
        return turn_budget_m(overrun_m, headland_width_m=self.mission.headland_width_m, turn_zone_m=self.turn_zone_m,
                             params=self.params)

    def _turn_step(self, pose: Pose2D) -> Command | None:
        """Track the turn path; at its end switch to the next leg and return None (the row branch takes over)."""
        p = self.params
        path = self._turn.path
        foot = path.project((pose.x_m, pose.y_m), s_hint_m=self._turn_s, window_back_m=_PROJECTION_BACK_M,
                            window_ahead_m=p.projection_window_m / 4)
        self._turn_s = foot.s_m
        if self._turn_s >= path.end_s_m - p.turn_end_tolerance_m:
            # The robot slid outwards by about what the turn aimed short: odometry is moved on by as much.
            self._corr_xy = self._corr_xy + self._turn_slip_xy
            pose = Pose2D(pose.x_m + self._turn_slip_xy[0], pose.y_m + self._turn_slip_xy[1], pose.yaw_rad)
            dx, dy = self._turn_slip_xy
            self._history = deque(((t, Pose2D(h.x_m + dx, h.y_m + dy, h.yaw_rad)) for t, h in self._history),
                                  maxlen=self._history.maxlen)
            self._leg += 1
            self._mode = "row"
            self._s = self._paths[self._leg].project((pose.x_m, pose.y_m), s_hint_m=-p.entry_approach_m,
                                                     window_back_m=p.projection_window_m,
                                                     window_ahead_m=p.projection_window_m).s_m
            self._vision.reset(self._s)
            self._lateral_integral_ms = 0.0
            self._last_stamp = None
            return None
        return turn_command(path, self._turn_s, pose, foot.offset_m, foot.heading_rad,
                            mission_speed_mps=self.mission.speed_mps, leg_index=self._leg, params=p)
