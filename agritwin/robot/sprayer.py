"""Spot spraying on board: the nozzle boom's model and the scheduler that opens the right valve over each weed.

The boom carries spray sections across the robot, each a nozzle with one valve per herbicide tank (so a weed
gets the broad-leaf or the grass herbicide from the nozzle above it). One nozzle on the robot's centre line
would put herbicide on the crop row at every weed, so the default boom leaves the row strip dry: the sections on
each side cover the inter-row half the robot straddles, and the next row's pass covers the other half.

Section width decides the herbicide saved: a weed opens every section its disc (plus margin) touches, so with
9.75 cm sections a 9 cm weed sprays 10–20 cm of width. The default boom has five 3.9 cm sections per side (ten
sections × two tanks = 20 valves of the board's 32-bit mask), narrow-angle nozzles each spraying a 3.9 × 3 cm
patch — the nozzle pitch of commercial spot sprayers is a few centimetres. `symmetric_boom` lays out other
section counts.

Times: a `SprayCommand` holds the instants the valve is *commanded* open and closed; the nozzle really sprays
from open_s + open_latency_s to close_s + close_latency_s (`physical_interval`). The scheduler plans the physical
interval the weed needs and moves the commands earlier by the latencies. Pure Python/numpy, no PyBullet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Iterable

import numpy as np

from agritwin.hal.protocol import SPRAY_VALVES
from agritwin.types import Pose2D

if TYPE_CHECKING:
    from agritwin.robot.weed_tracker import WeedTracker

SECONDS_PER_MINUTE = 60.0
# The board's SPRAY frame carries a 32-bit valve mask (docs/arduino-protocol.md, version 2).
MAX_VALVES = SPRAY_VALVES


def symmetric_boom(*, inner_edge_m: float, outer_edge_m: float,
                   sections_per_side: int) -> tuple[tuple[float, ...], float]:
    """(section_lateral_m, footprint_width_m) of a boom whose equal sections tile inner_edge_m..outer_edge_m on
    each side of the robot (right side first, outermost first, as the valves are numbered)."""
    if not 0 <= inner_edge_m < outer_edge_m or sections_per_side < 1:
        raise ValueError(f"a boom needs 0 <= inner edge < outer edge and >= 1 section per side, got "
                         f"{inner_edge_m}..{outer_edge_m} m with {sections_per_side}")
    width = (outer_edge_m - inner_edge_m) / sections_per_side
    left = tuple(inner_edge_m + width * (i + 0.5) for i in range(sections_per_side))
    return tuple(-y for y in reversed(left)) + left, width


# The default boom: the inter-row half each side (0.18..0.375 m of the 0.75 m rows), five sections per side.
DEFAULT_SECTIONS, DEFAULT_SECTION_WIDTH_M = symmetric_boom(inner_edge_m=0.18, outer_edge_m=0.375, sections_per_side=5)


@dataclass(frozen=True)
class NozzleParams:
    """forward_m/height_m: the boom on the robot (robot frame, as in AgribotGeometry); section_lateral_m: the
    centre of each section's footprint (left positive); footprint_width_m × footprint_length_m: one nozzle's
    sprayed rectangle on the ground (across × along the track); flow_lpm: one open valve's flow (0.16 l/min on
    3.9 cm keeps the litres per sprayed square metre of the former 0.4 l/min on 9.75 cm sections);
    latencies: command → spray starts / stops. tanks: the herbicides, one valve per tank on every section."""

    forward_m: float = 0.28
    height_m: float = 0.35
    section_lateral_m: tuple[float, ...] = DEFAULT_SECTIONS
    footprint_width_m: float = DEFAULT_SECTION_WIDTH_M
    footprint_length_m: float = 0.03
    flow_lpm: float = 0.16
    open_latency_s: float = 0.03
    close_latency_s: float = 0.02
    tanks: tuple[str, ...] = ("broad", "narrow")

    def __post_init__(self) -> None:
        if not self.section_lateral_m or not self.tanks:
            raise ValueError("a nozzle boom needs at least one section and one tank")
        if len(self.section_lateral_m) * len(self.tanks) > MAX_VALVES:
            raise ValueError(f"{len(self.section_lateral_m)} sections × {len(self.tanks)} tanks need more than "
                             f"the {MAX_VALVES} valves a spray command can address")
        for name in ("footprint_width_m", "footprint_length_m", "flow_lpm"):
            if not getattr(self, name) > 0:
                raise ValueError(f"nozzle {name} must be > 0, got {getattr(self, name)}")
        if self.open_latency_s < 0 or self.close_latency_s < 0:
            raise ValueError("nozzle valve latencies must be >= 0 s")

    def valve(self, section: int, tank: str) -> int:
        """Valve index (bit of the HAL's valve mask) of one section's valve for one tank."""
        if tank not in self.tanks:
            raise ValueError(f"unknown tank {tank!r}; tanks are {', '.join(self.tanks)}")
        return section * len(self.tanks) + self.tanks.index(tank)

    def footprints(self) -> np.ndarray:
        """S×4 robot-frame rectangles (x0, x1, y0, y1) of the sections' sprayed ground."""
        x0, x1 = self.forward_m - self.footprint_length_m / 2, self.forward_m + self.footprint_length_m / 2
        y = np.asarray(self.section_lateral_m, dtype=float)
        w = self.footprint_width_m / 2
        return np.stack([np.full_like(y, x0), np.full_like(y, x1), y - w, y + w], axis=1)

    def litres(self, duration_s: float) -> float:
        return self.flow_lpm * max(duration_s, 0.0) / SECONDS_PER_MINUTE


@dataclass(frozen=True)
class SprayCommand:
    """Open valve `valve` (section, tank) at open_s and close it at close_s (command times, seconds)."""

    valve: int
    section: int
    tank: str
    open_s: float
    close_s: float

    @property
    def valve_mask(self) -> int:
        return 1 << self.valve

    @property
    def duration_s(self) -> float:
        return self.close_s - self.open_s

    def physical_interval(self, nozzle: NozzleParams) -> tuple[float, float]:
        """When the nozzle really sprays."""
        return self.open_s + nozzle.open_latency_s, self.close_s + nozzle.close_latency_s


@dataclass(frozen=True)
class SprayInterval:
    """One logged spray: physical start/end, the section's ground footprint (robot frame, x0 x1 y0 y1) and the
    robot pose (as the robot believed it) at the planned start; litres drawn from the tank."""

    section: int
    tank: str
    start_s: float
    end_s: float
    footprint_robot: tuple[float, float, float, float]
    pose_at_start: Pose2D
    litres: float


@dataclass(frozen=True)
class ScheduleParams:
    """margin_m: sprayed beyond the weed's estimated radius before and after it along the track (track, odometry
    and timing error; 1.5 cm ≈ 1 σ of the tracks' along-track error on rendered frames); lateral_margin_m: the same
    across the track, kept small because the sections quantise it anyway (a margin there opens a whole 3.9 cm
    section for a few millimetres of leaf);
    row_clearance_m: no footprint edge closer than this to the crop row line (the crop's canopy); commit_horizon_s:
    a weed's valve commands are issued once its command-open time is this close, so later frames refine its track
    first (must exceed the scheduler's call period); min_gap_s: shorter closes between two sprays of one valve
    are bridged (a valve cannot cycle faster, and the tail of one fan meets the next). Weeds whose centre lies
    more than band_tolerance_m beyond every section that may spray (in the crop strip, beyond the boom) are left
    alone: the boom cannot cover them; the tolerance keeps a weed just inside the band whose estimate came out
    just outside it (the across-track error of a track, ~1 cm rms, more for plants merged into one blob)."""

    margin_m: float = 0.015
    lateral_margin_m: float = 0.005
    row_clearance_m: float = 0.13
    commit_horizon_s: float = 0.2
    min_gap_s: float = 0.05
    band_tolerance_m: float = 0.01


def to_robot_frame(xy: np.ndarray, pose: Pose2D) -> np.ndarray:
    """N×2 field points in the robot frame of `pose` (x forward, y left)."""
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    d = np.atleast_2d(np.asarray(xy, dtype=float)) - np.array([pose.x_m, pose.y_m])
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


@dataclass
class SpotSprayer:
    """Stateful scheduler: call `schedule` every control step with the confirmed weed tracks. It keeps the tank
    levels it has committed (flow × open time), stops using a tank once it is empty and reports it in `events`."""

    nozzle: NozzleParams
    params: ScheduleParams
    tank_levels_l: dict[str, float]
    log: list[SprayInterval] = field(default_factory=list)
    events: list[tuple[float, str]] = field(default_factory=list)
    _done: set = field(default_factory=set)
    _last_close: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = set(self.nozzle.tanks) - set(self.tank_levels_l)
        if missing:
            raise ValueError(f"no level given for tank(s) {', '.join(sorted(missing))}")
        self.tank_levels_l = {k: float(v) for k, v in self.tank_levels_l.items()}

    def is_empty(self, tank: str) -> bool:
        return self.tank_levels_l[tank] <= 0.0

    def schedule(self, tracks: Iterable, *, t_s: float, pose: Pose2D, speed_mps: float,
                 row_offset_m: float = 0.0) -> list[SprayCommand]:
        """Commands to issue now for the tracks (objects with id, xy, radius_m and kinds: the herbicides it needs)
        whose spray is due within the commit horizon. row_offset_m: the crop row line's lateral position in the
        robot frame."""
        if speed_mps <= 0:
            return []
        n, p = self.nozzle, self.params
        fp = n.footprints()
        commands = []
        for tr in tracks:
            if tr.id in self._done:
                continue
            tanks = [k for k in tr.kinds if k in n.tanks]
            if not tanks:
                continue
            x, y = to_robot_frame(np.asarray(tr.xy), pose)[0]
            reach = tr.radius_m + p.margin_m
            sections = self._sections_for(y, tr.radius_m + p.lateral_margin_m, row_offset_m, fp)
            tol = p.band_tolerance_m
            if not any(fp[k, 2] - tol <= y <= fp[k, 3] + tol for k in sections):
                continue
            # The weed's rear edge meets the footprint's front edge first; its front edge leaves the back edge last.
            start = t_s + (x - reach - fp[0, 1]) / speed_mps
            end = t_s + (x + reach - fp[0, 0]) / speed_mps
            if end < t_s:
                self._done.add(tr.id)  # already passed under the boom
                continue
            if start - n.open_latency_s > t_s + p.commit_horizon_s:
                continue
            self._done.add(tr.id)
            for tank in tanks:
                for s in sections:
                    cmd = self._command(s, tank, start, end, t_s=t_s, pose=pose)
                    if cmd is not None:
                        commands.append(cmd)
        return commands

    def _sections_for(self, y: float, reach: float, row_offset_m: float, fp: np.ndarray) -> list[int]:
        """Sections whose footprint overlaps the weed's lateral extent and keeps clear of the crop row."""
        out = []
        for s, (_, _, y0, y1) in enumerate(fp):
            if y1 <= y - reach or y0 >= y + reach:
                continue
            gap = max(y0 - row_offset_m, row_offset_m - y1, 0.0)
            if gap >= self.params.row_clearance_m:
                out.append(s)
        return out

    def _command(self, section: int, tank: str, start: float, end: float, *, t_s: float,
                 pose: Pose2D) -> SprayCommand | None:
        n = self.nozzle
        if self.is_empty(tank):
            return None
        valve = n.valve(section, tank)
        # A command cannot be issued in the past: a late weed gets what is left of its interval.
        open_cmd = max(start - n.open_latency_s, t_s)
        close_cmd = end - n.close_latency_s
        last = self._last_close.get(valve)
        continues = last is not None and open_cmd <= last + self.params.min_gap_s
        if continues:
            if close_cmd <= last:
                return None  # already inside a spray of this valve
            open_cmd = last  # the valve stays open: this command continues the previous one
        if close_cmd <= open_cmd:
            return None
        # Physical spray time added by this command (a continuation adds only its own extension).
        phys_start = last + n.close_latency_s if continues else open_cmd + n.open_latency_s
        phys_end = close_cmd + n.close_latency_s
        litres = n.litres(phys_end - phys_start)
        level = self.tank_levels_l[tank]
        if litres >= level:
            # Spray until the tank runs dry, then report it; the tank is never used again.
            phys_end = phys_start + level / n.flow_lpm * SECONDS_PER_MINUTE
            close_cmd = phys_end - n.close_latency_s
            litres = level
        self.tank_levels_l[tank] = level - litres
        self._last_close[valve] = close_cmd
        self._log(section, tank, phys_start, phys_end, litres, pose, continues=continues)
        if self.is_empty(tank):
            # Volumes are reserved when commands are issued, so the last drop leaves with the latest spray.
            self.events.append((max(i.end_s for i in self.log if i.tank == tank), f"tank {tank} empty"))
        return SprayCommand(valve, section, tank, open_cmd, close_cmd)

    def _log(self, section: int, tank: str, start: float, end: float, litres: float, pose: Pose2D, *,
             continues: bool) -> None:
        if continues:
            for i in range(len(self.log) - 1, -1, -1):
                prev = self.log[i]
                if prev.section == section and prev.tank == tank:
                    self.log[i] = SprayInterval(section, tank, prev.start_s, end, prev.footprint_robot,
                                                prev.pose_at_start, prev.litres + litres)
                    return
        fp = tuple(float(v) for v in self.nozzle.footprints()[section])
        self.log.append(SprayInterval(section, tank, start, end, fp, pose, litres))


@dataclass(frozen=True)
class RowOffsetParams:
    """The crop row's lateral position for the row clearance, from the frames' row guidance: offsets beyond
    limit_m are refused (the robot drives on the row within a few cm; 6–11 % of frames of weedy rows gave offsets
    beyond 0.1 m, up to 1.25 m — a neighbouring row or a weed patch — that shut one side's sections), and the
    estimate is the median of the last `window` accepted ones."""

    limit_m: float = 0.1
    window: int = 5


@dataclass
class RowOffsetFilter:
    params: RowOffsetParams = field(default_factory=RowOffsetParams)
    _recent: list = field(default_factory=list)

    def update(self, offset_m: float | None) -> float:
        """Feed one frame's offset (None: no row seen); returns the current estimate (0 before any)."""
        if offset_m is not None and abs(offset_m) <= self.params.limit_m:
            self._recent = (self._recent + [float(offset_m)])[-self.params.window:]
        return float(np.median(self._recent)) if self._recent else 0.0


@dataclass
class SprayController:
    """The on-board spraying chain for the runner: each control step, detect the weeds of the newest frame (off
    the detected crop rows), merge them into the tracks with the frame's pose, and schedule the valves.
    `step` returns the commands to issue (each at its own open_s); `sprayer.log`/`sprayer.events` keep the rest."""

    tracker: "WeedTracker"
    sprayer: SpotSprayer
    row_filter: RowOffsetFilter = field(default_factory=RowOffsetFilter)
    _last_frame_s: float = float("-inf")
    # The crop row's lateral position in the robot frame (row_filter's estimate).
    _row_offset_m: float = 0.0

    def step(self, t_s: float, frame_rgb, frame_pose: Pose2D, pose_now: Pose2D, speed_mps: float, *,
             frame_stamp_s: float | None = None, perception=None) -> list[SprayCommand]:
        """frame_rgb: the newest camera frame (None when there is none); frame_pose: the robot's pose (odometry or
        estimator) when it was taken; pose_now/speed_mps: now. A frame already consumed (same stamp) is skipped.
        perception: that frame's FramePerception, shared with the loop (None: made here)."""
        stamp = t_s if frame_stamp_s is None else frame_stamp_s
        if frame_rgb is not None and stamp > self._last_frame_s:
            self._last_frame_s = stamp
            if perception is None:
                from agritwin.robot.frame_perception import FramePerception
                from agritwin.types import Frame

                perception = FramePerception(Frame(rgb=frame_rgb, stamp_s=stamp), self.tracker.camera)
            guidance = perception.guidance()
            self._row_offset_m = self.row_filter.update(guidance.lateral_offset_m if guidance.confidence > 0 else None)
            self.tracker.update(perception.weeds(), frame_pose=frame_pose, t_s=stamp)
        self.tracker.prune(pose_now)
        return self.sprayer.schedule(self.tracker.confirmed(), t_s=t_s, pose=pose_now, speed_mps=speed_mps,
                                     row_offset_m=self._row_offset_m)
