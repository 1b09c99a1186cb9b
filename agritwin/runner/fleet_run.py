"""A fleet in a simulated run: the coverage plan, the central unit, one lossy link per robot, and each robot's link
agent dispatching rows to its on-board loop.

The central unit sends each robot its mission; the robot's link agent decides at every headland whether it may
start its next row (online and in sync, or a row released to it in advance while the link is down) and the
on-board loop waits (mode "wait") until it may. Telemetry goes up at the mission's rate with sequence numbers and
is buffered while the link is down. A robot scheduled to fail stops driving and talking for good; the central unit
marks it lost and hands its unfinished rows to the others.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from agritwin.fleet.central import CentralParams, CentralUnit, rows_from_plan
from agritwin.fleet.fleet_metrics import fleet_metrics
from agritwin.fleet.link import DuplexLink, LinkParams
from agritwin.fleet.messages import RowSpec
from agritwin.fleet.plan import plan_dict, plan_field
from agritwin.fleet.robot_link import RobotLinkAgent, RobotLinkParams
from agritwin.fleet.transport import CentralEndpoint, RobotEndpoint
from agritwin.robot.mission import RowLeg
from agritwin.sim.field_spec import FieldSpec

# The loop's "wait" (at a row end, for the next row) is the protocol's "hold".
TELEMETRY_MODE = {"wait": "hold"}
# Legs joined by a headland turn run in opposite directions: a released row pointing the same way is reversed.
SAME_DIRECTION_COS = 0.0


@dataclass(frozen=True)
class FleetPlan:
    """Which robot works which crop rows, in order, with the plan's row ids (the messages' ids)."""

    assignments: dict[str, list[RowSpec]]
    crop_row: dict[int, int]  # plan row id -> field row index

    def first_row(self, robot_id: str) -> RowSpec:
        return self.assignments[robot_id][0]


def fleet_plan(field: FieldSpec, robot_ids: list[str]) -> FleetPlan:
    """The coverage plan for these robots; each robot's route is turned so its first row runs along the field's
    rows (robots start at the row starts)."""
    pd = plan_dict(plan_field(field, robots=len(robot_ids)))
    by_plan = rows_from_plan(pd)
    crop_row = {int(r["id"]): int(r["crop_row"]) for r in pd["rows"]}
    direction = np.array([math.cos(math.radians(field.rows.direction_deg)), math.sin(math.radians(field.rows.direction_deg))])
    assignments = {}
    for rid, plan_robot in zip(robot_ids, sorted(by_plan)):
        rows = by_plan[plan_robot]
        first = np.subtract(rows[0].waypoints[-1], rows[0].waypoints[0])
        if float(first @ direction) < 0:
            rows = [RowSpec(r.row_id, tuple(reversed(r.waypoints))) for r in rows]
        assignments[rid] = rows
    return FleetPlan(assignments=assignments, crop_row=crop_row)


class FleetHarness:
    def __init__(self, plan: FleetPlan, *, speed_mps: float, headland_width_m: float, link: LinkParams,
                 outages_s: dict[str, list[tuple[float, float]]], failures_s: dict[str, float],
                 rng: np.random.Generator, central: CentralParams, robot: RobotLinkParams) -> None:
        self.plan = plan
        ids = sorted(plan.assignments)
        self.links = {r: DuplexLink.create(LinkParams(link.latency_s, link.jitter_s, link.loss,
                                                      tuple(map(tuple, outages_s.get(r, ())))), g)
                      for r, g in zip(ids, rng.spawn(len(ids)))}
        self.central = CentralUnit(plan.assignments, speed_mps=speed_mps, headland_width_m=headland_width_m,
                                   params=central)
        self.central_endpoint = CentralEndpoint(self.links)
        self.agents = {r: RobotLinkAgent(r, params=robot) for r in ids}
        self.endpoints = {r: RobotEndpoint(r, self.links[r]) for r in ids}
        self.failures_s = dict(failures_s)
        self._failed: dict[str, float] = {}
        self._next_telemetry_s = {r: 0.0 for r in ids}
        self._reported = {r: 0 for r in ids}
        self._last_leg: dict[str, Optional[RowLeg]] = {r: None for r in ids}
        self.central.start(0.0)
        for r in ids:
            self.agents[r].hello(0.0)

    def failed(self, robot_id: str, now: float) -> bool:
        return robot_id in self._failed and now >= self._failed[robot_id]

    def _maybe_fail(self, robot_id: str, now: float, loop) -> None:
        """A scheduled breakdown happens at the robot's first headland stop from its time on: a robot dead in
        the middle of a row would block that row for every other robot (a case the central unit does not handle)."""
        t = self.failures_s.get(robot_id)
        if t is not None and robot_id not in self._failed and now >= t and loop.waiting:
            self._failed[robot_id] = now

    def robot_step(self, robot_id: str, now: float, loop, pose) -> None:
        """Before the robot's loop steps: messages in, row dispatch at the headland, telemetry and messages out."""
        self._maybe_fail(robot_id, now, loop)
        if self.failed(robot_id, now):
            return
        agent, endpoint = self.agents[robot_id], self.endpoints[robot_id]
        for msg in endpoint.poll(now):
            agent.receive(msg, now)
        if loop.waiting:
            if loop.legs_completed > self._reported[robot_id] and agent.current_row is not None:
                agent.complete_row(agent.current_row)
                self._reported[robot_id] = loop.legs_completed
            decision = agent.next_action(now)
            if decision.action == "start":
                leg = self._leg(robot_id, agent.rows[decision.row_id])
                agent.start_row(decision.row_id, now)
                loop.release(leg)
                self._last_leg[robot_id] = leg
            elif decision.action == "done" and agent.mission is not None:
                loop.finish()
        mission = agent.mission
        if mission is not None and now >= self._next_telemetry_s[robot_id]:
            agent.queue_telemetry(now, x_m=pose.x_m, y_m=pose.y_m, heading_rad=pose.yaw_rad,
                                  mode=TELEMETRY_MODE.get(loop.mode, loop.mode))
            self._next_telemetry_s[robot_id] = now + 1.0 / mission.telemetry_rate_hz
        for msg in agent.outgoing(now):
            endpoint.send(msg, now)

    def central_step(self, now: float) -> None:
        for msg in self.central_endpoint.poll(now):
            self.central.receive(msg, now)
        for msg in self.central.step(now):
            self.central_endpoint.send(msg, now)

    def _leg(self, robot_id: str, spec: RowSpec) -> RowLeg:
        line = np.asarray(spec.waypoints, dtype=float)
        last = self._last_leg[robot_id]
        if last is not None:
            a = last.centerline[-1] - last.centerline[0]
            b = line[-1] - line[0]
            if float(a @ b) > SAME_DIRECTION_COS:
                line = line[::-1].copy()
        return RowLeg(row_id=self.plan.crop_row[spec.row_id], centerline=line)

    def all_rows_done(self) -> bool:
        return all(self.central.completed_by.get(r) for r in self.central.rows)

    def metrics(self) -> dict:
        return fleet_metrics(self.central, links=self.links,
                             transport_rejected=sum(e.rejected for e in self.endpoints.values()) +
                             self.central_endpoint.rejected)
