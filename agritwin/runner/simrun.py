"""One headless run: physics, cameras and on-board loops on one simulated clock.

Physics steps at its own rate (240 Hz); each camera ticks at its fps and each on-board loop at its control rate.
A camera frame is a pure function of the pose at its tick (and of the pose one frame earlier, for motion blur),
its stamp and its camera's noise key, so the runner keeps the poses of every tick and renders a frame only when
a loop reads it: at 15 fps and 10 Hz a third of the frames are never looked at, and robots that wait, turn,
park, are done or have failed read none (agritwin.robot.onboard reads the camera only when a tick uses it).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from agritwin.fleet.central import CentralParams
from agritwin.fleet.link import LinkParams
from agritwin.fleet.robot_link import RobotLinkParams
from agritwin.hal.interfaces import ManualClock
from agritwin.runner.fleet_run import FleetHarness, fleet_plan
from agritwin.runner.rtk import RtkParams
from agritwin.runner.onboard import OnboardHarness
from agritwin.runner.schedule import TickSchedule
from agritwin.robot.onboard import FRAME_MODES
from agritwin.robot.mission import Mission, RowLeg
from agritwin.model.trajectory import ROW_DONE_MARGIN_M, TRAJECTORY_COLUMNS, rows_done  # noqa: F401 (re-exported)
from agritwin.scoring.clearance import RobotClearance
from agritwin.scoring.follow import follow_stats, map_error_rms as score_map_error, row_sample
from agritwin.scenario import Scenario, control_params, robot_hal_config
from agritwin.sim.crop_damage import CropDamage
from agritwin.scoring.spray import ScoringParams, Trajectory, score_spraying
from agritwin.sim.field import FieldModel
from agritwin.sim.field_spec import FieldSpec
from agritwin.sim.setup import build_sim
from agritwin.sim.render_pool import CameraJob, RenderPool
from agritwin.sim.robot_urdf import agribot_urdf_path
from agritwin.sim.world import robot_base_poses, robot_ground_transform
from agritwin.types import Frame



@dataclass
class RobotRecord:
    robot_id: str
    damage: CropDamage
    samples: list[tuple] = field(default_factory=list)
    estimate_error_m: list[float] = field(default_factory=list)
    distance_m: float = 0.0
    max_along: dict[int, float] = field(default_factory=dict)


@dataclass(frozen=True)
class RunView:
    """What a run's observer (e.g. the mirror's feed) sees at each control tick: live objects, to read only."""

    field: FieldModel
    records: dict[str, RobotRecord]
    harnesses: dict[str, OnboardHarness]
    frames: dict[str, Frame]  # each robot's newest rendered frame
    missions: dict[str, Mission]
    fleet: Optional[FleetHarness]


@dataclass
class RunResult:
    scenario: Scenario
    field: FieldModel
    seed: int
    records: dict[str, RobotRecord]
    missions: dict[str, Mission]
    sim_time_s: float
    wall_time_s: float
    interrupted: bool
    all_done: bool
    fleet: Optional[dict] = None
    clearance: Optional["RobotClearance"] = None
    weeds: Optional[dict] = None  # per robot: the spraying score against the ground truth
    spray_logs: Optional[dict] = None  # per robot: the sprayer's log (SprayInterval), for the report

    def metrics(self) -> dict:
        robots = {}
        lengths = {r.index: r.length_m for r in self.field.rows}
        for rid, rec in self.records.items():
            ctes, heads = [], []
            for s in rec.samples:
                if s[11] is not None and s[12] is not None:
                    ctes.append(s[12])
                    heads.append(s[13])
            stats = follow_stats(np.asarray(ctes), np.asarray(heads)).as_dict()
            stats["map_error_rms_m"] = map_error_rms(self.field, rec.samples)
            # The weeds' plant indices (missed, wrong tank) are for the report, not for metrics.json.
            weeds = ({"weeds": {k: v for k, v in self.weeds[rid].items() if not k.endswith("_indices")}}
                     if self.weeds is not None else {})
            robots[rid] = {**stats, **weeds, "distance_m": round(rec.distance_m, 4),
                           "rows_completed": len(rows_done(rec.max_along, lengths)),
                           "rows_assigned": (len(self.missions[rid].legs) if self.fleet is None else
                                             self.fleet["robots"][rid]["rows_assigned"]),
                           "plants_damaged": len(rec.damage.damaged),
                           "damaged_plant_ids": sorted(rec.damage.damaged),
                           "pose_estimate_rms_m": round(float(np.sqrt(np.mean(np.square(rec.estimate_error_m)))), 6)
                           if rec.estimate_error_m else None}
        rtf = self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float("nan")
        extra = {}
        if self.fleet is not None:
            # The central unit counts the completions it was told of; the truth counts the rows really driven.
            done_by = [rows_done(rec.max_along, lengths) for rec in self.records.values()]
            drivers = {row: sum(1 for done in done_by if row in done) for row in lengths}
            extra["fleet"] = {**self.fleet, "rows": {**self.fleet["rows"],
                                                     "driven": sum(1 for n in drivers.values() if n >= 1),
                                                     "driven_twice": sum(1 for n in drivers.values() if n >= 2)}}
        if self.clearance is not None and len(self.records) > 1:
            extra["clearance"] = self.clearance.as_dict()
        return {**extra,
            "scenario": self.scenario.name, "seed": self.seed, "robots": robots,
            "sim": {"sim_time_s": round(self.sim_time_s, 4), "wall_time_s": round(self.wall_time_s, 3),
                    "real_time_factor": round(rtf, 3), "interrupted": self.interrupted, "all_done": self.all_done},
        }


def map_error_rms(fm: FieldModel, samples: list[tuple]) -> Optional[float]:
    """The robot's map error where it drove (scoring.follow.map_error_rms) from its scored samples (on a row)."""
    by_row: dict[int, list[tuple[float, float]]] = {}
    for s in samples:
        if s[11] is not None and s[12] is not None:
            by_row.setdefault(s[11], []).append((s[2], s[3]))
    rows = sorted(by_row)
    return score_map_error({r: np.asarray(by_row[r]) for r in rows},
                           planted={r: fm.rows[r].centerline for r in rows},
                           planned={r: fm.planned_rows[r].centerline for r in rows})


