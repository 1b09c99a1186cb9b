"""`agritwin sweep SWEEP.yaml --out DIR [--jobs N] [--ray [ADDRESS]]`: every cell × seed of a sweep file."""

from __future__ import annotations

import os
import signal
from pathlib import Path

from agritwin.errors import ScenarioError

LOCAL_RAY = "local"


def register(sub) -> None:
    p = sub.add_parser("sweep", help="run a grid of scenario overrides × seeds; results.csv, summary.csv/.png")
    p.add_argument("sweep", type=Path, help="the sweep file (YAML: scenario, duration_s, seeds, grid)")
    p.add_argument("--out", type=Path, required=True, help="output folder (a rerun into it skips the runs done)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                   help="worker processes (default: the core count)")
    p.add_argument("--ray", nargs="?", const=LOCAL_RAY, metavar="ADDRESS",
                   help="run each run as a Ray task, on the cluster at ADDRESS or on a local Ray")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def run(args) -> int:
    from agritwin.resources import code_version
    from agritwin.sweep.driver import run_sweep
    from agritwin.sweep.spec import load_sweep

    if args.jobs < 1:
        raise ScenarioError(f"--jobs: must be at least 1, got {args.jobs}")
    plan = load_sweep(args.sweep, code_version=code_version())
    use_ray = args.ray is not None
    # A kill (SIGTERM) stops the sweep as Ctrl-C does: the runs done are kept and results.csv is written.
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        report = run_sweep(plan, args.out, jobs=args.jobs, use_ray=use_ray,
                           ray_address=None if args.ray in (None, LOCAL_RAY) else args.ray, quiet=args.quiet)
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"sweep {args.sweep}: {report.planned} runs planned, {report.skipped} already done, {report.ran} ran "
          f"({report.failed} failed) in {report.wall_time_s:.1f} s" + ("  [INTERRUPTED]" if report.interrupted else ""))
    print(f"outputs: {args.out}/results.csv, summary.csv, summary.png")
    return 130 if report.interrupted else 0
