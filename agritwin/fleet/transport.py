"""Transports: how protocol messages travel between the robots and the central unit.

One small interface for every transport: `send(msg, now)` and `poll(now) -> list[Message]`, plus a count of the
messages refused on arrival (`rejected`, reasons in `rejections`). `now` is the caller's time (simulated in the
twin); a transport that does not need it ignores it. The in-process transport (the default: no server) carries the
encoded JSON through the simulated link (agritwin.fleet.link), so simulation exercises the same bytes as the network;
the WebSocket transport lives in agritwin.fleet.ws_transport.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Mapping, Protocol

from agritwin.errors import ProtocolError, bounded_reason
from agritwin.fleet.link import DuplexLink
from agritwin.fleet.messages import Message, decode, encode

# Rejection reasons kept for inspection; the count goes on past this.
MAX_REJECTION_LOG = 100
# The newest messages an endpoint sent and received, for an observer reading them at every control tick (the
# run's recorder): hundreds of ticks' worth of traffic, and bounded, so a long run without one holds no growing log.
JOURNAL_LENGTH = 4096


@dataclass(frozen=True)
class Traffic:
    """One message through an endpoint: when, which way ("sent" or "received"), and its bytes on the wire."""

    stamp_s: float
    direction: str
    wire: str


class Transport(Protocol):
    rejected: int

    def send(self, msg: Message, now: float) -> None: ...

    def poll(self, now: float) -> list[Message]: ...


class _Endpoint:
    def __init__(self) -> None:
        self.rejected = 0
        self.rejections: list[str] = []
        self.journal: deque[Traffic] = deque(maxlen=JOURNAL_LENGTH)
        self.journaled = 0  # messages ever journaled: a reader keeps its count to take only the new ones

    def _note(self, now: float, direction: str, wire) -> None:
        self.journal.append(Traffic(now, direction, wire if isinstance(wire, str) else bytes(wire).decode()))
        self.journaled += 1

    def traffic_since(self, count: int) -> list[Traffic]:
        """The messages journaled after the first `count` (those still held: at most JOURNAL_LENGTH)."""
        new = min(self.journaled - count, len(self.journal))
        return list(self.journal)[len(self.journal) - new:] if new > 0 else []

    def _reject(self, reason: str) -> None:
        self.rejected += 1
        if len(self.rejections) < MAX_REJECTION_LOG:
            self.rejections.append(bounded_reason(reason))

    def _decode_all(self, payloads: list, now: float) -> list[Message]:
        out = []
        for payload in payloads:
            try:
                out.append(decode(payload))
            except ProtocolError as exc:
                self._reject(str(exc))
                continue
            self._note(now, "received", payload)
        return out


class RobotEndpoint(_Endpoint):
    """A robot's end of its simulated link: sends on the uplink, receives from the downlink."""

    def __init__(self, robot_id: str, link: DuplexLink):
        super().__init__()
        self.robot_id = robot_id
        self.link = link

    def send(self, msg: Message, now: float) -> None:
        wire = encode(msg)
        self._note(now, "sent", wire)
        self.link.uplink.send(wire, now)

    def poll(self, now: float) -> list[Message]:
        return self._decode_all(self.link.downlink.poll(now), now)


class CentralEndpoint(_Endpoint):
    """The central unit's end of every robot's simulated link: routes by robot id, gathers from every uplink."""

    def __init__(self, links: Mapping[str, DuplexLink]):
        super().__init__()
        self.links = dict(links)

    def send(self, msg: Message, now: float) -> None:
        link = self.links.get(msg.robot_id)
        if link is None:
            raise ProtocolError(f"robot_id: no link to robot {msg.robot_id!r}")
        wire = encode(msg)
        self._note(now, "sent", wire)
        link.downlink.send(wire, now)

    def poll(self, now: float) -> list[Message]:
        return self._decode_all([p for robot_id in sorted(self.links) for p in self.links[robot_id].uplink.poll(now)],
                                now)