def build_missions(scenario: Scenario, fm: FieldModel) -> dict[str, Mission]:
    """Each robot's rows, alternating direction from its start so consecutive rows join in the headlands. A mission
    carries the rows as planned (the farm's map), never as planted."""
    missions = {}
    for spec in scenario.robots:
        legs = []
        for k, row in enumerate(spec.rows or [spec.start_row]):
            line = fm.planned_rows[row].centerline
            legs.append(RowLeg(row_id=row, centerline=line if k % 2 == 0 else line[::-1].copy()))
        missions[spec.id] = Mission(robot_id=spec.id, legs=tuple(legs), speed_mps=spec.speed_mps,
                                    headland_width_m=fm.spec.headland_width_m)
    return missions


def run_scenario(scenario: Scenario, field_spec: FieldSpec, *, seed: Optional[int] = None,
                 duration_s: Optional[float] = None,
                 progress: Optional[Callable[[float, float, float], None]] = None,
                 observer: Optional[Callable[[float, RunView], None]] = None,
                 winding_down: Optional[Callable[[], None]] = None,
                 should_stop: Optional[Callable[[], bool]] = None) -> RunResult:
    """should_stop: asked once a step; True ends the run early (`interrupted`), as a KeyboardInterrupt does.
    winding_down: called once the run loop has ended (normally or by KeyboardInterrupt), before the teardown and
    the scoring; the CLI shields itself from further signals there, so a signal arriving then can no longer cut the
    run's results short."""
    seed = scenario.seed if seed is None else seed
    duration = scenario.duration_s if duration_s is None else duration_s
    params = control_params(scenario)
    plan = None
    if scenario.fleet is not None:
        # Robots start where the coverage plan puts their first row; the rest comes from the central unit.
        plan = fleet_plan(field_spec, [r.id for r in scenario.robots])
        robots = [r.model_copy(update={"start_row": plan.crop_row[plan.first_row(r.id).row_id],
                                       "rows": [plan.crop_row[plan.first_row(r.id).row_id]]})
                  for r in scenario.robots]
        scenario = scenario.model_copy(update={"robots": robots})
    setup = build_sim(scenario, field_spec, seed=seed)
    world, fm = setup.world, setup.field
    missions = build_missions(scenario, fm)
    fleet = None
    if plan is not None:
        fs = scenario.fleet
        fleet = FleetHarness(
            plan, speed_mps=min(r.speed_mps for r in scenario.robots),
            max_speed_mps=max(r.speed_mps for r in scenario.robots), headland_width_m=fm.spec.headland_width_m,
            link=LinkParams(fs.link.latency_s, fs.link.jitter_s, fs.link.loss), outages_s=fs.outages_s,
            failures_s=fs.failures_s, rng=setup.fleet_rng,
            central=CentralParams(stale_after_s=fs.stale_after_s, lost_after_s=fs.lost_after_s,
                                  offline_after_s=fs.offline_after_s, telemetry_rate_hz=fs.telemetry_rate_hz,
                                  # Holding robots never use rows released in advance; releasing them would only
                                  # keep those rows from the others when their robot is lost.
                                  release_ahead_rows=(CentralParams.release_ahead_rows
                                                      if fs.offline_policy == "continue_released" else 0)),
            robot=RobotLinkParams(offline_policy=fs.offline_policy), control=params,
            rtk=RtkParams(**fs.rtk.model_dump()))
    clearance = RobotClearance()
    records = {rid: RobotRecord(rid, CropDamage(fm, r.wheel_contact_points())) for rid, r in setup.robots.items()}
    row_lines = {r.index: r.centerline for r in fm.rows}
    t0_sim = world.time_s
    ctl_period = 1.0 / params.rate_hz
    schedule = TickSchedule.from_rates(camera_fps=scenario.camera.fps, control_rate_hz=params.rate_hz)
    # Per robot: (stamp, transform at the newest camera tick, transform one tick before or None).
    tick_pose: dict[str, tuple[float, np.ndarray, Optional[np.ndarray]]] = {}
    rendered: dict[str, Frame] = {}
    clock = ManualClock(0.0)
    pool = _render_pool(scenario, setup) if scenario.render_workers > 0 else None
    submitted: dict[str, float] = {}

    def submit(rid: str) -> None:
        stamp, pose_t, before = tick_pose[rid]
        pool.submit(rid, pose_t, robot_base_poses(world), stamp_s=stamp, t_world_robot_before=before)
        submitted[rid] = stamp

    def frame_source(rid: str) -> Callable[[], Optional[Frame]]:
        def latest() -> Optional[Frame]:
            if rid not in tick_pose:
                return None
            stamp, pose_t, before = tick_pose[rid]
            frame = rendered.get(rid)
            if frame is None or frame.stamp_s != stamp:
                if pool is None:
                    rgb = setup.cameras[rid].render(pose_t, stamp_s=stamp, t_world_robot_before=before)
                else:
                    if submitted.get(rid) != stamp:
                        submit(rid)
                    rgb = pool.collect(rid)
                frame = Frame(rgb=rgb, stamp_s=stamp, camera_id=rid)
                rendered[rid] = frame
            return frame
        return latest

    harnesses = {}
    for spec in scenario.robots:
        rid = spec.id
        harnesses[rid] = OnboardHarness(
            setup.robots[rid], missions[rid], setup.believed_start_poses[rid], frame_source=frame_source(rid), clock=clock,
            camera=setup.cameras[rid].model, hal_config=robot_hal_config(scenario, field_spec, spec),
            transport=scenario.transport, rng=setup.hal_rngs[rid], spraying=scenario.spraying, control=params,
            dispatched=plan is not None, turn_zone_m=fleet.layout.turn_zone_m if fleet is not None else None)
    loops = {rid: h.loop for rid, h in harnesses.items()}
    last_xy = {rid: np.array([r.pose().x_m, r.pose().y_m]) for rid, r in setup.robots.items()}
    view = RunView(fm, records, harnesses, rendered, missions, fleet)
    wall0 = time.perf_counter()
    interrupted = False
    t = 0.0
    try:
        while not schedule.ended(t, duration):
            if should_stop is not None and should_stop():
                interrupted = True
                break
            if schedule.camera_due(t):
                for rid, robot in setup.robots.items():
                    last = tick_pose.get(rid)
                    tick_pose[rid] = (t, robot_ground_transform(world, robot), None if last is None else last[1])
                if pool is not None and schedule.control_takes_next_frame():
                    # The next control tick takes this frame: render it in the workers while physics steps on.
                    for rid in setup.robots:
                        if (fleet is None or not fleet.failed(rid, t)) and loops[rid].mode in FRAME_MODES:
                            submit(rid)
            if schedule.control_due(t):
                for rid, robot in setup.robots.items():
                    if fleet is not None:
                        fleet.robot_step(rid, t, loops[rid], harnesses[rid].estimated_pose(), truth=robot.pose())
                        if fleet.failed(rid, t):
                            robot.set_velocity_command(0.0, 0.0)
                            continue
                    cmd = harnesses[rid].control_step(t, ctl_period)
                    _record(records[rid], t, robot, cmd, row_lines, last_xy, harnesses[rid].estimated_pose())
                if fleet is not None:
                    fleet.central_step(t)
                clearance.update([(r.pose(), r.geometry) for r in setup.robots.values()])
                if observer is not None:
                    observer(t, view)
                alive = [rid for rid in loops if fleet is None or not fleet.failed(rid, t)]
                if all(loops[rid].done for rid in alive):
                    break
                if progress is not None:
                    progress(t, duration, time.perf_counter() - wall0)
            world.step()
            t = world.time_s - t0_sim
            clock.set(t)
            for h in harnesses.values():
                h.world_step(t, world.dt_s)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if winding_down is not None:
            winding_down()
        wall = time.perf_counter() - wall0
        for h in harnesses.values():
            h.close()
        if pool is not None:
            pool.close()
        setup.close()
    weeds = spray_logs = None
    if scenario.spraying:
        weeds = {rid: spray_score(fm, records[rid], harnesses[rid]) for rid in records}
        spray_logs = {rid: list(harnesses[rid].spray.sprayer.log) for rid in records}
    return RunResult(scenario=scenario, field=fm, seed=seed, records=records, missions=missions, sim_time_s=t,
                     wall_time_s=wall, interrupted=interrupted, all_done=all(l.done for l in loops.values()),
                     fleet=fleet.metrics() if fleet is not None else None, clearance=clearance, weeds=weeds,
                     spray_logs=spray_logs)


