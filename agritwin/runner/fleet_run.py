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
from shapely.geometry import LineString, Point
from shapely.ops import substring

from agritwin.errors import ProtocolError
from agritwin.fleet.central import CentralParams, CentralUnit, rows_from_plan
from agritwin.fleet.fleet_metrics import fleet_metrics
from agritwin.fleet.link import DuplexLink, LinkParams
from agritwin.fleet.messages import RowSpec, wire_mode
from agritwin.fleet.plan import plan_dict, plan_field
from agritwin.fleet.robot_link import RobotLinkAgent, RobotLinkParams
from agritwin.fleet.traffic import Grant, HeardReport, could_be, grants_since, margin_m
from agritwin.fleet.transport import CentralEndpoint, RobotEndpoint
from agritwin.robot.control import ControlParams
from agritwin.robot.mission import MissionError, RowLeg
from agritwin.runner.rtk import RtkParams, RtkReporter
from agritwin.sim.field_spec import FieldSpec
from agritwin.types import Pose2D

# The loop's "wait" (parked in the headland, for the next row) is the protocol's "hold"; moving into and out of the
# parking spot are headland manoeuvres.
# Legs joined by a headland turn run in opposite directions: a released row pointing the same way is reversed.
SAME_DIRECTION_COS = 0.0


@dataclass(frozen=True)
class HeadlandParams:
    """Headland traffic. A robot about to start a row reserves the path it will drive until it waits again: out of
    its parking spot, the headland turn, the row, and on to its next parking spot. The reservation must keep
    clearance_m (centre to centre) from every other robot's position and reserved path, else the robot keeps waiting
    and retries next tick. A robot's own position is its own report (runner/rtk.py: an RTK fix carried by
    odometry); another robot's is the newest report the central unit has received from it over its lossy link
    (`HeardReport`): the clearance is widened by both reports' error bounds and by where the other may have driven
    since its report was stamped: along the paths granted to it since (and the one it was driving then), as far as
    age × top speed takes it (agritwin/fleet/traffic.py).
    clearance_m: the agribot's outer width (0.75 m track + 0.08 m tyre) plus 0.07 m for path-tracking error; it is
    more than the 0.75 m row spacing, so robots never work neighbouring rows side by side (they would touch).
    Parking: a robot waits on its row's line, deep in the headland (its far end edge_margin_m inside the headland's
    outer edge), or park_stagger_m shallower when a neighbour is parked deep (a robot is wider than the row spacing,
    so neighbours parked side by side would touch; staggered by more than a robot's length, they do not); turns are
    kept clearance_m + park_error_m short of the shallow spot (HeadlandLayout.turn_zone_m), so parked robots block no
    turn.
    Making way: a robot parked shallow beside a deep neighbour stands on that neighbour's way out, and if it then has
    nothing to do it would stay there for good. So a robot kept waiting yield_after_s by a waiting robot standing on
    its path gets it moved: along its own row's line to another of its spots (back into the row it has just done,
    yield_retreat_m inside the row end, which is done and which it straddles; or its deep or shallow parking spot)
    that is off the waiting robot's path and clear of everyone."""

    clearance_m: float = 0.9
    own_start_m: float = 0.9  # path near the robot's own position is where it already is: not checked
    # Staggered neighbours on 0.75 m rows must not only not overlap (the 0.6 m chassis) but pass the traffic check:
    # centres sqrt(0.75² + 0.9²) = 1.17 m apart, over clearance_m + both fixes' bounds (1.02 m) with 0.15 m for parking
    # off the spot (at 0.75 a robot could not take the shallow spot beside a deep neighbour parked a few cm long).
    park_stagger_m: float = 0.9
    edge_margin_m: float = 0.05
    # A robot parks where its odometry says, which may be a few decimetres short along its row (wheel slip): the
    # turns keep that much further from the parking spots.
    park_error_m: float = 0.25
    # Trimming a reservation to what is still ahead: search this far ahead of the last progress, in these steps,
    # for the point nearest the robot, accepted when the robot is that close to it (else the robot is off its
    # path: keep the whole reservation).
    progress_window_m: float = 1.0
    progress_step_m: float = 0.05
    progress_match_m: float = 0.3
    yield_after_s: float = 5.0
    # Centre this far inside the row end: the robot clear of every turn (turns stay beyond the exit point).
    yield_retreat_m: float = 1.5

    def __post_init__(self) -> None:
        if not self.clearance_m > 0 or self.own_start_m < 0:
            raise ProtocolError(f"headland: clearance_m must be > 0 and own_start_m >= 0, got {self.clearance_m}, "
                                f"{self.own_start_m}")
        if self.park_stagger_m < 0 or self.edge_margin_m < 0 or self.park_error_m < 0:
            raise ProtocolError("headland: park_stagger_m, edge_margin_m and park_error_m must be >= 0")
        if not (self.yield_after_s > 0 and self.yield_retreat_m > 0):
            raise ProtocolError(f"headland: yield_after_s and yield_retreat_m must be > 0, got {self.yield_after_s}, "
                                f"{self.yield_retreat_m}")


