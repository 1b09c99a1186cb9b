"""Where a closed-loop run's time goes: the runner's work split into rendering, physics, perception, estimation,
bookkeeping and IPC to render workers, as thread CPU time and wall time of the main process.

    PYTHONPATH=$PWD python benchmarks/tick_profile.py [--robots 4] [--duration 10] [--workers 0] [--cprofile OUT.prof]

Runs scenarios/four-robots.yaml (widened as `agritwin bench sim --robots N` widens it) after a 1 s warm-up run in
the same process (numba's cached kernels load once per process and would otherwise count as perception). The
split wraps the stages' entry points with timers (exclusive: a stage nested in another counts only for itself);
the wrappers cost ~1 µs a call, against cProfile's per-call overhead on every Python call, which inflates
Python-heavy stages. --cprofile also writes a cProfile (thread-time clock) of the same run for the detail.
"""

from __future__ import annotations

import argparse
import cProfile
import functools
import pstats
import time
from collections import defaultdict

# (module, attribute path, stage): each stage's entry points. Functions imported by name are patched where used.
PROBES = [
    ("agritwin.sim.camera", "SimCamera.render", "render: other (culling, fill, merge)"),
    ("agritwin.sim._pybullet", "p.getCameraImage", "render: TinyRenderer (getCameraImage)"),
    ("agritwin.sim.ground", "GroundRenderer.draw", "render: ground (warp, tiles)"),
    ("agritwin.sim.camera", "SimCamera._expose_classic", "render: exposure + noise"),
    ("agritwin.sim.camera", "SimCamera._expose", "render: exposure + noise"),
    ("agritwin.sim.plant_pool", "PlantPool.show", "render: plant pool (show/hide bodies)"),
    ("agritwin.sim.world", "World.step", "physics: per-step Python (odometry, slip)"),
    ("agritwin.sim._pybullet", "p.stepSimulation", "physics: stepSimulation"),
    ("agritwin.runner.onboard", "OnboardHarness.world_step", "sensors: per-step truth feed (HAL devices, valves)"),
    ("agritwin.robot.frame_perception", "detect_rows", "perception: detect_rows"),
    ("agritwin.robot.frame_perception", "row_guidance", "perception: row_guidance"),
    ("agritwin.perception.weeds", "detect_weeds", "perception: detect_weeds"),
    ("agritwin.robot.sprayer", "SprayController.step", "sprayer: tracking, scheduling"),
    ("agritwin.estimation.estimator", "PoseEstimator.step", "estimation: EKF, odometry, attitude"),
    ("agritwin.estimation.estimator", "PoseEstimator.gps", "estimation: EKF, odometry, attitude"),
    ("agritwin.robot.odometry", "WheelOdometer.update", "estimation: EKF, odometry, attitude"),
    ("agritwin.robot.attitude", "AttitudeEstimator.update", "estimation: EKF, odometry, attitude"),
    ("agritwin.robot.loop", "OnboardLoop.step", "control: mission loop"),
    ("agritwin.runner.onboard", "OnboardHarness.control_step", "control: tick (HAL reads, drive)"),
    ("agritwin.runner.simrun", "_record", "bookkeeping: scoring samples, damage, clearance"),
    ("agritwin.scoring.clearance", "RobotClearance.update", "bookkeeping: scoring samples, damage, clearance"),
    ("agritwin.sim.render_pool", "RenderPool.submit", "IPC: render workers (send, wait, receive)"),
    ("agritwin.sim.render_pool", "RenderPool.collect", "IPC: render workers (send, wait, receive)"),
]


class StageClock:
    """Exclusive thread-CPU and wall time per stage: time inside a nested stage is taken off its parent."""

    def __init__(self) -> None:
        self.cpu = defaultdict(float)
        self.wall = defaultdict(float)
        self.calls = defaultdict(int)
        self._stack: list[list] = []  # [stage, nested cpu, nested wall]

    def wrap(self, fn, stage: str):
        clock = self

        @functools.wraps(fn)
        def timed(*a, **k):
            frame = [stage, 0.0, 0.0]
            clock._stack.append(frame)
            c0, w0 = time.thread_time(), time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                dc, dw = time.thread_time() - c0, time.perf_counter() - w0
                clock._stack.pop()
                clock.cpu[stage] += dc - frame[1]
                clock.wall[stage] += dw - frame[2]
                clock.calls[stage] += 1
                if clock._stack:
                    clock._stack[-1][1] += dc
                    clock._stack[-1][2] += dw
        return timed


def install(clock: StageClock) -> None:
    import importlib

    for module, path, stage in PROBES:
        obj = importlib.import_module(module)
        *owners, name = path.split(".")
        for o in owners:
            obj = getattr(obj, o)
        setattr(obj, name, clock.wrap(getattr(obj, name), stage))


def bench_scenario(robots: int, workers: int):
    """The scenario and field `agritwin bench sim --robots N` runs."""
    from types import SimpleNamespace

    from agritwin.bench.sim import bench_setup

    return bench_setup(SimpleNamespace(robots=robots), workers)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--workers", type=int, default=0)
    ap.add_argument("--cprofile", default=None, help="also write a cProfile (thread time) here and print its top 40")
    args = ap.parse_args()
    from agritwin.runner.simrun import run_scenario

    scenario, field = bench_scenario(args.robots, args.workers)
    run_scenario(scenario, field, duration_s=1.0)  # warm-up: numba kernels, imports
    clock = StageClock()
    install(clock)
    prof = cProfile.Profile(time.thread_time) if args.cprofile else None
    c0, w0 = time.thread_time(), time.perf_counter()
    if prof:
        prof.enable()
    result = run_scenario(scenario, field, duration_s=args.duration)
    if prof:
        prof.disable()
    cpu, wall = time.thread_time() - c0, time.perf_counter() - w0
    sim = result.metrics()["sim"]
    print(f"{args.robots} robots, {args.workers} render workers, {sim['sim_time_s']:g} s simulated: wall {wall:.2f} s, "
          f"main-thread CPU {cpu:.2f} s, run's real-time factor {sim['real_time_factor']:.3f}")
    rest_cpu, rest_wall = cpu - sum(clock.cpu.values()), wall - sum(clock.wall.values())
    rows = sorted(clock.cpu.items(), key=lambda kv: -kv[1]) + [("rest (runner loop, setup, teardown)", rest_cpu)]
    print(f"{'stage':<52} {'CPU s':>7} {'CPU %':>6} {'wall s':>7} {'calls':>7}")
    for stage, c in rows:
        w = clock.wall.get(stage, rest_wall)
        print(f"{stage:<52} {c:>7.2f} {100 * c / cpu:>6.1f} {w:>7.2f} {clock.calls.get(stage, 0):>7}")
    if prof:
        prof.dump_stats(args.cprofile)
        pstats.Stats(args.cprofile).sort_stats("tottime").print_stats(40)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