def spray_score(fm: FieldModel, rec: RobotRecord, harness: OnboardHarness) -> dict:
    """Every spray of the run against the truth (the true trajectory at the control rate), plus the tank events."""
    samples = rec.samples
    if len(samples) < 2:
        return {}
    traj = Trajectory(np.array([s[0] for s in samples]), np.array([(s[2], s[3]) for s in samples]),
                      np.array([s[4] for s in samples]))
    sprayer = harness.spray.sprayer
    score = score_spraying(fm.plants, traj, sprayer.log, nozzle=sprayer.nozzle, params=ScoringParams(), detail=True)
    score["tank_events"] = [f"{t:.1f} s: {e}" for t, e in sprayer.events]
    score["tanks_left_l"] = {k: round(v, 4) for k, v in harness.robot.tanks.levels_l().items()}
    return score


def _render_pool(scenario: Scenario, setup) -> RenderPool:
    jobs = []
    for rid, robot in setup.robots.items():
        cam = setup.cameras[rid]
        jobs.append(CameraJob(robot_id=rid, model=cam.model, params=cam.params, noise_key=cam.noise_key,
                              urdf_path=str(agribot_urdf_path(robot.geometry)),
                              spawn_z_m=robot.geometry.chassis_centre_height_m))
    return RenderPool(setup.field, scenario.lighting, jobs, workers=scenario.render_workers,
                      appearance=setup.world.appearance)


