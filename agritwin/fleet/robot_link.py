"""The robot's side of the fleet protocol, as a pure state machine in simulated time (no I/O, no clock).

It holds the robot's assignment (rows in order, rows released in advance), numbers and buffers outgoing messages
until they are acknowledged (retransmitting them meanwhile: telemetry sent into a dead link is delivered once the
link returns), applies the central unit's messages exactly once and in order, and decides whether a row may start.

The rule that keeps two robots off one row: a row may start only
- online and in sync: the newest ack from the central unit was sent less than `offline_after_s` ago (an ack proves
  both directions work) and every assignment change the central unit had sent by then has been applied here; or
- offline, with `offline_policy="continue_released"`, if the central unit released the row in advance and its
  `start_by_s` has not passed.
Otherwise the robot finishes the row it is on and holds at the headland. The central unit, for its part, gives a
silent robot's row to another only once that robot can no longer start it and would have finished it
(agritwin.fleet.central), so the two rules together never let two robots start the same row.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

from agritwin.errors import ProtocolError
from agritwin.fleet.messages import Ack, Assignment, Hello, Message, Reassign, RowSpec, SprayEvent, Telemetry

OFFLINE_POLICIES = ("hold", "continue_released")


@dataclass(frozen=True)
class RobotLinkParams:
    offline_policy: str = "hold"  # "hold" | "continue_released"
    # Unacknowledged messages are sent again after this long (a few round trips of a 3G link).
    retransmit_after_s: float = 2.0
    # At most this many buffered messages go out per call, oldest first: a link that returns is not flooded.
    max_burst_messages: int = 16

    def __post_init__(self) -> None:
        if self.offline_policy not in OFFLINE_POLICIES:
            raise ProtocolError(f"offline_policy: expected one of {', '.join(OFFLINE_POLICIES)}, "
                                f"got {self.offline_policy!r}")
        if not self.retransmit_after_s > 0:
            raise ProtocolError(f"retransmit_after_s: must be > 0, got {self.retransmit_after_s}")
        if self.max_burst_messages < 1:
            raise ProtocolError(f"max_burst_messages: must be >= 1, got {self.max_burst_messages}")


@dataclass(frozen=True)
class Decision:
    t_s: float
    row_id: Optional[int]
    action: str  # "start" | "hold" | "done"
    reason: str


class RobotLinkAgent:
    def __init__(self, robot_id: str, *, params: RobotLinkParams = RobotLinkParams()):
        self.robot_id = robot_id
        self.params = params
        self.mission: Optional[Assignment] = None
        self.rows: dict[int, RowSpec] = {}
        self.order: list[int] = []
        self.released: dict[int, float] = {}
        self.started: list[int] = []
        self.completed: list[int] = []
        self.current_row: Optional[int] = None
        self.decisions: list[Decision] = []
        self.applied_seq = -1  # last central message applied
        self._pending: dict[int, Message] = {}  # central messages that arrived ahead of a gap
        self._acks: list[Ack] = []
        self._next_seq = 0
        self._outbox: dict[int, list] = {}  # seq → [message, last sent time or None], in seq order
        self._ack_sent_s: Optional[float] = None
        self._sync_seq = -1

    # ---- outgoing -----------------------------------------------------------------------------------------------
    def hello(self, now: float) -> Hello:
        msg = Hello(robot_id=self.robot_id, seq=self._take_seq(), stamp_s=now, applied_seq=self.applied_seq)
        self._outbox[msg.seq] = [msg, None]
        return msg

    def queue_telemetry(self, now: float, *, x_m: float, y_m: float, heading_rad: float, mode: str,
                        row_progress_m: float = 0.0, tank_broad_l: float = 0.0, tank_narrow_l: float = 0.0,
                        battery_pct: float = 100.0, spray_events: tuple[SprayEvent, ...] = (),
                        error_bound_m: Optional[float] = None) -> Telemetry:
        """Buffer one telemetry message (sent by `outgoing`, again and again until acknowledged)."""
        total = sum(self.rows[r].length_m for r in self.order)
        done = sum(self.rows[r].length_m for r in self.completed if r in self.rows)
        progress = 100.0 * min(1.0, (done + row_progress_m) / total) if total > 0 else 0.0
        msg = Telemetry(robot_id=self.robot_id, seq=self._take_seq(), stamp_s=now, x_m=x_m, y_m=y_m,
                        heading_rad=heading_rad, row_id=self.current_row, progress_pct=progress, mode=mode,
                        tank_broad_l=tank_broad_l, tank_narrow_l=tank_narrow_l, battery_pct=battery_pct,
                        completed_rows=tuple(self.completed), spray_events=tuple(spray_events),
                        error_bound_m=error_bound_m)
        self._outbox[msg.seq] = [msg, None]
        return msg

    def outgoing(self, now: float) -> list[Message]:
        """Acks owed to the central unit, then buffered messages that are new or due for retransmission, Hellos
        first among them (a network transport lets nothing out on a new connection before a Hello: acks sent just
        before it there are dropped, and sent again when the central unit repeats what they acknowledged)."""
        out: list[Message] = list(self._acks)
        self._acks.clear()
        for entry in sorted(self._outbox.values(), key=lambda e: not isinstance(e[0], Hello)):  # stable: seq order
            if len(out) >= self.params.max_burst_messages:
                break
            if entry[1] is None or now - entry[1] >= self.params.retransmit_after_s:
                entry[1] = now
                out.append(entry[0])
        return out

    @property
    def unacked(self) -> int:
        return len(self._outbox)

    def _take_seq(self) -> int:
        self._next_seq += 1
        return self._next_seq - 1

    # ---- incoming -----------------------------------------------------------------------------------------------
    def receive(self, msg: Message, now: float) -> None:
        if msg.robot_id != self.robot_id:
            raise ProtocolError(f"robot_id: message for {msg.robot_id!r} reached {self.robot_id!r}")
        if isinstance(msg, Ack):
            self._outbox.pop(msg.seq, None)
            self._ack_sent_s = msg.sent_s if self._ack_sent_s is None else max(self._ack_sent_s, msg.sent_s)
            self._sync_seq = max(self._sync_seq, msg.sync_seq)
            return
        if not isinstance(msg, (Assignment, Reassign)):
            raise ProtocolError(f"type: a robot does not accept {type(msg).__name__} messages")
        self._acks.append(Ack(robot_id=self.robot_id, seq=msg.seq, sent_s=now, sync_seq=-1))
        if msg.seq <= self.applied_seq:
            return  # a duplicate: acknowledged again (our first ack may have been lost), not applied again
        if isinstance(msg, Assignment):
            self._apply_mission(msg)
        else:
            self._pending[msg.seq] = msg
        while self.applied_seq + 1 in self._pending:
            self._apply_reassign(self._pending.pop(self.applied_seq + 1))

    def _apply_mission(self, msg: Assignment) -> None:
        self.mission = msg
        self.rows = {r.row_id: r for r in msg.rows}
        self.order = [r.row_id for r in msg.rows]
        self.released = {r.row_id: r.start_by_s for r in msg.released}
        self.applied_seq = msg.seq
        self._pending = {s: m for s, m in self._pending.items() if s > msg.seq}

    def _apply_reassign(self, msg: Reassign) -> None:
        for spec in msg.add:
            if spec.row_id not in self.rows:
                self.order.append(spec.row_id)
            self.rows[spec.row_id] = spec
        for row in msg.revoke:
            if row in self.order:
                self.order.remove(row)
            self.released.pop(row, None)
        for rel in msg.released:
            if rel.row_id in self.rows and rel.row_id in self.order:
                self.released[rel.row_id] = max(rel.start_by_s, self.released.get(rel.row_id, rel.start_by_s))
        self.applied_seq = msg.seq

    # ---- decisions ----------------------------------------------------------------------------------------------
    def online(self, now: float) -> bool:
        return (self.mission is not None and self._ack_sent_s is not None
                and now - self._ack_sent_s <= self.mission.offline_after_s)

    @property
    def in_sync(self) -> bool:
        return self.applied_seq >= self._sync_seq

    def why_not(self, row_id: int, now: float) -> Optional[str]:
        """None if the row may start now, else the reason it may not."""
        if self.mission is None:
            return "no mission"
        if row_id not in self.order:
            return "not assigned to this robot"
        if row_id in self.started:
            return "already started"
        if self.online(now):
            return None if self.in_sync else "out of sync: an assignment change has not arrived yet"
        if self.params.offline_policy != "continue_released":
            return "offline: holding at the headland"
        if row_id not in self.released:
            return "offline: not released in advance"
        if now > self.released[row_id]:
            return "offline: release expired"
        return None

    def may_start(self, row_id: int, now: float) -> bool:
        return self.why_not(row_id, now) is None

    def next_action(self, now: float) -> Decision:
        """What to do at the headland: start the first startable row in order, hold, or done (nothing left)."""
        todo = [r for r in self.order if r not in self.started]
        if self.mission is not None and not todo:
            decision = Decision(now, None, "done", "no rows left")
        else:
            startable = [r for r in todo if self.may_start(r, now)]
            if startable:
                decision = Decision(now, startable[0], "start", "online" if self.online(now) else "released")
            else:
                first = todo[0] if todo else None
                decision = Decision(now, first, "hold", "no mission" if first is None else self.why_not(first, now))
        if not self.decisions or replace(self.decisions[-1], t_s=now) != decision:
            self.decisions.append(decision)  # the log keeps changes of decision, not every call
        return decision

    def start_row(self, row_id: int, now: float) -> None:
        reason = self.why_not(row_id, now)
        if reason is not None:
            raise ProtocolError(f"row {row_id}: may not start ({reason})")
        self.started.append(row_id)
        self.current_row = row_id

    def complete_row(self, row_id: int) -> None:
        if row_id != self.current_row:
            raise ProtocolError(f"row {row_id}: not the row being worked ({self.current_row})")
        self.completed.append(row_id)
        self.current_row = None
