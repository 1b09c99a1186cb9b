"""A fleet in simulated time without physics: robots that "work" rows at a set speed, talking to the central unit
through the protocol state machines and the simulated lossy link.

It exercises everything between the on-board decisions and the central unit (sequence numbers, acks,
retransmission, dropouts, loss detection, row hand-over) fast and deterministically; the PyBullet runner drives
the same RobotLinkAgent from the on-board loop instead of the kinematic row worker here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence

import numpy as np

from agritwin.errors import ScenarioError
from agritwin.fleet.central import CentralParams, CentralUnit
from agritwin.fleet.link import DuplexLink, LinkParams
from agritwin.fleet.messages import RowSpec
from agritwin.fleet.robot_link import RobotLinkAgent, RobotLinkParams
from agritwin.fleet.transport import CentralEndpoint, RobotEndpoint


@dataclass(frozen=True)
class FleetSimParams:
    step_s: float = 0.1
    speed_mps: float = 0.5
    turn_s: float = 10.0  # headland turn between two rows
    headland_width_m: float = 3.0
    robot: RobotLinkParams = field(default_factory=RobotLinkParams)
    central: CentralParams = field(default_factory=CentralParams)

    def __post_init__(self) -> None:
        if not (self.step_s > 0 and self.speed_mps > 0 and self.turn_s >= 0):
            raise ScenarioError("fleet_sim: need step_s > 0, speed_mps > 0, turn_s >= 0")


@dataclass(frozen=True)
class WorkSpan:
    robot_id: str
    row_id: int
    start_s: float
    end_s: Optional[float]  # None: still on it (or died on it)


class FakeRobot:
    """Works its agent's rows one after the other; `dies_at_s`: it stops for good (no work, no radio)."""

    def __init__(self, agent: RobotLinkAgent, endpoint: RobotEndpoint, *, params: FleetSimParams,
                 dies_at_s: Optional[float]):
        self.agent, self.endpoint, self.params, self.dies_at_s = agent, endpoint, params, dies_at_s
        self.state = "headland"  # headland | row | turn
        self.left = 0.0  # metres left on the row, or seconds left of the turn
        self.spans: list[WorkSpan] = []
        self.xy = (0.0, 0.0)
        self.reporting = True  # cleared at the end of a run, so the last buffered telemetry can drain
        self._next_telemetry_s = 0.0

    def tick(self, now: float) -> None:
        if self.dies_at_s is not None and now >= self.dies_at_s:
            return
        for msg in self.endpoint.poll(now):
            self.agent.receive(msg, now)
        mode = self._work(now)
        mission = self.agent.mission
        if mission is not None and self.reporting and now >= self._next_telemetry_s:
            row = self.agent.current_row
            done_m = self.agent.rows[row].length_m - self.left if row is not None else 0.0
            self.agent.queue_telemetry(now, x_m=self.xy[0], y_m=self.xy[1], heading_rad=0.0, mode=mode,
                                       row_progress_m=done_m)
            self._next_telemetry_s = now + 1.0 / mission.telemetry_rate_hz
        for msg in self.agent.outgoing(now):
            self.endpoint.send(msg, now)

    def _work(self, now: float) -> str:
        dt = self.params.step_s
        if self.state == "row":
            self.left -= self.params.speed_mps * dt
            row = self.agent.rows[self.agent.current_row]
            frac = min(1.0, 1.0 - self.left / row.length_m)
            a, b = np.asarray(row.waypoints[0]), np.asarray(row.waypoints[-1])
            self.xy = tuple(float(v) for v in a + frac * (b - a))
            if self.left <= 0:
                self.agent.complete_row(self.agent.current_row)
                self.spans[-1] = WorkSpan(self.agent.robot_id, self.spans[-1].row_id, self.spans[-1].start_s, now)
                self.state, self.left = "turn", self.params.turn_s
            return "row"
        if self.state == "turn":
            self.left -= dt
            if self.left <= 0:
                self.state = "headland"
            return "turn"
        decision = self.agent.next_action(now)
        if decision.action == "start":
            self.agent.start_row(decision.row_id, now)
            self.spans.append(WorkSpan(self.agent.robot_id, decision.row_id, now, None))
            self.state, self.left = "row", self.agent.rows[decision.row_id].length_m
            return "row"
        return "done" if decision.action == "done" else "hold"


@dataclass
class FleetRun:
    central: CentralUnit
    robots: dict[str, FakeRobot]
    central_endpoint: CentralEndpoint
    links: dict[str, DuplexLink]
    end_s: float

    @property
    def spans(self) -> list[WorkSpan]:
        return [s for r in self.robots.values() for s in r.spans]


def simulate_fleet(assignments: Mapping[str, Sequence[RowSpec]], *, links: Mapping[str, LinkParams],
                   duration_s: float, rng: np.random.Generator, params: FleetSimParams = FleetSimParams(),
                   dies_at_s: Optional[Mapping[str, float]] = None) -> FleetRun:
    """Run the fleet for duration_s of simulated time, or until every row is done and every message acknowledged:
    once the rows are done and the central unit has nothing unacknowledged, the robots stop reporting and the run
    ends when their last telemetry has been acknowledged."""
    missing = set(assignments) - set(links)
    if missing:
        raise ScenarioError(f"links: no link for robot(s) {', '.join(sorted(missing))}")
    dies_at_s = dict(dies_at_s or {})
    robot_ids = sorted(assignments)
    duplex = {r: DuplexLink.create(links[r], g) for r, g in zip(robot_ids, rng.spawn(len(robot_ids)))}
    central = CentralUnit(assignments, speed_mps=params.speed_mps, headland_width_m=params.headland_width_m,
                          params=params.central)
    endpoint = CentralEndpoint(duplex)
    robots = {r: FakeRobot(RobotLinkAgent(r, params=params.robot), RobotEndpoint(r, duplex[r]), params=params,
                           dies_at_s=dies_at_s.get(r)) for r in robot_ids}
    central.start(0.0)
    for robot in robots.values():
        robot.agent.hello(0.0)
    steps = int(math.ceil(duration_s / params.step_s))
    now = 0.0
    for k in range(steps + 1):
        now = k * params.step_s  # from the step count, so no float drift accumulates over a long run
        for robot_id in robot_ids:
            robots[robot_id].tick(now)
        for msg in endpoint.poll(now):
            central.receive(msg, now)
        for msg in central.step(now):
            endpoint.send(msg, now)
        alive = [r for r in robots.values() if r.dies_at_s is None or now < r.dies_at_s]
        if _work_done(central, alive):
            for robot in alive:
                robot.reporting = False
            if all(r.agent.unacked == 0 for r in alive):
                break
    return FleetRun(central=central, robots=robots, central_endpoint=endpoint, links=duplex, end_s=now)


def _work_done(central: CentralUnit, alive: Sequence[FakeRobot]) -> bool:
    ids = {r.agent.robot_id for r in alive}
    return (all(central.completed_by.get(row) for row in central.rows) and all(r.state == "headland" for r in alive)
            and all(not central.robots[i].unacked for i in ids))
