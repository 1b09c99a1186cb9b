"""Row following with the farm's map off the planted rows: scenarios × seeds (each seed a new field, new sowing
errors), optionally with control overrides, for choosing control settings by cross-validation over seeds.

Usage: .venv/bin/python benchmarks/map_error_cv.py --scenarios straight curved --seeds 1 2 3 [--duration 40]
       [--control vision_smoothing=0.3 ...] [--sowing pass_offset_sd_m=0]
Prints one line per run and the pooled rms / p95 (over all on-row samples) per scenario.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from agritwin.runner.simrun import run_scenario  # noqa: E402
from agritwin.scenario import load_scenario  # noqa: E402


def _pairs(items: list[str]) -> dict:
    out = {}
    for item in items:
        key, _, value = item.partition("=")
        out[key] = json.loads(value)
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenarios", nargs="+", default=["straight", "curved"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--duration", type=float, default=None, help="s of simulated time (default: the scenario's)")
    ap.add_argument("--control", nargs="*", default=[], help="key=value control overrides")
    ap.add_argument("--sowing", nargs="*", default=[], help="key=value field sowing overrides")
    args = ap.parse_args()
    control, sowing = _pairs(args.control), _pairs(args.sowing)
    for name in args.scenarios:
        scenario, field = load_scenario(REPO / "scenarios" / f"{name}.yaml")
        scenario = scenario.model_copy(update={"control": {**scenario.control, **control}})
        if sowing:
            field = field.model_copy(update={"sowing": field.sowing.model_copy(update=sowing)})
        ctes, damaged, maps = [], 0, []
        for seed in args.seeds:
            result = run_scenario(scenario, field, seed=seed, duration_s=args.duration)
            rid = scenario.robots[0].id
            rec = result.records[rid]
            cte = np.array([s[12] for s in rec.samples if s[11] is not None and s[12] is not None])
            r = result.metrics()["robots"][rid]
            ctes.append(cte)
            damaged += r["plants_damaged"]
            maps.append(r["map_error_rms_m"])
            print(f"{name} seed {seed}: rms {r['cte_rms_m'] * 100:.2f} cm p95 {r['cte_p95_m'] * 100:.2f} cm "
                  f"max {r['cte_max_m'] * 100:.2f} cm map {r['map_error_rms_m'] * 100:.2f} cm "
                  f"rows {r['rows_completed']}/{r['rows_assigned']} damaged {r['plants_damaged']}", flush=True)
        pooled = np.abs(np.concatenate(ctes))
        print(f"== {name}: pooled rms {np.sqrt(np.mean(pooled ** 2)) * 100:.2f} cm p95 "
              f"{np.percentile(pooled, 95) * 100:.2f} cm max {pooled.max() * 100:.2f} cm, map rms "
              f"{np.sqrt(np.mean(np.square(maps))) * 100:.2f} cm, plants damaged {damaged}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
