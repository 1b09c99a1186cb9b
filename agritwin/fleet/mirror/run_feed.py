"""A simulated run as the mirror's robots: an observer of `run_scenario` that turns each control tick into the
messages a real robot would send (Telemetry, work reports, camera frames with the detected rows drawn).

Rates are in simulated time. What is reported is what the run records: the true pose (as a robot's GNSS would
give it), the row and the distance done along it (`RobotRecord.max_along`, the rule of `rows_completed` in
metrics.json), the tanks, each new spray (one event per sprayed shot), crop plants damaged. A robot that broke
down (fleet runs) stops talking, as a real one would. The simulated robot has no battery model: it reports 100 %.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Optional

import numpy as np

from agritwin.fleet.messages import SprayEvent, Telemetry, wire_mode
from agritwin.fleet.mirror.frames import FrameParams, rows_jpeg
from agritwin.fleet.mirror.protocol import CameraFrame, WorkReport
from agritwin.robot.sprayer import SECONDS_PER_MINUTE
from agritwin.model.trajectory import rows_done

if TYPE_CHECKING:
    from agritwin.runner.simrun import RunView

# The on-board loop's modes that the protocol names otherwise ("wait": at a row end, for the next row).
ON_ROW_MODES = ("row", "exit")
SIM_BATTERY_PCT = 100.0
# Control ticks are sums of float steps: a message due at a tick must not slip to the next one by rounding.
TICK_TOLERANCE_S = 1e-9
PCT = 100.0
# Trajectory sample columns (agritwin.runner.simrun.TRAJECTORY_COLUMNS).
_T, _X, _Y, _YAW, _MODE, _ROW = 0, 2, 3, 4, 10, 11


@dataclass(frozen=True)
class FeedParams:
    telemetry_rate_hz: float = 10.0
    work_rate_hz: float = 1.0
    frame_rate_hz: float = 1.0
    frame: FrameParams = FrameParams()


@dataclass
class _Robot:
    next_telemetry_s: float = 0.0
    next_work_s: float = 0.0
    next_frame_s: float = 0.0
    sprays_reported: int = 0
    initial_tanks_l: Optional[dict] = None
    blanket_l: float = 0.0
    last_t_s: Optional[float] = None
    frame_stamp_s: Optional[float] = None


@dataclass
class RunFeed:
    """Call as the run's observer: `run_scenario(..., observer=RunFeed(client))`."""

    client: object  # MirrorClient or anything with send(msg)
    params: FeedParams = FeedParams()
    source: str = "sim"
    _robots: dict = field(default_factory=dict)

    def __call__(self, t_s: float, view: RunView) -> None:
        lengths = {r.index: r.length_m for r in view.field.rows}
        for rid, rec in view.records.items():
            if not rec.samples or rec.samples[-1][_T] != round(t_s, 4):
                continue  # this robot did not step this tick (broken down)
            st = self._robots.setdefault(rid, _Robot())
            sample, harness = rec.samples[-1], view.harnesses[rid]
            if st.initial_tanks_l is None:
                st.initial_tanks_l = dict(harness.robot.tanks.levels_l())
            if harness.spray is not None and st.last_t_s is not None and sample[_MODE] in ON_ROW_MODES:
                nozzle = harness.spray.sprayer.nozzle
                st.blanket_l += (len(nozzle.section_lateral_m) * nozzle.flow_lpm * (t_s - st.last_t_s)
                                 / SECONDS_PER_MINUTE)
            st.last_t_s = t_s
            if t_s >= st.next_telemetry_s - TICK_TOLERANCE_S:
                st.next_telemetry_s = t_s + 1.0 / self.params.telemetry_rate_hz
                self.client.send(self._telemetry(rid, t_s, sample, rec, harness, lengths, st))
            if t_s >= st.next_work_s - TICK_TOLERANCE_S:
                st.next_work_s = t_s + 1.0 / self.params.work_rate_hz
                self.client.send(self._work(rid, t_s, rec, harness, view, st))
            frame = view.frames.get(rid)
            if frame is not None and frame.stamp_s != st.frame_stamp_s and t_s >= st.next_frame_s - TICK_TOLERANCE_S:
                st.next_frame_s = t_s + 1.0 / self.params.frame_rate_hz
                st.frame_stamp_s = frame.stamp_s
                seen = harness.onboard.perception
                rows = seen.rows if seen is not None and seen.stamp_s == frame.stamp_s else None
                self.client.send(CameraFrame(robot_id=rid, seq=0, stamp_s=frame.stamp_s,
                                             jpeg=rows_jpeg(frame.rgb, params=self.params.frame, rows=rows)))

    def _telemetry(self, rid, t_s, sample, rec, harness, lengths, st: _Robot) -> Telemetry:
        row_id = sample[_ROW]
        progress, completed = row_progress(row_id, rec.max_along, lengths)
        levels = harness.robot.tanks.levels_l()
        events = ()
        if harness.spray is not None:
            log = harness.spray.sprayer.log
            events = _spray_events(log[st.sprays_reported:])
            st.sprays_reported = len(log)
        mode = wire_mode(sample[_MODE])
        return Telemetry(robot_id=rid, seq=0, stamp_s=t_s, x_m=float(sample[_X]), y_m=float(sample[_Y]),
                         heading_rad=float(sample[_YAW]), row_id=row_id, progress_pct=progress,
                         mode=mode, tank_broad_l=float(levels.get("broad", 0.0)),
                         tank_narrow_l=float(levels.get("narrow", 0.0)), battery_pct=SIM_BATTERY_PCT,
                         completed_rows=completed, spray_events=events)

    def _work(self, rid, t_s, rec, harness, view: RunView, st: _Robot) -> WorkReport:
        levels = harness.robot.tanks.levels_l()
        used = sum(max(st.initial_tanks_l[k] - levels[k], 0.0) for k in levels)
        return WorkReport(robot_id=rid, seq=0, stamp_s=t_s, source=self.source,
                          plants_damaged=len(rec.damage.damaged), rows_assigned=tuple(_rows_assigned(rid, view)),
                          herbicide_used_l=float(used), herbicide_blanket_l=float(st.blanket_l))


