"""Headland traffic, the make-way move (issue 6): a robot parked shallow beside a deep neighbour stands on that
neighbour's way out; once it has nothing to do it must move aside (back into its finished row), or the neighbour
waits for ever. The harness is driven here with stand-in loops that drive straight lines, so the traffic rules
are tested on exact positions, without PyBullet."""

from types import SimpleNamespace

import numpy as np
from shapely.geometry import LineString

from agritwin.fleet.central import CentralParams
from agritwin.fleet.link import LinkParams
from agritwin.fleet.messages import RowSpec
from agritwin.fleet.robot_link import RobotLinkParams
from agritwin.robot.control import ControlParams
from agritwin.runner.fleet_run import FleetHarness, FleetPlan, HeadlandParams, headland_layout
from agritwin.runner.rtk import RtkParams
from agritwin.types import Pose2D

LENGTH_M, SPACING_M, HEADLAND_M = 6.0, 0.75, 3.5
DT_S = 0.1
SPEED_MPS = 1.0


def _row(k):
    return RowSpec(k, ((0.0, k * SPACING_M), (LENGTH_M, k * SPACING_M)))


class PathLoop:
    """What FleetHarness needs of an OnboardLoop: a released row is driven at SPEED_MPS along the straight line
    from where the robot stands to its turn, the row and on to its parking spot; a shift goes straight to the spot."""

    def __init__(self, robot_id, start_xy):
        self.robot_id, self.params = robot_id, ControlParams()
        self.mode, self.legs_completed = "wait", 0
        self.pose_estimate = Pose2D(*start_xy, 0.0)
        self.leg, self.shifts, self.released = None, [], []
        self._path, self._s, self._row_done = None, 0.0, False

    waiting = property(lambda self: self.mode == "wait")
    done = property(lambda self: self.mode == "done")

    def _on_line(self, spot_m):
        a, b = self.leg.centerline[-2], self.leg.centerline[-1]
        return b + (b - a) / np.linalg.norm(b - a) * spot_m

    def preview_turn(self, leg):
        line = leg.centerline
        goal = line[0] - (line[1] - line[0]) / np.linalg.norm(line[1] - line[0]) * self.params.entry_approach_m
        return SimpleNamespace(path=SimpleNamespace(points=np.array([self._on_line(self.params.exit_clearance_m),
                                                                     goal])))

    def _go(self, pts, mode, row_done):
        self._path, self._s, self._row_done, self.mode = LineString(pts), 0.0, row_done, mode

    def release(self, leg, *, park_m=None):
        here = [[self.pose_estimate.x_m, self.pose_estimate.y_m]]
        turn = self.preview_turn(leg).path.points if self.legs_completed else np.empty((0, 2))
        self.leg = leg
        self.released.append((leg.row_id, park_m))
        self._go(np.concatenate([here, turn, leg.centerline, [self._on_line(park_m)]]), "row", True)

    def shift(self, spot_m):
        self.shifts.append(spot_m)
        self._go([[self.pose_estimate.x_m, self.pose_estimate.y_m], self._on_line(spot_m)], "shift", False)

    def finish(self):
        self.mode = "done"

    def tick(self):
        if self._path is None:
            return
        self._s = min(self._s + SPEED_MPS * DT_S, self._path.length)
        at = self._path.interpolate(self._s)
        self.pose_estimate = Pose2D(at.x, at.y, 0.0)
        if self._s >= self._path.length:
            self._path, self.mode = None, "wait"
            self.legs_completed += self._row_done


# Exact reports (no noise, no outages): these tests are about the moves, not about position error.
EXACT_RTK = RtkParams(noise_sd_m=0.0, outage_interval_s=1e9)


def _run(assignments, starts, *, until_s, headland=HeadlandParams(), failures_s=None, rtk=EXACT_RTK, order=None,
         outages_s=None, telemetry_rate_hz=1.0, link=LinkParams(latency_s=0.0, jitter_s=0.0, loss=0.0)):
    """order: the robots in the order they step each tick (default sorted)."""
    plan = FleetPlan(assignments={r: [_row(k) for k in rows] for r, rows in assignments.items()},
                     crop_row={k: k for rows in assignments.values() for k in rows})
    harness = FleetHarness(plan, speed_mps=0.5, headland_width_m=HEADLAND_M,
                           link=link, outages_s=outages_s or {},
                           failures_s=failures_s or {},
                           rng=np.random.default_rng(0), central=CentralParams(release_ahead_rows=0, telemetry_rate_hz=telemetry_rate_hz),
                           robot=RobotLinkParams(), headland=headland, rtk=rtk)
    loops = {r: PathLoop(r, starts[r]) for r in assignments}
    log = []
    for k in range(int(until_s / DT_S)):
        now = k * DT_S
        harness.central_step(now)
        for r in order or sorted(loops):
            harness.robot_step(r, now, loops[r], loops[r].pose_estimate, truth=loops[r].pose_estimate)
        for r in sorted(loops):
            if not harness.failed(r, now):
                loops[r].tick()
        log.append({r: (loop.mode, loop.legs_completed, loop.pose_estimate) for r, loop in loops.items()})
        if all(loop.done or harness.failed(r, now) for r, loop in loops.items()):
            break
    return harness, loops, log


