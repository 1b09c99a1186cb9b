"""The fleet over a real network, in wall-clock time: the central unit served on a WebSocket (`agritwin central`)
and robots that join it from other processes or machines (`agritwin robot`).

The robot here is the kinematic row worker of `agritwin.fleet.fleet_sim` (it drives its rows at a set speed and
turns in a set time, no camera, no physics) with its link agent on the network endpoint (`RobotSocketLink`); a
real robot's on-board code uses the same agent and endpoint. Both sides take time from one clock, UNIX time by
default: acks carry the central unit's time and robots judge whether they are online by it, so machines need
synchronised clocks (NTP or GPS time), as the protocol says.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Optional

from agritwin.errors import ProtocolError
from agritwin.fleet.central import CentralUnit, Event
from agritwin.fleet.fleet_sim import FakeRobot, FleetSimParams


@dataclass(frozen=True)
class NetRunParams:
    step_s: float = 0.1
    # The central unit stays this long once the field is done, to ack the robots' last reports; then it closes.
    # A robot done with its rows stays connected (rows of a lost robot may still come its way) and leaves once
    # the central unit has been gone this long.
    linger_s: float = 3.0
    # A robot that gets no connection, or no mission, in this long says so and stops.
    join_timeout_s: float = 15.0

    def __post_init__(self) -> None:
        if not (self.step_s > 0 and self.linger_s >= 0 and self.join_timeout_s > 0):
            raise ProtocolError(f"need step_s > 0, linger_s >= 0 and join_timeout_s > 0, got {self.step_s}, "
                                f"{self.linger_s}, {self.join_timeout_s}")


def central_done(central: CentralUnit) -> bool:
    """Every row reported done and every message to the robots acknowledged (but those to lost robots, which
    never will)."""
    return (all(central.completed_by.get(r) for r in central.rows)
            and all(not rec.unacked for rec in central.robots.values() if rec.status != "lost"))


def serve_central(central: CentralUnit, server, *, timeout_s: float, params: NetRunParams = NetRunParams(),
                  clock: Callable[[], float] = time.time, sleep: Callable[[float], None] = time.sleep,
                  on_event: Optional[Callable[[Event], None]] = None) -> bool:
    """Run the central unit on `server` (a WebSocketServer) until the field is done (then linger_s more) or
    timeout_s has passed; True when every row was done."""
    start = clock()
    central.start(start)
    seen = 0
    done_at = None
    while True:
        now = clock()
        for msg in server.poll(now):
            central.receive(msg, now)
        for msg in central.step(now):
            server.send(msg, now)
        if on_event is not None:
            for event in central.events[seen:]:
                on_event(event)
        seen = len(central.events)
        if done_at is None and central_done(central):
            done_at = now
        if done_at is not None and now - done_at >= params.linger_s:
            return True
        if now - start >= timeout_s:
            return done_at is not None
        sleep(params.step_s)


def run_robot(robot: FakeRobot, client, *, timeout_s: float, params: NetRunParams = NetRunParams(),
              clock: Callable[[], float] = time.time, sleep: Callable[[float], None] = time.sleep,
              on_decision: Optional[Callable[[object], None]] = None) -> bool:
    """Tick the robot (on `client`, its WebSocketClient) until it has worked every row it was given and the
    central unit has been gone linger_s (it closes once the field is done); False if timeout_s passes first. A robot
    out of rows keeps reporting (mode "done"): silent, it would be marked lost and get no rows of a robot that is.
    Raises ProtocolError when the handshake is refused, or when no connection or no mission comes within
    join_timeout_s (an unknown robot id gets no mission)."""
    start = clock()
    agent = robot.agent
    logged = 0
    gone_since = None
    while True:
        now = clock()
        if client.error is not None:
            raise ProtocolError(client.error)
        if agent.mission is None and now - start >= params.join_timeout_s:
            what = "no mission (is the robot id one the central unit knows?)" if client.connections else \
                "no connection"
            raise ProtocolError(f"{what} after {params.join_timeout_s:g} s")
        robot.tick(now)
        if on_decision is not None:
            for decision in agent.decisions[logged:]:
                on_decision(decision)
        logged = len(agent.decisions)
        finished = (agent.mission is not None and robot.state == "headland"
                    and all(r in agent.completed for r in agent.order))
        if finished and not client.connected:
            gone_since = now if gone_since is None else gone_since
            if now - gone_since >= params.linger_s:
                return True
        else:
            gone_since = None
        if now - start >= timeout_s:
            return False
        sleep(params.step_s)


def make_robot(agent, endpoint, *, speed_mps: float, turn_s: float, step_s: float) -> FakeRobot:
    return FakeRobot(agent, endpoint, params=FleetSimParams(step_s=step_s, speed_mps=speed_mps, turn_s=turn_s),
                     dies_at_s=None)