@dataclass(frozen=True)
class HeadlandLayout:
    """Where robots park (distances beyond the mapped row end, deepest first) and how far turns may reach; parking
    is off (park_m empty, turn_zone_m None) when the headland is too narrow for turns and parked robots both."""

    park_m: tuple[float, ...]
    turn_zone_m: Optional[float]


def headland_layout(params: HeadlandParams, *, headland_width_m: float, control: ControlParams,
                    position_error_m: float = 0.0) -> HeadlandLayout:
    """position_error_m: what the reported positions of two robots may together be off by (their fixes' bounds)."""
    deep = headland_width_m - control.robot_half_length_m - params.edge_margin_m
    shallow = deep - params.park_stagger_m
    zone = shallow - params.clearance_m - position_error_m - params.park_error_m
    # A turn needs the exit stretch and at least a U of the smallest radius inside the zone.
    if zone < control.exit_clearance_m + control.min_turn_radius_m:
        return HeadlandLayout(park_m=(), turn_zone_m=None)
    return HeadlandLayout(park_m=(deep, shallow), turn_zone_m=zone)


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
                 rng: np.random.Generator, central: CentralParams, robot: RobotLinkParams,
                 headland: HeadlandParams = HeadlandParams(), control: ControlParams = ControlParams(),
                 rtk: RtkParams = RtkParams(), max_speed_mps: Optional[float] = None) -> None:
        """max_speed_mps: the fastest any robot drives (default speed_mps): how far one may have got since its
        last report reached the central unit."""
        self.plan = plan
        self.headland = headland
        self.rtk = rtk
        self.max_speed_mps = speed_mps if max_speed_mps is None else max_speed_mps
        if not self.max_speed_mps >= speed_mps > 0:
            raise ProtocolError(f"fleet: need max_speed_mps >= speed_mps > 0, got {self.max_speed_mps}, {speed_mps}")
        self.layout = headland_layout(headland, headland_width_m=headland_width_m, control=control,
                                      position_error_m=2 * rtk.fix_bound_m)
        # Each robot's own report (what it knows of itself, now) and its bound.
        self._own: dict[str, Point] = {}
        self._own_bound_m: dict[str, float] = {}
        # The paths granted to each robot (rows and make-way moves) since its newest report the central unit has:
        # where it may have gone since (fleet.traffic.could_be).
        self._grant_log: dict[str, list[Grant]] = {r: [] for r in sorted(plan.assignments)}
        self._to_world: dict[str, tuple[Pose2D, Pose2D]] = {}
        self._reserved: dict[str, LineString] = {}
        self._full_path: dict[str, LineString] = {}  # each robot's last reservation, as it was made
        self._progress_m: dict[str, float] = {}  # how far along it the robot has got
        self.blocked_ticks: dict[str, int] = {r: 0 for r in sorted(plan.assignments)}
        # A robot kept waiting by traffic: since when, and the path it wanted (its first choice).
        self._blocked_since: dict[str, float] = {}
        self._wanted: dict[str, LineString] = {}
        self.yields: dict[str, int] = {r: 0 for r in sorted(plan.assignments)}  # make-way moves per robot
        # Robots that have sent their last report (done with the field, or about to break down): nothing new goes
        # out, what is unacknowledged is retransmitted until it is, and then the robot finishes (or fails).
        self._signed_off: set[str] = set()
        ids = sorted(plan.assignments)
        self.links = {r: DuplexLink.create(LinkParams(link.latency_s, link.jitter_s, link.loss,
                                                      tuple(map(tuple, outages_s.get(r, ())))), g)
                      for r, g in zip(ids, rng.spawn(len(ids)))}
        # Spawned after the links' generators, so the links draw what they drew before positions were reported.
        self.gps = {r: RtkReporter(rtk, rng=g) for r, g in zip(ids, rng.spawn(len(ids)))}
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

    def _breaking_down(self, robot_id: str, now: float, loop) -> bool:
        """A scheduled breakdown happens at the robot's first headland stop from its time on, once the central unit
        has its completions (a robot dead in the middle of a row would block that row for every other robot, and
        one dead with a completion unreported would have its row driven twice: cases the central unit cannot
        handle). Until then the robot starts no new row."""
        t = self.failures_s.get(robot_id)
        return t is not None and robot_id not in self._failed and now >= t and loop.waiting

    def robot_step(self, robot_id: str, now: float, loop, pose, *, truth: Pose2D) -> None:
        """Before the robot's loop steps: messages in, row dispatch at the headland, telemetry and messages out.
        pose: the robot's own estimate. truth: where the robot really is, seen only by its RTK receiver model: the
        robot reports (in telemetry, and to headland traffic) its RTK fix carried to now by odometry, with an error
        bound. The on-board estimate alone can be decimetres off across the row after a row (the loop follows the
        crop by vision and corrects odometry only at row ends): two robots 0.75 m apart must not be put side by
        side on it."""
        est = loop.pose_estimate or pose
        report = self.gps[robot_id].step(now, truth, est)
        where = Pose2D(report.x_m, report.y_m, report.yaw_rad)
        self._own[robot_id] = Point(where.x_m, where.y_m)
        self._own_bound_m[robot_id] = report.error_bound_m
        # The loop plans in its own odometry frame: its paths are carried into the reported position's frame.
        self._to_world[robot_id] = (est, where)
        if loop.waiting or loop.done:
            self._reserved.pop(robot_id, None)
        elif robot_id in self._reserved:
            self._trim_reservation(robot_id)
        if self.failed(robot_id, now):
            return
        agent, endpoint = self.agents[robot_id], self.endpoints[robot_id]
        for msg in endpoint.poll(now):
            agent.receive(msg, now)
        breaking = self._breaking_down(robot_id, now, loop)
        if breaking and loop.legs_completed == self._reported[robot_id] and self._confirmed(agent):
            self._failed[robot_id] = now
            self._blocked_since.pop(robot_id, None)  # it waits for nothing any more: nobody makes way for it
            return
        if loop.waiting:
            if loop.legs_completed > self._reported[robot_id] and agent.current_row is not None:
                agent.complete_row(agent.current_row)
                self._reported[robot_id] = loop.legs_completed
            decision = None if breaking else agent.next_action(now)
            if decision is not None and decision.action == "start":
                self._dispatch(robot_id, now, loop, agent)
            else:
                self._blocked_since.pop(robot_id, None)
            # Out of rows, the robot waits parked: rows of a robot that gets lost may still come its way. The run
            # (not the robot) knows when the field is done.
            finishing = (decision is not None and decision.action == "done" and agent.mission is not None
                         and self.all_rows_done())
            if (finishing or breaking) and robot_id not in self._signed_off:
                self._signed_off.add(robot_id)
                agent.queue_telemetry(now, x_m=where.x_m, y_m=where.y_m, heading_rad=pose.yaw_rad,
                                      mode="done" if finishing else wire_mode(loop.mode),
                                      error_bound_m=report.error_bound_m)
            if finishing and self._confirmed(agent):
                loop.finish()
            elif loop.waiting and not breaking and loop.legs_completed > 0:
                self._make_way(robot_id, now, loop)
        mission = agent.mission
        # A robot that has signed off sends nothing new (a run ends when all are done, and a robot that breaks
        # down stops talking: a report then in flight would never arrive), only retransmits what is unacknowledged:
        # with a new report every second, a lossy link would seldom see none unacknowledged.
        if mission is not None and robot_id not in self._signed_off and now >= self._next_telemetry_s[robot_id]:
            agent.queue_telemetry(now, x_m=where.x_m, y_m=where.y_m, heading_rad=pose.yaw_rad,
                                  mode=wire_mode(loop.mode), error_bound_m=report.error_bound_m)
            self._next_telemetry_s[robot_id] = now + 1.0 / mission.telemetry_rate_hz
        for msg in agent.outgoing(now):
            endpoint.send(msg, now)

    def _confirmed(self, agent) -> bool:
        """The central unit has the robot's completions and has acknowledged every message it sent: until then it
        keeps reporting (a run ends when every robot is done, and a robot that breaks down stops talking: a message
        still in flight would be lost with it)."""
        return agent.unacked == 0 and all(self.central.completed_by.get(r) for r in agent.completed)

    def _dispatch(self, robot_id: str, now: float, loop, agent) -> None:
        """Start the first startable row (in the agent's order) whose path is clear, parking at its end as deep as
        is clear; else wait for the next tick. At its start a robot stands on its first row: that one or none."""
        startable = [r for r in agent.order if r not in agent.started and agent.may_start(r, now)]
        wanted = None
        for row_id in startable[:1] if loop.legs_completed == 0 else startable:
            leg = self._leg(robot_id, agent.rows[row_id])
            for park_m in self.layout.park_m or (None,):
                try:
                    path = self._reservation(robot_id, loop, leg, park_m)
                except MissionError:
                    break  # no turn fits from where the robot stands to this row: try the next row
                if not self._clear(robot_id, path, now):
                    if wanted is None:
                        wanted = path
                    continue
                agent.start_row(row_id, now)
                loop.release(leg, park_m=park_m)
                self._last_leg[robot_id] = leg
                self._reserve(robot_id, path, now)
                return
        self.blocked_ticks[robot_id] += 1
        if wanted is None:
            self._blocked_since.pop(robot_id, None)
        else:
            self._blocked_since.setdefault(robot_id, now)
            self._wanted[robot_id] = wanted

    def _make_way(self, robot_id: str, now: float, loop) -> None:
        """Move this waiting robot out of the way of the robots it has kept waiting yield_after_s, to the first of
        its spots off the paths of all robots kept waiting that long, whose way there is clear; if none, it stays.
        A robot due to break down is never backed into a row: it would break down there and block the rows beside."""
        h = self.headland
        here = self._own[robot_id]
        kept = [r for r in sorted(self._blocked_since)
                if r != robot_id and now - self._blocked_since[r] >= h.yield_after_s]
        # A wanted path starts where its robot stood when it asked (its own report then): that part is not in the way.
        gaps = {r: self._gap_m(robot_id, self.heard(r).bound_m) for r in kept}
        if not any(self._wanted[r].difference(Point(self._wanted[r].coords[0]).buffer(h.own_start_m)).distance(here)
                   < gaps[r] for r in kept):
            return
        waiting = [self._wanted[r] for r in kept]
        line = self._last_leg[robot_id].centerline
        end, end_dir = line[-1], (line[-1] - line[-2]) / np.linalg.norm(line[-1] - line[-2])
        retreat = () if robot_id in self.failures_s else (-h.yield_retreat_m,)
        for spot_m in retreat + self.layout.park_m:
            spot = Point(*(end + end_dir * spot_m))
            if spot.distance(here) < h.clearance_m or any(
                    w.distance(spot) < gaps[r] + h.park_error_m for r, w in zip(kept, waiting)):
                continue
            move = LineString([(here.x, here.y), (spot.x, spot.y)])
            if not self._clear(robot_id, move, now):
                continue
            loop.shift(spot_m)
            self._reserve(robot_id, move, now)
            self.yields[robot_id] += 1
            return

    def _reserve(self, robot_id: str, path: LineString, now: float) -> None:
        """The robot is on its way along path: reserved whole, trimmed as it drives; it waits for nothing now (a
        path it wanted was from where it was)."""
        self._reserved[robot_id] = self._full_path[robot_id] = path
        here = self._own[robot_id]
        # A first row's path starts at the row start; the robot sets off from where it stands.
        if Point(path.coords[0]).distance(here) > 0.0:
            path = LineString([(here.x, here.y)] + list(path.coords))
        self._grant_log[robot_id].append(Grant(now, path, self._own_bound_m[robot_id]))
        self._progress_m[robot_id] = 0.0
        self._blocked_since.pop(robot_id, None)

    def _reservation(self, robot_id: str, loop, leg: RowLeg, park_m: Optional[float]) -> LineString:
        """The path from where the robot waits (back out of its parking spot), through the turn and the row to its
        next waiting spot: park_m beyond the row's end, or the exit point."""
        line = leg.centerline
        end_dir = (line[-1] - line[-2]) / np.linalg.norm(line[-1] - line[-2])
        beyond = max(loop.params.exit_clearance_m, park_m or 0.0)
        # Turn and row as the loop will drive them, in its odometry frame (it follows the row by vision, so the
        # row itself is where the map says; the turn is where odometry takes the robot).
        ahead = [line, (line[-1] + end_dir * beyond)[None]]
        if loop.legs_completed == 0:
            return LineString(np.concatenate(ahead))
        here = self._own[robot_id]
        turn = self._in_world(robot_id, loop.preview_turn(leg).path.points)
        return LineString(np.concatenate([np.array([[here.x, here.y]]), turn] + ahead))

    def _in_world(self, robot_id: str, pts: np.ndarray) -> np.ndarray:
        est, where = self._to_world[robot_id]
        d = where.yaw_rad - est.yaw_rad
        c, s_ = math.cos(d), math.sin(d)
        rel = np.asarray(pts) - (est.x_m, est.y_m)
        return rel @ np.array([[c, s_], [-s_, c]]) + (where.x_m, where.y_m)

    def _trim_reservation(self, robot_id: str) -> None:
        """Free the part of a robot's reserved path it has driven: a reservation held whole until the robot parks
        would keep its neighbours off the headland it has long left. Progress only moves forward, found near the
        last progress (the path doubles back on itself where the robot reverses out of its parking spot)."""
        h = self.headland
        path, done_m = self._full_path[robot_id], self._progress_m.get(robot_id, 0.0)
        here = self._own[robot_id]
        ahead = np.arange(done_m, min(done_m + h.progress_window_m, path.length), h.progress_step_m)
        if len(ahead) == 0:
            return
        d = [path.interpolate(a).distance(here) for a in ahead]
        k = int(np.argmin(d))
        if d[k] > h.progress_match_m or ahead[k] <= done_m:
            return
        self._progress_m[robot_id] = float(ahead[k])
        self._reserved[robot_id] = substring(path, float(ahead[k]), path.length)

    def _gap_m(self, robot_id: str, other_bound_m: float) -> float:
        """Centre-to-centre distance a robot must keep from another, judged on their reports: the clearance plus
        what each report may be off by."""
        return self.headland.clearance_m + self._own_bound_m.get(robot_id, self.rtk.fix_bound_m) + other_bound_m

    def heard(self, robot_id: str) -> HeardReport:
        """What the central unit has heard of a robot's position (see HeadlandParams)."""
        t = self.central.robots[robot_id].newest
        if t is None:
            # Not heard from yet: it stands where the plan put it, at its first row's start, until granted a path.
            start = self.plan.first_row(robot_id).waypoints[0]
            return HeardReport(Point(start), self.rtk.fix_bound_m, 0.0, parked=True)
        bound = self.rtk.fix_bound_m if t.error_bound_m is None else t.error_bound_m
        return HeardReport(Point(t.x_m, t.y_m), bound, t.stamp_s, parked=t.mode in ("hold", "done"))

    def _clear(self, robot_id: str, path: LineString, now: float) -> bool:
        h = self.headland
        here = self._own[robot_id]
        # Leaving one's own spot is always allowed (the robot is there already): check the path beyond it.
        ahead = path.difference(here.buffer(h.own_start_m)) if h.own_start_m > 0 else path
        if ahead.is_empty:
            return True
        for other in sorted(self.plan.assignments):
            if other == robot_id:
                continue
            heard = self.heard(other)
            gap = self._gap_m(robot_id, heard.bound_m)
            region = could_be(heard, self._grant_log[other], now, max_speed_mps=self.max_speed_mps)
            # Each piece of the region carries its own bound: keep the clearance and this robot's bound from it.
            if margin_m(region, ahead) < self._gap_m(robot_id, 0.0):
                return False
            reserved = self._reserved.get(other)
            if reserved is not None and ahead.distance(reserved) < gap:
                return False
        return True

    def central_step(self, now: float) -> None:
        for msg in self.central_endpoint.poll(now):
            self.central.receive(msg, now)
        for r, log in self._grant_log.items():
            newest = self.central.robots[r].newest
            if newest is not None and len(log) > 1:
                log[:] = grants_since(log, newest.stamp_s)  # older grants say nothing the newest report does not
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
        out = fleet_metrics(self.central, links=self.links,
                            transport_rejected=sum(e.rejected for e in self.endpoints.values()) +
                            self.central_endpoint.rejected)
        # Control ticks each robot was held at the headland because its path was not clear.
        out["headland_blocked_ticks"] = dict(self.blocked_ticks)
        out["headland_yields"] = dict(self.yields)
        return out