# The trap: r1 works row 1 then row 3; r2 only row 0, beside r1's row 1. r2's link is down for its first second,
# so r1 starts first and r2 waits; the tick after r1 parks deep, r2 (stepping first) is let go, parks shallow
# beside it, and stands on r1's way out. (Traffic sees r1 by its reports, here ten a second over a link without
# delay: with r1 stepping first, or reports a second apart, r1 would be off to row 3 before traffic could know it
# had parked, and no trap would arise.)
TRAP = ({"r1": [1, 3], "r2": [0]}, {"r1": (0.0, SPACING_M), "r2": (0.0, 0.0)})
TRAP_TIMING = {"order": ("r2", "r1"), "outages_s": {"r2": [(0.0, 1.0)]}, "telemetry_rate_hz": 10.0}


def test_an_idle_robot_parked_on_a_neighbours_way_out_backs_into_its_finished_row():
    layout = headland_layout(HeadlandParams(), headland_width_m=HEADLAND_M, control=ControlParams())
    deep, shallow = layout.park_m
    harness, loops, log = _run(*TRAP, until_s=120.0, **TRAP_TIMING)
    r1, r2 = loops["r1"], loops["r2"]
    assert r1.released[0] == (1, deep) and r2.released == [(0, shallow)]
    # r2 moved back into row 0, once, yield_after_s after r1 got stuck, to 1.5 m inside its end.
    assert r2.shifts == [-HeadlandParams().yield_retreat_m]
    assert harness.metrics()["headland_yields"] == {"r1": 0, "r2": 1}
    assert abs(r2.pose_estimate.x_m - (LENGTH_M - 1.5)) < 1e-9 and abs(r2.pose_estimate.y_m) < 1e-9
    # Then r1 went on to row 3, and the field was finished.
    assert [row for row, _ in r1.released] == [1, 3]
    assert r1.done and r2.done and harness.all_rows_done()
    # The move came once r1 had waited yield_after_s at its spot (first for r2 to drive by, then behind it).
    parked = next(k for k, entry in enumerate(log) if entry["r1"][:2] == ("wait", 1))
    moved = next(k for k, entry in enumerate(log) if entry["r2"][0] == "shift")
    assert (moved - parked) * DT_S >= HeadlandParams().yield_after_s - DT_S


def test_no_move_when_nobody_is_kept_waiting():
    # r2's row is two rows from r1's: parked side by side 1.5 m apart, nobody is in anyone's way.
    harness, loops, _ = _run({"r1": [1, 3], "r2": [5]}, {"r1": (0.0, SPACING_M), "r2": (0.0, 5 * SPACING_M)},
                             until_s=120.0)
    assert loops["r2"].shifts == [] and loops["r1"].shifts == []
    assert harness.all_rows_done()


def test_without_the_move_the_neighbour_never_leaves():
    harness, loops, _ = _run(*TRAP, until_s=120.0, headland=HeadlandParams(yield_after_s=1e9), **TRAP_TIMING)
    assert [row for row, _ in loops["r1"].released] == [1] and not harness.all_rows_done()


def test_a_robot_due_to_break_down_is_not_backed_into_its_row():
    """It would break down there, blocking the rows beside it for good; it stays parked (and its neighbour waits)."""
    harness, loops, _ = _run(*TRAP, until_s=60.0, failures_s={"r2": 30.0}, **TRAP_TIMING)
    assert loops["r2"].shifts == [] and harness.failed("r2", 60.0)
    assert loops["r2"].pose_estimate.x_m > LENGTH_M  # in the headland


def test_nobody_makes_way_for_a_robot_that_has_broken_down():
    # r1, parked and kept waiting while r2 drives row 0, breaks down before r2 parks beside it: r2, idle on r1's
    # old way out, has no reason to move.
    harness, loops, _ = _run(*TRAP, until_s=60.0, failures_s={"r1": 12.0}, **TRAP_TIMING)
    assert harness.failed("r1", 60.0) and loops["r1"].legs_completed == 1
    assert loops["r2"].released == [(0, headland_layout(HeadlandParams(), headland_width_m=HEADLAND_M,
                                                          control=ControlParams()).park_m[1])]
    assert loops["r2"].shifts == []


def test_noisy_reports_with_outages_keep_robots_apart_and_finish_the_field():
    """Default RTK reports (2 cm noise, latency) with outages every 20 s on average: the margins widen (here r2
    waits and parks deep instead of shallow: no trap arises), the field is finished and the robots never come
    within the clearance of each other."""
    harness, _, log = _run(*TRAP, until_s=150.0, rtk=RtkParams(outage_interval_s=20.0))
    assert harness.all_rows_done() and any(harness.gps[r].outages_s[0][0] < 100.0 for r in harness.gps)
    # In the headland (they start side by side on neighbouring rows, where the plan put them).
    gaps = [np.hypot(e["r1"][2].x_m - e["r2"][2].x_m, e["r1"][2].y_m - e["r2"][2].y_m) for e in log
            if max(e["r1"][2].x_m, e["r2"][2].x_m) > LENGTH_M]
    assert gaps and min(gaps) >= HeadlandParams().clearance_m
