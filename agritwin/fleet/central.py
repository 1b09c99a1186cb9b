"""The central unit: sends each robot its mission, takes in telemetry exactly once, tracks each robot as online /
stale / lost, and gives the unfinished rows of a lost robot to the others.

All timing is simulated time passed in (`receive(msg, now)`, `step(now)`); there is no clock inside.

When a row of a silent robot A may go to another robot. A starts a row only online (its newest ack from here is
younger than `offline_after_s`; acks are sent only when A is heard, so A is offline by last_heard + offline_after_s
at the latest) or, offline, a row released to it before its `start_by_s`. So A may start row r until
could_start = max(last_heard + offline_after_s, r's release start_by), and would finish it by
could_start + row_time_margin · length / speed. Only after both that time and A being lost (`lost_after_s`) does r
go to the online robot with the least work left; A is told (Reassign.revoke), and when it returns it is out of
sync, so it does not start r, until that message has arrived.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence

from agritwin.errors import ProtocolError, bounded_reason, excerpt
from agritwin.fleet.messages import Ack, Assignment, Hello, Message, Reassign, Release, RowSpec, Telemetry

STATUSES = ("online", "stale", "lost")


@dataclass(frozen=True)
class CentralParams:
    stale_after_s: float = 5.0
    lost_after_s: float = 60.0
    offline_after_s: float = 10.0  # sent to the robots in their missions
    telemetry_rate_hz: float = 1.0
    retransmit_after_s: float = 2.0
    max_burst_messages: int = 16  # per robot per step
    release_ahead_rows: int = 2  # each robot's next rows released for working through a dropout
    release_horizon_s: float = 120.0
    # A row takes at most this times its length / speed (turns, slow-downs): how long a silent robot may be on it.
    row_time_margin: float = 1.5
    max_rejection_log: int = 100
    # A robot's messages are numbered 0, 1, 2…; retransmissions repeat a number and a dropout leaves gaps, but a
    # number this far beyond the highest seen is not one the robot could have reached (it would inflate the
    # message counts for good).
    max_seq_jump: int = 10_000

    def __post_init__(self) -> None:
        if not 0 < self.stale_after_s < self.lost_after_s:
            raise ProtocolError(f"central: need 0 < stale_after_s < lost_after_s, got {self.stale_after_s}, "
                                f"{self.lost_after_s}")
        for name in ("offline_after_s", "telemetry_rate_hz", "retransmit_after_s", "release_horizon_s"):
            if not getattr(self, name) > 0:
                raise ProtocolError(f"central.{name}: must be > 0, got {getattr(self, name)}")
        if self.max_seq_jump < 1:
            raise ProtocolError(f"central.max_seq_jump: must be >= 1, got {self.max_seq_jump}")
        if self.row_time_margin < 1 or self.release_ahead_rows < 0 or self.max_burst_messages < 1:
            raise ProtocolError("central: need row_time_margin >= 1, release_ahead_rows >= 0, max_burst >= 1")


@dataclass
class RobotRecord:
    robot_id: str
    order: list[int]  # rows owned, in working order
    last_heard_s: Optional[float] = None
    status: str = "online"
    telemetry: list[Telemetry] = field(default_factory=list)  # unique, in arrival order
    newest: Optional[Telemetry] = None  # the latest-stamped telemetry received (reports overtake each other)
    seen_seqs: set[int] = field(default_factory=set)
    top_seq: int = -1  # highest sequence number taken
    duplicates: int = 0
    completed: list[int] = field(default_factory=list)
    released: dict[int, float] = field(default_factory=dict)
    next_seq: int = 0
    unacked: dict[int, list] = field(default_factory=dict)  # seq → [message, last sent or None]
    acks: list[Ack] = field(default_factory=list)
    assigned_ever: set[int] = field(default_factory=set)  # rows it may report done (owned now or before)
    refused_rows: set[int] = field(default_factory=set)  # reported done but never assigned (refused once each)


@dataclass(frozen=True)
class Event:
    t_s: float
    robot_id: str
    kind: str  # "status" | "assign" | "reassign" | "revoke" | "complete"
    detail: str
    row_id: Optional[int] = None


class CentralUnit:
    def __init__(self, assignments: Mapping[str, Sequence[RowSpec]], *, speed_mps: float, headland_width_m: float,
                 params: CentralParams = CentralParams()):
        self.params = params
        self.speed_mps = speed_mps
        self.headland_width_m = headland_width_m
        self.rows: dict[int, RowSpec] = {}
        self.owner: dict[int, str] = {}
        self.completed_by: dict[int, list[str]] = {}
        self.robots: dict[str, RobotRecord] = {}
        for robot_id, specs in assignments.items():
            for spec in specs:
                if spec.row_id in self.owner:
                    raise ProtocolError(f"assignments: row {spec.row_id} given to both {self.owner[spec.row_id]} "
                                        f"and {robot_id}")
                self.rows[spec.row_id], self.owner[spec.row_id] = spec, robot_id
            self.robots[robot_id] = RobotRecord(robot_id, [s.row_id for s in specs],
                                                assigned_ever={s.row_id for s in specs})
        self.events: list[Event] = []
        self.rejected = 0
        self.rejections: list[str] = []
        self._start_s: Optional[float] = None

    # ---- start, receive, step -----------------------------------------------------------------------------------
    def start(self, now: float) -> None:
        """Queue every robot's mission (sent by step, again until acknowledged)."""
        self._start_s = now
        for rec in self.robots.values():
            rec.released = {r: now + self.params.release_horizon_s for r in self._unfinished(rec)
                            [:self.params.release_ahead_rows]}
            msg = Assignment(robot_id=rec.robot_id, seq=self._take_seq(rec), rows=tuple(self.rows[r] for r in rec.order),
                          released=tuple(Release(r, t) for r, t in rec.released.items()), speed_mps=self.speed_mps,
                          headland_width_m=self.headland_width_m, offline_after_s=self.params.offline_after_s,
                          telemetry_rate_hz=self.params.telemetry_rate_hz)
            rec.unacked[msg.seq] = [msg, None]
            for r in rec.order:
                self.events.append(Event(now, rec.robot_id, "assign", "mission", r))

    @property
    def start_s(self) -> float:
        """When start() was called (central time); 0 before."""
        return self._start_s or 0.0

    def reject(self, reason: str) -> None:
        """Count a message refused here or by a transport (malformed, unauthenticated, wrong robot)."""
        self.rejected += 1
        if len(self.rejections) < self.params.max_rejection_log:
            self.rejections.append(bounded_reason(reason))

    def receive(self, msg: Message, now: float) -> None:
        rec = self.robots.get(msg.robot_id)
        if rec is None:
            self.reject(f"robot_id: unknown robot {excerpt(msg.robot_id)}")
            return
        if isinstance(msg, (Telemetry, Hello)):
            if msg.seq > rec.top_seq + self.params.max_seq_jump:
                self.reject(f"seq: {rec.robot_id} jumped from {rec.top_seq} to {excerpt(msg.seq)}")
                return
        if isinstance(msg, Ack):
            rec.unacked.pop(msg.seq, None)
        elif isinstance(msg, (Telemetry, Hello)):
            rec.acks.append(Ack(robot_id=rec.robot_id, seq=msg.seq, sent_s=now, sync_seq=rec.next_seq - 1))
            if msg.seq in rec.seen_seqs:
                rec.duplicates += 1
            else:
                rec.seen_seqs.add(msg.seq)
                rec.top_seq = max(rec.top_seq, msg.seq)
                if isinstance(msg, Telemetry):
                    rec.telemetry.append(msg)
                    if rec.newest is None or msg.stamp_s > rec.newest.stamp_s:
                        rec.newest = msg
                    self._take_completions(rec, msg, now)
        else:
            self.reject(f"type: the central unit does not accept {type(msg).__name__} messages")
            return
        rec.last_heard_s = now if rec.last_heard_s is None else max(rec.last_heard_s, now)

    def step(self, now: float) -> list[Message]:
        """Update statuses, hand over rows of lost robots, and return what to send now."""
        for rec in self.robots.values():
            status = self.status(rec.robot_id, now)
            if status != rec.status:
                self.events.append(Event(now, rec.robot_id, "status", status))
                rec.status = status
        for rec in self.robots.values():
            if rec.status == "lost":
                self._hand_over(rec, now)
        out: list[Message] = []
        for rec in self.robots.values():
            out += rec.acks
            rec.acks = []
            sent = 0
            for entry in rec.unacked.values():
                if sent >= self.params.max_burst_messages:
                    break
                if entry[1] is None or now - entry[1] >= self.params.retransmit_after_s:
                    entry[1] = now
                    out.append(entry[0])
                    sent += 1
        return out

    def status(self, robot_id: str, now: float) -> str:
        rec = self.robots[robot_id]
        heard = rec.last_heard_s if rec.last_heard_s is not None else self._start_s
        silent = now - (heard if heard is not None else now)
        if silent <= self.params.stale_after_s:
            return "online"
        return "stale" if silent <= self.params.lost_after_s else "lost"

    # ---- rows ---------------------------------------------------------------------------------------------------
    def _unfinished(self, rec: RobotRecord) -> list[int]:
        return [r for r in rec.order if not self.completed_by.get(r)]

    def remaining_m(self, robot_id: str) -> float:
        return sum(self.rows[r].length_m for r in self._unfinished(self.robots[robot_id]))

    def free_at_s(self, rec: RobotRecord, row_id: int) -> float:
        """When a silent robot can no longer be starting or working `row_id` (see the module docstring)."""
        heard = rec.last_heard_s if rec.last_heard_s is not None else self._start_s
        could_start = max(heard + self.params.offline_after_s, rec.released.get(row_id, -float("inf")))
        return could_start + self.params.row_time_margin * self.rows[row_id].length_m / self.speed_mps

    def _hand_over(self, rec: RobotRecord, now: float) -> None:
        takers = [r for r in self.robots.values() if r.status == "online" and r is not rec]
        if not takers:
            return
        moved: dict[str, list[int]] = {}
        unfinished = self._unfinished(rec)
        free = [r for r in unfinished if now >= self.free_at_s(rec, r)]
        # The robot works its rows in order: the first unfinished one it was on (or turning into) when last heard,
        # and may well have finished since, its report held up with it. That row is handed over last, only to a
        # robot with nothing else to do, so a late report can still take it back (`_take_back`) first.
        if free and free[0] == unfinished[0]:
            idle = [t for t in takers if not self._unfinished(t)]
            free = free[1:] + (free[:1] if idle and len(free) == 1 else [])
        for row in free:
            taker = min(takers, key=lambda t: (self.remaining_m(t.robot_id), t.robot_id))
            rec.order.remove(row)
            rec.released.pop(row, None)
            taker.order.append(row)
            taker.assigned_ever.add(row)
            self.owner[row] = taker.robot_id
            moved.setdefault(taker.robot_id, []).append(row)
            self.events.append(Event(now, rec.robot_id, "revoke", f"to {taker.robot_id}", row))
            self.events.append(Event(now, taker.robot_id, "reassign", f"from {rec.robot_id}", row))
        if not moved:
            return
        self._queue(rec, Reassign(robot_id=rec.robot_id, seq=self._take_seq(rec), add=(),
                                  revoke=tuple(r for rows in moved.values() for r in rows), released=()))
        for robot_id, rows in moved.items():
            taker = self.robots[robot_id]
            self._queue(taker, Reassign(robot_id=robot_id, seq=self._take_seq(taker),
                                        add=tuple(self.rows[r] for r in rows), revoke=(),
                                        released=self._new_releases(taker, now)))

    def _take_completions(self, rec: RobotRecord, msg: Telemetry, now: float) -> None:
        # Only rows this robot was given count: one that reports another's rows (a bug, a forged message) must not
        # revoke them from their owner or mark the field done.
        foreign = [r for r in msg.completed_rows if r not in rec.assigned_ever and r not in rec.refused_rows]
        for row in foreign:
            rec.refused_rows.add(row)
            known = "never assigned to it" if row in self.rows else "not a row of this field"
            self.reject(f"completed_rows: {rec.robot_id} reported row {row} done, {known}")
        new = [r for r in msg.completed_rows if r in rec.assigned_ever and r not in rec.completed]
        if not new:
            return
        for row in new:
            rec.completed.append(row)
            self.completed_by.setdefault(row, []).append(rec.robot_id)
            # Stamped with the robot's time of the report (it may arrive much later, after an outage), which can
            # be neither before the start nor after its arrival (a robot's clock is not to be trusted further).
            stamp = min(max(msg.stamp_s, self.start_s), now)
            self.events.append(Event(stamp, rec.robot_id, "complete", "reported", row))
            self._take_back(row, done_by=rec, now=now)
        releases = self._new_releases(rec, now)
        if releases:
            self._queue(rec, Reassign(robot_id=rec.robot_id, seq=self._take_seq(rec), add=(), revoke=(),
                                      released=releases))

    def _take_back(self, row: int, *, done_by: RobotRecord, now: float) -> None:
        """A row reported done by its former owner after it was handed over: the new owner is told to drop it (if
        it has already started it, the row is covered twice; nothing can be done about that)."""
        owner = self.robots.get(self.owner.get(row, done_by.robot_id))
        if owner is None or owner is done_by or row not in owner.order:
            return
        owner.order.remove(row)
        owner.released.pop(row, None)
        self.owner[row] = done_by.robot_id
        self.events.append(Event(now, owner.robot_id, "revoke", f"done by {done_by.robot_id}", row))
        self._queue(owner, Reassign(robot_id=owner.robot_id, seq=self._take_seq(owner), add=(), revoke=(row,),
                                    released=()))

    def _new_releases(self, rec: RobotRecord, now: float) -> tuple[Release, ...]:
        """Release the robot's next unfinished rows that are not released yet."""
        new = [r for r in self._unfinished(rec)[:self.params.release_ahead_rows] if r not in rec.released]
        for r in new:
            rec.released[r] = now + self.params.release_horizon_s
        return tuple(Release(r, rec.released[r]) for r in new)

    def _queue(self, rec: RobotRecord, msg: Message) -> None:
        rec.unacked[msg.seq] = [msg, None]

    @staticmethod
    def _take_seq(rec: RobotRecord) -> int:
        rec.next_seq += 1
        return rec.next_seq - 1


def rows_from_plan(plan_dict: dict) -> dict[str, list[RowSpec]]:
    """Each robot's rows (in driving order, waypoints in driving direction) from `agritwin.fleet.plan.plan_dict`."""
    out: dict[str, list[RowSpec]] = {}
    for robot in plan_dict["robots_plan"]:
        wps = robot["waypoints"]
        out[robot["robot"]] = [RowSpec(row_id=entry["row"], waypoints=(tuple(entry["xy"]), tuple(exit_["xy"])))
                               for entry, exit_ in zip(wps[0::2], wps[1::2])]
    return out