def _record(rec: RobotRecord, t: float, robot, cmd, row_lines, last_xy, estimate) -> None:
    pose = robot.pose()
    rec.estimate_error_m.append(math.hypot(estimate.x_m - pose.x_m, estimate.y_m - pose.y_m))
    xy = np.array([pose.x_m, pose.y_m])
    rec.distance_m += float(np.linalg.norm(xy - last_xy[rec.robot_id]))
    last_xy[rec.robot_id] = xy
    rec.damage.update(xy, robot.wheel_contact_points())
    cte = head = None
    # "exit" drives the last stretch of the row before the headland: still on the row while over it.
    row_id = cmd.row_id if cmd.mode in ("row", "exit") else None
    if row_id is not None:
        scored = row_sample(xy, pose.yaw_rad, row_lines[row_id])
        if scored.cte_m is not None:
            cte, head = scored.cte_m, scored.heading_rad
            rec.max_along[row_id] = max(rec.max_along.get(row_id, 0.0), scored.progress_m)
    g = cmd.guidance
    rec.samples.append((
        round(t, 4), rec.robot_id, pose.x_m, pose.y_m, pose.yaw_rad,
        g.lateral_offset_m if g else None, g.heading_error_rad if g else None, g.confidence if g else None,
        cmd.speed_mps, cmd.yaw_rate_radps, cmd.mode, row_id, cte, head,
    ))
