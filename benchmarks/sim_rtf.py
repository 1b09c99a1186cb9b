"""Real-time factor of `agritwin bench sim --robots N` runs, and a hash of what they produced, for comparing two
checkouts back to back (self-contained: it builds the bench's scenario itself, so it runs on main too).

    for t in /work/main /work/i16f; do (cd $t && PYTHONPATH=$t python /work/i16f/benchmarks/sim_rtf.py \
        --robots 4 --workers 0 2 --duration 10); done

Before the timed runs, a 1 s run in the same process loads numba's cached kernels (once per process; the bench
used to time that load inside its first run). Per run: wall s, the main process's CPU s, the render workers' CPU s, real-time factor, and
sha1 of every robot's trajectory samples and of metrics.json without its timing block: two checkouts (or two
worker counts) that simulate the same thing print the same hashes.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import resource
import time


def bench_scenario(robots: int, workers: int):
    """scenarios/four-robots.yaml's first N robots; beyond 4, one robot on every other row of a widened field
    (as agritwin/bench/sim.py builds it)."""
    from agritwin.config import SCENARIOS_DIR
    from agritwin.scenario import load_scenario

    scenario, field = load_scenario(SCENARIOS_DIR / "four-robots.yaml")
    if robots <= len(scenario.robots):
        chosen = scenario.robots[:robots]
    else:
        spacing = field.rows.spacing_m
        count = 2 * robots
        top = field.rows.start[1] + (count - 1) * spacing + field.headland_width_m + 0.5
        xs = [pt[0] for pt in field.perimeter]
        ys = [pt[1] for pt in field.perimeter]
        field = field.model_copy(update={
            "rows": field.rows.model_copy(update={"count": count}),
            "perimeter": [(min(xs), min(ys)), (max(xs), min(ys)), (max(xs), top), (min(xs), top)]})
        template = scenario.robots[0]
        chosen = [template.model_copy(update={"id": f"r{k + 1}", "start_row": 2 * k, "rows": [2 * k]})
                  for k in range(robots)]
    return scenario.model_copy(update={"robots": chosen, "render_workers": workers}), field


def _children_cpu_s() -> float:
    """CPU seconds of the finished child processes (the render workers, once the run has joined them)."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[4])
    ap.add_argument("--workers", type=int, nargs="+", default=[0, 2])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    from agritwin.runner.simrun import run_scenario

    warm, warm_field = bench_scenario(1, 0)
    run_scenario(warm, warm_field, duration_s=1.0)
    for _ in range(args.repeats):
        for n in args.robots:
            for w in args.workers:
                scenario, field = bench_scenario(n, w)
                k0 = _children_cpu_s()
                c0, w0 = time.process_time(), time.perf_counter()
                result = run_scenario(scenario, field, duration_s=args.duration)
                cpu, wall = time.process_time() - c0, time.perf_counter() - w0
                workers_cpu = _children_cpu_s() - k0
                metrics = result.metrics()
                sim = metrics.pop("sim")
                samples = repr({rid: rec.samples for rid, rec in result.records.items()})
                print(json.dumps({
                    "robots": n, "workers": w, "sim_s": sim["sim_time_s"], "run_wall_s": sim["wall_time_s"],
                    "rtf": sim["real_time_factor"], "wall_s_with_setup": round(wall, 2),
                    "main_cpu_s_with_setup": round(cpu, 2), "workers_cpu_s": round(workers_cpu, 2),
                    "samples_sha1": hashlib.sha1(samples.encode()).hexdigest()[:12],
                    "metrics_sha1": hashlib.sha1(json.dumps(metrics, sort_keys=True, default=str).encode()).hexdigest()[:12],
                }), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
