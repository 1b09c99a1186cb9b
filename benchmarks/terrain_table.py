"""The README's realistic-scenario rows: each scenarios/realistic/ file at the given seeds, in up to three variants.

  plain    the file as shipped (its control: block, the row integral action on)
  aided    plus control.attitude_aided_projection: true (the image projected with the IMU's roll and pitch)
  nointeg  with control.row_integral_time_s: 0 (what the integral action is worth)

One run at a time (single process). Prints one JSON line per run (rms / p95 / max cross-track error in cm, crop
plants damaged, CPU seconds of the run) and, at the end, a Markdown table of the per-scenario means and worst seeds.

Run from a checkout: PYTHONPATH=. python benchmarks/terrain_table.py --seeds 301 302 303 [--variants plain aided]
[--scenarios combined ridged-beds ...]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from agritwin.runner.simrun import run_scenario  # noqa: E402
from agritwin.scenario import load_scenario  # noqa: E402

SCENARIOS = ["rough-zero-till", "ridged-beds", "side-slope", "wet-patch", "tyre-tracks", "combined"]
CONTROL = {"plain": {}, "aided": {"attitude_aided_projection": True}, "nointeg": {"row_integral_time_s": 0.0}}


def run_one(name: str, seed: int, variant: str) -> dict:
    scenario, field = load_scenario(REPO / "scenarios" / "realistic" / f"{name}.yaml")
    control = {**scenario.control, **CONTROL[variant]}
    scenario = scenario.model_copy(update={"control": control})
    cpu = time.process_time()
    metrics = run_scenario(scenario, field, seed=seed).metrics()
    r = next(iter(metrics["robots"].values()))
    return {"scenario": name, "seed": seed, "variant": variant, "rms_cm": round(r["cte_rms_m"] * 100, 2),
            "p95_cm": round(r["cte_p95_m"] * 100, 2), "max_cm": round(r["cte_max_m"] * 100, 2),
            "plants_damaged": r["plants_damaged"], "cpu_s": round(time.process_time() - cpu, 1)}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", required=True)
    ap.add_argument("--variants", nargs="+", default=["plain", "aided"], choices=sorted(CONTROL))
    ap.add_argument("--scenarios", nargs="+", default=SCENARIOS)
    args = ap.parse_args()
    results = []
    for name in args.scenarios:
        for variant in args.variants:
            for seed in args.seeds:
                results.append(run_one(name, seed, variant))
                print(json.dumps(results[-1]), flush=True)
    print("| scenario | variant | seeds | rms cm (each) | p95 cm (each) | max cm | crop plants damaged |")
    print("|---|---|---|---|---|---|---|")
    for name in args.scenarios:
        for variant in args.variants:
            rs = [r for r in results if r["scenario"] == name and r["variant"] == variant]
            seeds = " ".join(str(r["seed"]) for r in rs)
            rms = " / ".join(f"{r['rms_cm']:.2f}" for r in rs)
            p95 = " / ".join(f"{r['p95_cm']:.2f}" for r in rs)
            print(f"| {name} | {variant} | {seeds} | {rms} | {p95} | {max(r['max_cm'] for r in rs):.2f} | "
                  f"{sum(r['plants_damaged'] for r in rs)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
