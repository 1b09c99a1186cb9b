"""One factor at a time for scenarios/realistic/combined.yaml: which of terrain, low sun, weeds and the realistic look,
alone, raises its row-following error.

Each variant is the combined scenario with every factor but one taken back to the plain case (no terrain, the demo
field's 1 weed/m², a 50° sun from 135°, the classic look), plus "none" (all plain). Scenario files are written to
--out and run one after the other (single process); prints rms / p95 / max cross-track error (cm) and plants damaged.

Run from a checkout: PYTHONPATH=. python benchmarks/terrain_factors.py --out /tmp/factors [--seed N] [--only terrain ...]
[--control-off]
"""
import argparse
import copy
import json
from pathlib import Path

import yaml

SOURCE = Path(__file__).resolve().parents[1] / "scenarios" / "realistic" / "combined.yaml"
PLAIN_LIGHT = {"sun_elevation_deg": 50, "sun_azimuth_deg": 135}


def variants(base: dict) -> dict[str, dict]:
    def plain() -> dict:
        d = copy.deepcopy(base)
        d["field"]["overrides"].pop("terrain")
        d["field"]["overrides"].pop("weeds")
        d["lighting"] = dict(PLAIN_LIGHT)
        d.pop("appearance")
        return d
    out = {"none": plain()}
    v = plain(); v["field"]["overrides"]["terrain"] = copy.deepcopy(base["field"]["overrides"]["terrain"]); out["terrain"] = v
    v = plain(); v["lighting"] = copy.deepcopy(base["lighting"]); out["lowsun"] = v
    v = plain(); v["field"]["overrides"]["weeds"] = copy.deepcopy(base["field"]["overrides"]["weeds"]); out["weeds"] = v
    v = plain(); v["appearance"] = {}; out["look"] = v
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--control-off", action="store_true", help="drop the scenario's control: block (the integral action)")
    args = ap.parse_args()
    from agritwin.runner.simrun import run_scenario
    from agritwin.scenario import load_scenario

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = yaml.safe_load(SOURCE.read_text())
    if args.control_off:
        base.pop("control", None)
    base["field"]["file"] = str((SOURCE.parent / base["field"]["file"]).resolve()) \
        if (SOURCE.parent / base["field"]["file"]).exists() else base["field"]["file"]
    for name, data in variants(base).items():
        if args.only and name not in args.only:
            continue
        data["name"] = f"combined-{name}"
        path = out / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        scenario, field = load_scenario(path)
        result = run_scenario(scenario, field, seed=args.seed)
        r = next(iter(result.metrics()["robots"].values()))
        print(json.dumps({"factor": name, "seed": result.seed, "rms_cm": round(r["cte_rms_m"] * 100, 2),
                          "p95_cm": round(r["cte_p95_m"] * 100, 2), "max_cm": round(r["cte_max_m"] * 100, 2),
                          "plants_damaged": r["plants_damaged"]}), flush=True)


if __name__ == "__main__":
    main()
