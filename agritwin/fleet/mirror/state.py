"""The mirror's state: what every robot last reported, and what the farmer sees from it. Pure, no I/O, no clock:
`now` (the server's monotonic seconds) is passed in.

Per robot: pose, row and progress, mode, tanks, weeds sprayed by type (spray events by tank: the broad-leaf tank
sprays broad-leaf weeds, the narrow one grasses; weeds close together sprayed in one shot count once), crop plants
damaged, herbicide used, and the link as the central unit sees it (online / stale / lost by the time since the
last message, the central unit's thresholds). Per row: done (some robot reported it completed), in progress (a
robot is on it), waiting. Fleet totals: area covered (rows done and the done part of rows in progress, × row
spacing), time left (each robot's remaining assigned row length at its own rate of progress so far; the fleet is
done when its slowest robot is), herbicide used and saved (against spraying the whole band).

Exactly once: robots retransmit what is not acknowledged (agritwin.fleet.robot_link), so a message may come twice,
or late, after newer ones (sent again on a new connection). Each robot's session remembers the sequence numbers it
has applied: a repeat changes nothing; a late message counts (its spray events, its completed rows, the message
count) but does not move the robot back to an older pose, work report or frame. A hello that opens a connection
with a sequence number above the session's newest continues the session (a reconnect); one at or below it starts a
new session (the robot restarted its numbering, e.g. a run started again).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

from agritwin.errors import ProtocolError
from agritwin.fleet.central import CentralParams
from agritwin.fleet.messages import Hello, Telemetry
from agritwin.fleet.mirror.alerts import AlertParams, robot_alerts
from agritwin.fleet.mirror.field_layout import FieldLayout, LayoutParams
from agritwin.fleet.mirror.protocol import CameraFrame, RobotMessage, WorkReport

_CENTRAL = CentralParams()
PCT = 100.0


@dataclass(frozen=True)
class StateParams:
    stale_after_s: float = _CENTRAL.stale_after_s
    lost_after_s: float = _CENTRAL.lost_after_s
    # A robot's rate of progress is measured over at least this much of its own time (else: no time-left estimate).
    min_rate_window_s: float = 5.0
    # Sequence numbers remembered above a gap that never fills (a message lost for good): beyond this many, those
    # more than this far below the newest count as seen. Bounds the memory per robot.
    dedup_window_messages: int = 4096
    alerts: AlertParams = AlertParams()
    layout: LayoutParams = LayoutParams()


@dataclass
class RobotState:
    robot_id: str
    source: str = "unknown"
    connected: bool = False
    last_heard_s: Optional[float] = None
    last_seq: int = -1
    telemetry: Optional[Telemetry] = None
    work: Optional[WorkReport] = None
    frame: Optional[CameraFrame] = None
    frame_seq: int = 0
    messages: int = 0
    duplicates: int = 0
    # This session's applied sequence numbers: every one below seen_below, and those in seen.
    seen_below: int = 0
    seen: set = field(default_factory=set)
    # Sequence number of the message shown, per kind: a late message does not replace a newer one.
    shown_seq: dict = field(default_factory=dict)
    weeds_sprayed: dict = field(default_factory=lambda: {"broad": 0, "narrow": 0})
    completed: set = field(default_factory=set)
    # Rate of progress: (robot stamp, row metres done) at the first telemetry.
    first_progress: Optional[tuple[float, float]] = None
    # Where and when (robot stamp) it was last seen moving, for the "stuck" alert.
    moved_xy: Optional[tuple[float, float]] = None
    moved_stamp_s: Optional[float] = None

    @property
    def tanks_known(self) -> bool:
        """A replayed trajectory has no tank levels."""
        return self.source != "replay"


class MirrorState:
    def __init__(self, layout: Optional[FieldLayout] = None, *, params: StateParams = StateParams()) -> None:
        self.layout = layout
        self.params = params
        self.robots: dict[str, RobotState] = {}
        self.telemetry_accepted = 0
        self._done: set[int] = set()  # rows any robot has reported completed (reports are cumulative: it only grows)

    # ---- input --------------------------------------------------------------------------------------------------
    def _robot(self, robot_id: str) -> RobotState:
        rec = self.robots.get(robot_id)
        if rec is None:
            rec = self.robots[robot_id] = RobotState(robot_id)
        return rec

    def set_connected(self, robot_id: str, connected: bool) -> None:
        self._robot(robot_id).connected = connected

    def check(self, msg: RobotMessage) -> None:
        """ProtocolError for a message naming rows this field does not have (a robot set up for another field):
        its progress could not be drawn or counted."""
        if self.layout is None:
            return
        if isinstance(msg, Telemetry):
            named = (("row_id", () if msg.row_id is None else (msg.row_id,)), ("completed_rows", msg.completed_rows))
        elif isinstance(msg, WorkReport):
            named = (("rows_assigned", msg.rows_assigned),)
        else:
            return
        for name, rows in named:
            for row_id in rows:
                if self.layout.row(row_id) is None:
                    raise ProtocolError(f"{name}: row {row_id} is not in the field {self.layout.name!r} "
                                        f"(rows 0..{len(self.layout.rows) - 1})")

    def apply(self, msg: RobotMessage, now: float, *, opens_connection: bool = False) -> bool:
        """Take one validated message; False when this session has already applied its sequence number (a
        retransmission), which changes nothing. `opens_connection`: the hello that bound a new connection."""
        rec = self._robot(msg.robot_id)
        rec.last_heard_s = now  # a repeat too shows the robot's link works
        if isinstance(msg, Hello) and opens_connection and msg.seq <= rec.last_seq:
            rec.seen_below, rec.seen, rec.shown_seq, rec.last_seq = msg.seq, set(), {}, -1
        if not self._first_time(rec, msg.seq):
            rec.duplicates += 1
            return False
        rec.last_seq = max(rec.last_seq, msg.seq)
        if isinstance(msg, Hello):
            return True
        rec.messages += 1
        kind = type(msg).__name__
        newest = msg.seq > rec.shown_seq.get(kind, -1)
        if newest:
            rec.shown_seq[kind] = msg.seq
        if isinstance(msg, Telemetry):
            self._telemetry(rec, msg, newest=newest)
        elif isinstance(msg, WorkReport) and newest:
            rec.work = msg
            rec.source = msg.source
        elif isinstance(msg, CameraFrame) and newest:
            rec.frame = msg
            rec.frame_seq += 1
        return True

    def _first_time(self, rec: RobotState, seq: int) -> bool:
        if seq < rec.seen_below or seq in rec.seen:
            return False
        rec.seen.add(seq)
        window = self.params.dedup_window_messages
        if len(rec.seen) > window:
            rec.seen_below = max(rec.seen_below, max(rec.seen) + 1 - window)
            rec.seen = {s for s in rec.seen if s >= rec.seen_below}
        while rec.seen_below in rec.seen:  # in order, the set stays empty
            rec.seen.remove(rec.seen_below)
            rec.seen_below += 1
        return True

    def _telemetry(self, rec: RobotState, msg: Telemetry, *, newest: bool) -> None:
        self.telemetry_accepted += 1
        rec.completed.update(msg.completed_rows)
        self._done.update(msg.completed_rows)
        for ev in msg.spray_events:
            rec.weeds_sprayed[ev.tank] = rec.weeds_sprayed.get(ev.tank, 0) + 1
        if not newest:
            return  # a late one: its pose and progress are older than what is shown
        rec.telemetry = msg
        if rec.first_progress is None:
            rec.first_progress = (msg.stamp_s, self._done_m(rec))
        moved = (rec.moved_xy is None or
                 math.dist(rec.moved_xy, (msg.x_m, msg.y_m)) > self.params.alerts.stuck_distance_m)
        if moved or msg.mode not in self.params.alerts.moving_modes:
            rec.moved_xy, rec.moved_stamp_s = (msg.x_m, msg.y_m), msg.stamp_s

    # ---- rows and progress --------------------------------------------------------------------------------------
    def _length(self, row_id: int) -> Optional[float]:
        row = self.layout.row(row_id) if self.layout is not None else None
        return row.length_m if row is not None else None

    def _done_m(self, rec: RobotState) -> float:
        """Row metres this robot has done: its completed rows and the done part of the row it is on."""
        total = sum(self._length(r) or 0.0 for r in rec.completed)
        t = rec.telemetry
        if t is not None and t.row_id is not None and t.row_id not in rec.completed:
            total += (self._length(t.row_id) or 0.0) * t.progress_pct / PCT
        return total

    def rows_done(self) -> set[int]:
        return self._done

    def row_status(self) -> list[dict]:
        done = self.rows_done()
        working: dict[int, tuple[str, float]] = {}
        for rec in self.robots.values():
            t = rec.telemetry
            if t is not None and t.row_id is not None and t.row_id not in done:
                working[t.row_id] = (rec.robot_id, t.progress_pct)
        ids = ([r.row_id for r in self.layout.rows] if self.layout is not None else
               sorted(done | set(working) | {r for rec in self.robots.values() if rec.work
                                             for r in rec.work.rows_assigned}))
        out = []
        for row_id in ids:
            if row_id in done:
                out.append({"id": row_id, "status": "done", "robot": None, "progress_pct": PCT})
            elif row_id in working:
                rid, pct = working[row_id]
                out.append({"id": row_id, "status": "in_progress", "robot": rid, "progress_pct": round(pct, 1)})
            else:
                out.append({"id": row_id, "status": "waiting", "robot": None, "progress_pct": 0.0})
        return out

    # ---- views --------------------------------------------------------------------------------------------------
    def link(self, rec: RobotState, now: float) -> dict:
        if rec.last_heard_s is None:
            return {"status": "lost", "age_s": None}
        age = max(now - rec.last_heard_s, 0.0)
        p = self.params
        status = "online" if age <= p.stale_after_s else "stale" if age <= p.lost_after_s else "lost"
        return {"status": status, "age_s": round(age, 2)}

    def robot_view(self, robot_id: str, now: float) -> dict:
        rec = self.robots[robot_id]
        t, w = rec.telemetry, rec.work
        return {
            "id": rec.robot_id, "source": rec.source, "connected": rec.connected, "link": self.link(rec, now),
            "pose": None if t is None else {"x_m": round(t.x_m, 3), "y_m": round(t.y_m, 3),
                                            "heading_rad": round(t.heading_rad, 4)},
            "stamp_s": None if t is None else t.stamp_s,
            "mode": None if t is None else t.mode,
            "row_id": None if t is None else t.row_id,
            "progress_pct": None if t is None else round(t.progress_pct, 1),
            "tanks_l": None if t is None or not rec.tanks_known else {"broad": round(t.tank_broad_l, 3),
                                                                   "narrow": round(t.tank_narrow_l, 3)},
            "battery_pct": None if t is None else t.battery_pct,
            "completed_rows": sorted(rec.completed),
            "rows_assigned": [] if w is None else list(w.rows_assigned),
            "weeds_sprayed": dict(rec.weeds_sprayed),
            "plants_damaged": 0 if w is None else w.plants_damaged,
            "herbicide_used_l": None if w is None else round(w.herbicide_used_l, 4),
            "frame_seq": rec.frame_seq if rec.frame is not None else None,
            "last_seq": rec.last_seq, "messages": rec.messages,
            "time_left_s": self._time_left(rec),
        }

    def _time_left(self, rec: RobotState) -> Optional[float]:
        t, w = rec.telemetry, rec.work
        if t is None or w is None or self.layout is None or rec.first_progress is None:
            return None
        done = self._done
        remaining = sum(self._length(r) or 0.0 for r in w.rows_assigned if r not in done)
        if t.row_id is not None and t.row_id in w.rows_assigned and t.row_id not in done:
            remaining -= (self._length(t.row_id) or 0.0) * t.progress_pct / PCT
        if remaining <= 0:
            return 0.0
        t0, done0 = rec.first_progress
        elapsed = t.stamp_s - t0
        rate = (self._done_m(rec) - done0) / elapsed if elapsed >= self.params.min_rate_window_s else 0.0
        return round(remaining / rate, 1) if rate > 0 else None

    def totals(self, now: float, rows: Optional[list[dict]] = None) -> dict:
        """Fleet totals; rows: `row_status()` when the caller has it already."""
        rows = self.row_status() if rows is None else rows
        spacing = self.layout.row_spacing_m if self.layout is not None else None
        covered_m = total_m = None
        if self.layout is not None:
            lengths = {r.row_id: r.length_m for r in self.layout.rows}
            covered_m = sum(lengths[r["id"]] * r["progress_pct"] / PCT for r in rows)
            total_m = sum(lengths.values())
        used = [r.work.herbicide_used_l for r in self.robots.values() if r.work is not None]
        blanket = [r.work.herbicide_blanket_l for r in self.robots.values() if r.work is not None]
        working = [self._time_left(r) for r in self.robots.values() if r.work is not None]
        assigned = {row for r in self.robots.values() if r.work is not None for row in r.work.rows_assigned}
        return {
            "rows_total": len(rows), "rows_done": sum(r["status"] == "done" for r in rows),
            "rows_in_progress": sum(r["status"] == "in_progress" for r in rows),
            "area_covered_m2": None if covered_m is None else round(covered_m * spacing, 2),
            "area_total_m2": None if total_m is None else round(total_m * spacing, 2),
            "time_left_s": (max(working) if working and all(x is not None for x in working) else None),
            "herbicide_used_l": round(sum(used), 4) if used else None,
            "herbicide_saved_l": round(sum(blanket) - sum(used), 4) if used else None,
            "weeds_sprayed": {k: sum(r.weeds_sprayed.get(k, 0) for r in self.robots.values())
                              for k in ("broad", "narrow")},
            # Rows no robot has been given: "time left" does not count them.
            "rows_unassigned": sum(r["status"] != "done" and r["id"] not in assigned for r in rows),
            "robots": len(self.robots),
            # On the link now and heard from lately (a robot that signed off is not online, however recent).
            "robots_online": sum(r.connected and self.link(r, now)["status"] == "online"
                                 for r in self.robots.values()),
        }

    def alerts(self, now: float) -> list[dict]:
        out = []
        for rid in sorted(self.robots):
            rec = self.robots[rid]
            out += robot_alerts(rec, self.link(rec, now), params=self.params.alerts)
        return out

    def snapshot(self, now: float) -> dict:
        """Everything the page shows (GET /api/state, and a browser's first message)."""
        rows = self.row_status()
        return {
            "field": self.layout.as_dict(params=self.params.layout) if self.layout is not None else None,
            "robots": {rid: self.robot_view(rid, now) for rid in sorted(self.robots)},
            "rows": rows,
            "totals": self.totals(now, rows),
            "alerts": self.alerts(now),
        }