def row_progress(row_id: Optional[int], max_along: dict[int, float], lengths: dict[int, float]
                 ) -> tuple[float, tuple[int, ...]]:
    """The run's own rule (`rows_completed` in metrics.json), from the distance done along each row so far:
    the percentage done of the current row (0 off the rows), and the rows done (within ROW_DONE_MARGIN_M of
    their end)."""
    progress = 0.0
    if row_id is not None:
        progress = float(np.clip(max_along.get(row_id, 0.0) / lengths[row_id] * PCT, 0.0, PCT))
    completed = tuple(sorted(rows_done(max_along, lengths)))
    return progress, completed


def _rows_assigned(rid: str, view: RunView) -> list[int]:
    """Field row indices: the mission's rows, or in a fleet run the rows the central unit has given it now."""
    if view.fleet is not None:
        rec = view.fleet.central.robots.get(rid)
        if rec is not None:
            return [view.fleet.plan.crop_row[r] for r in rec.order]
    return [leg.row_id for leg in view.missions[rid].legs]


def _spray_events(intervals) -> tuple[SprayEvent, ...]:
    """One event per shot: a weed under two boom sections is two logged intervals of one tank starting at the
    same time. The event is placed at the centre of the shot's footprints, from the pose it was planned at."""
    shots: dict[tuple, list] = {}
    for i in intervals:
        shots.setdefault((i.tank, i.start_s), []).append(i)
    events = []
    for (tank, start_s), group in shots.items():
        pose = group[0].pose_at_start
        fx = float(np.mean([(i.footprint_robot[0] + i.footprint_robot[1]) / 2.0 for i in group]))
        fy = float(np.mean([(i.footprint_robot[2] + i.footprint_robot[3]) / 2.0 for i in group]))
        c, s = np.cos(pose.yaw_rad), np.sin(pose.yaw_rad)
        events.append(SprayEvent(stamp_s=float(start_s), x_m=float(pose.x_m + c * fx - s * fy),
                                 y_m=float(pose.y_m + s * fx + c * fy), tank=tank,
                                 volume_l=float(sum(i.litres for i in group))))
    return tuple(events)
