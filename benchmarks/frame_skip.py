"""Renders nobody reads: the fleet scenario of tests/runner/test_fleet_run.py (two robots, r2's link down from 2 s,
so it waits) run with the camera read only on ticks that use a frame (this branch) and read on every control tick
(as before), back to back in one process. Prints per mode: wall and CPU seconds, camera renders, and whether the
trajectories and metrics are identical (they must be: a frame depends only on its pose, stamp and noise key).

    PYTHONPATH=. python benchmarks/frame_skip.py [--duration 200] [--modes every skip]

With PYTHONPATH at a checkout without the lazy read (main before i22a) mode `every` is that checkout's run.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "runner"))


def run(mode: str, duration_s: float) -> dict:
    import agritwin.robot.onboard as onboard
    from agritwin.runner.simrun import run_scenario
    from agritwin.scenario import load_scenario
    from agritwin.sim import camera
    from test_fleet_run import SCENARIO

    renders = [0]
    real_render = camera.SimCamera.render

    def counted(self, *a, **k):
        renders[0] += 1
        return real_render(self, *a, **k)

    lazy = getattr(onboard, "_ReadOnce", None)
    camera.SimCamera.render = counted
    if mode == "every" and lazy is not None:
        class Eager(lazy):
            def __init__(self, read):
                super().__init__(read)
                self()
        onboard._ReadOnce = Eager
    try:
        path = Path(tempfile.mkdtemp()) / "scenario.yaml"
        path.write_text(yaml.safe_dump({**SCENARIO, "duration_s": duration_s}))
        scenario, field = load_scenario(path)
        w0, c0 = time.perf_counter(), time.process_time()
        result = run_scenario(scenario, field)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    finally:
        camera.SimCamera.render = real_render
        if lazy is not None:
            onboard._ReadOnce = lazy
    metrics = result.metrics()
    sim = metrics.pop("sim")
    samples = repr({rid: rec.samples for rid, rec in result.records.items()})
    return {"mode": mode, "wall_s": round(wall, 1), "cpu_s": round(cpu, 1), "sim_s": sim["sim_time_s"],
            "renders": renders[0], "rows_completed": metrics["fleet"]["rows"]["completed"],
            "samples_sha1": hashlib.sha1(samples.encode()).hexdigest()[:12],
            "metrics_sha1": hashlib.sha1(json.dumps(metrics, sort_keys=True, default=str).encode()).hexdigest()[:12]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=200.0, help="simulated seconds at most (default 200)")
    ap.add_argument("--modes", nargs="+", choices=("every", "skip"), default=["every", "skip"])
    args = ap.parse_args()
    rows = [run(mode, args.duration) for mode in args.modes]
    for r in rows:
        print(json.dumps(r), flush=True)
    if len(rows) > 1:
        same = len({(r["samples_sha1"], r["metrics_sha1"]) for r in rows}) == 1
        print(f"identical results: {same}; wall ratio {rows[-1]['wall_s'] / rows[0]['wall_s']:.2f}, "
              f"CPU ratio {rows[-1]['cpu_s'] / rows[0]['cpu_s']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
