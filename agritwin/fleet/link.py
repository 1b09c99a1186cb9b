"""The link model: a 3G-like link in simulated time, one queue per direction, with latency, jitter, loss and
scheduled outages.

A message sent at t is lost with probability `loss`, or when t or its arrival time falls inside an outage (a radio
that is down neither sends nor receives); otherwise it arrives at t + max(0, latency + jitter·N(0, 1)), so it can
overtake an earlier one (sequence numbers sort that out). Every send draws the same random numbers whatever
happens to the message, so a seed gives the same link history for the same traffic.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agritwin.errors import ScenarioError


@dataclass(frozen=True)
class LinkParams:
    latency_s: float = 0.15
    jitter_s: float = 0.05
    loss: float = 0.0  # probability that one message is lost, 0 ≤ loss < 1
    outages_s: tuple[tuple[float, float], ...] = ()  # (start, end) in simulated seconds, link down in [start, end)

    def __post_init__(self) -> None:
        for name in ("latency_s", "jitter_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ScenarioError(f"link.{name}: must be a finite number >= 0, got {value}")
        if not 0.0 <= self.loss < 1.0:
            raise ScenarioError(f"link.loss: must be in [0, 1), got {self.loss}")
        outages = tuple((float(a), float(b)) for a, b in self.outages_s)
        for i, (a, b) in enumerate(outages):
            if not (math.isfinite(a) and math.isfinite(b) and a < b):
                raise ScenarioError(f"link.outages_s[{i}]: needs start < end (finite seconds), got [{a}, {b}]")
        object.__setattr__(self, "outages_s", outages)

    def down(self, t_s: float) -> bool:
        return any(a <= t_s < b for a, b in self.outages_s)


@dataclass
class LinkStats:
    sent: int = 0
    delivered: int = 0
    lost_random: int = 0
    lost_outage: int = 0

    @property
    def lost(self) -> int:
        return self.lost_random + self.lost_outage


@dataclass
class SimLink:
    """One direction of one robot's link. send(payload, now) / poll(now) → payloads that have arrived by now."""

    params: LinkParams
    rng: np.random.Generator
    stats: LinkStats = field(default_factory=LinkStats)

    def __post_init__(self) -> None:
        self._queue: list[tuple[float, int, Any]] = []
        self._count = 0

    def send(self, payload: Any, now: float) -> None:
        self.stats.sent += 1
        u, z = self.rng.random(), self.rng.standard_normal()
        arrival = now + max(0.0, self.params.latency_s + self.params.jitter_s * z)
        if self.params.down(now) or self.params.down(arrival):
            self.stats.lost_outage += 1
            return
        if u < self.params.loss:
            self.stats.lost_random += 1
            return
        heapq.heappush(self._queue, (arrival, self._count, payload))  # the counter keeps equal times in send order
        self._count += 1

    def poll(self, now: float) -> list[Any]:
        out = []
        while self._queue and self._queue[0][0] <= now:
            out.append(heapq.heappop(self._queue)[2])
        self.stats.delivered += len(out)
        return out

    @property
    def in_flight(self) -> int:
        return len(self._queue)


@dataclass
class DuplexLink:
    """A robot's link: uplink (robot → central) and downlink (central → robot), each with its own random stream."""

    uplink: SimLink
    downlink: SimLink

    @classmethod
    def create(cls, params: LinkParams, rng: np.random.Generator) -> "DuplexLink":
        up, down = rng.spawn(2)
        return cls(uplink=SimLink(params, up), downlink=SimLink(params, down))
