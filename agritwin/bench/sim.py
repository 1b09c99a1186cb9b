"""Milliseconds per rendered camera frame and field load time, for a 6-row field and a 1 ha field."""

from __future__ import annotations

import platform
import resource
import time

import numpy as np
from agritwin import cli_args

MAX_BENCH_ROBOTS = 16


def add_arguments(parser) -> None:
    parser.add_argument("--frames", type=cli_args.count, default=150, help="frames rendered per field (default 150)")
    parser.add_argument("--speed", type=cli_args.positive_float, default=0.5, help="robot speed between frames, m/s (default 0.5)")
    parser.add_argument("--robots", type=cli_args.non_negative_int, default=0,
                        help="instead: closed-loop run of N robots (1-16) on the field of scenarios/four-robots.yaml "
                             "(widened to one row per robot beyond 4); real-time factor")
    parser.add_argument("--duration", type=cli_args.positive_float, default=20.0, help="with --robots: simulated seconds (default 20)")
    parser.add_argument("--workers", type=cli_args.non_negative_int, nargs="+", default=[0, 2],
                        help="with --robots: render worker counts to compare (default 0 2)")


def _bench_field(path: str, row: int, frames: int, speed_mps: float) -> dict:
    from agritwin.camera_model import CameraModel
    from agritwin.scenario import load_field_spec
    from agritwin.sim.camera import SimCamera, look_transform
    from agritwin.sim.field import build_field
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.setup import camera_params_for
    from agritwin.sim.world import World

    t0 = time.perf_counter()
    spec = load_field_spec(path)
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    world = World(field, LightingSpec())
    load_s = time.perf_counter() - t0
    # The camera a scenario gets by default: its effects (noise, vignetting, blur, JPEG) drawn by the seed.
    cam = SimCamera(world, CameraModel(), params=camera_params_for(world.appearance))
    y = row * spec.rows.spacing_m
    step = speed_mps / cam.model.fps
    times = []
    try:
        for k in range(frames):
            t = time.perf_counter()
            cam.render(look_transform(1.0 + k * step, y, 0.0))
            times.append(time.perf_counter() - t)
        shown, created = world.plants.shown, world.plants.bodies_created
    finally:
        world.close()
    ms = np.asarray(times[5:] or times) * 1000.0  # the first frames build the ground tiles
    return {"name": spec.name, "plants": len(field.plants), "load_s": load_s, "median_ms": float(np.median(ms)),
            "p95_ms": float(np.percentile(ms, 95)), "shown": shown, "bodies": created}


def bench_setup(args, workers: int):
    """The scenario and field of `--robots N` with `workers` render workers: scenarios/four-robots.yaml's first N
    robots, or beyond its 4 one robot on every other row of a field widened to hold them."""
    from agritwin.config import SCENARIOS_DIR
    from agritwin.errors import AgritwinError
    from agritwin.scenario import load_scenario

    scenario, field = load_scenario(SCENARIOS_DIR / "four-robots.yaml")
    if not 1 <= args.robots <= MAX_BENCH_ROBOTS:
        raise AgritwinError(f"--robots: 1..{MAX_BENCH_ROBOTS}, got {args.robots}")
    if args.robots <= len(scenario.robots):
        robots = scenario.robots[: args.robots]
    else:
        # A robot on every other row (neighbours would touch wheels), the field and its perimeter widened to hold them.
        spacing = field.rows.spacing_m
        count = 2 * args.robots
        top = field.rows.start[1] + (count - 1) * spacing + field.headland_width_m + 0.5
        xs = [pt[0] for pt in field.perimeter]
        ys = [pt[1] for pt in field.perimeter]
        field = field.model_copy(update={
            "rows": field.rows.model_copy(update={"count": count}),
            "perimeter": [(min(xs), min(ys)), (max(xs), min(ys)), (max(xs), top), (min(xs), top)]})
        template = scenario.robots[0]
        robots = [template.model_copy(update={"id": f"r{k + 1}", "start_row": 2 * k, "rows": [2 * k]})
                  for k in range(args.robots)]
    return scenario.model_copy(update={"robots": robots, "render_workers": workers}), field


def _bench_robots(args) -> int:
    from types import SimpleNamespace

    from agritwin.runner.simrun import run_scenario
    from agritwin.scenario import control_params

    scenario, _ = bench_setup(args, 0)
    print(f"machine: {platform.machine()}, {args.robots} robot(s), cameras 400x300 at {scenario.camera.fps:g} fps, "
          f"control {control_params(scenario).rate_hz:g} Hz, {args.duration:g} s simulated")
    # Warm-up: the on-board perception's numba kernels load from their cache once per process (~1-7 s), which
    # the first timed run would otherwise count; a 1 s run of one robot loads them and every import.
    warm, warm_field = bench_setup(SimpleNamespace(robots=1), 0)
    run_scenario(warm, warm_field, duration_s=1.0)
    print(f"{'render workers':>14} {'wall s':>8} {'real-time factor':>17}")
    for workers in args.workers:
        s, field = bench_setup(args, workers)
        m = run_scenario(s, field, duration_s=args.duration).metrics()["sim"]
        print(f"{workers:>14} {m['wall_time_s']:>8.2f} {m['real_time_factor']:>17.2f}", flush=True)
    return 0


def run(args) -> int:
    import cv2

    if args.robots:
        return _bench_robots(args)
    cv2.setNumThreads(1)
    print(f"machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}, "
          f"one process, TinyRenderer, 400x300")
    print(f"{'field':<12} {'plants':>8} {'load s':>7} {'ms/frame':>9} {'p95 ms':>7} {'drawn':>6} {'bodies':>7}")
    for path, row in (("assets/fields/demo-6rows.yaml", 2), ("assets/fields/hectare.yaml", 64)):
        r = _bench_field(path, row, args.frames, args.speed)
        print(f"{r['name']:<12} {r['plants']:>8} {r['load_s']:>7.2f} {r['median_ms']:>9.2f} {r['p95_ms']:>7.2f} "
              f"{r['shown']:>6} {r['bodies']:>7}")
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"peak memory: {rss_mb:.0f} MB (whole process)")
    return 0
