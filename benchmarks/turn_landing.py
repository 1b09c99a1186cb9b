"""Where the robot lands after a tight U-turn between neighbouring rows, for several `turn_slip_m` (how far the
turn aims short of the next row): runs shipped scenarios with that control override and reads, from each
trajectory, the robot's true lateral offset from its new row at the first control tick on it (outwards, away
from the row it came from, positive). Prints one line per scenario and slip, and the range over all.

    .venv/bin/python benchmarks/turn_landing.py [--slip 0 0.1 0.2] [--scenarios four-robots fleet-four ...]

Rows must run along x with row k at y = k·spacing (true of the shipped demo-field scenarios). About 4 min a slip
value on a 2-core machine with the default scenarios.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENARIOS = ("four-robots", "fleet-four", "quickstart", "straight", "curved", "long-field")


def landings(trajectory: Path, spacing_m: float) -> list[float]:
    by_robot = defaultdict(list)
    with trajectory.open() as f:
        for row in csv.DictReader(f):
            by_robot[row["robot"]].append(row)
    out = []
    for rows in by_robot.values():
        last_row, prev_mode = None, None
        for r in rows:
            if r["mode"] == "row" and r["row_id"]:
                k = int(r["row_id"])
                if prev_mode == "turn" and last_row is not None and abs(k - last_row) == 1:
                    outwards = 1.0 if k > last_row else -1.0
                    out.append(outwards * (float(r["y_m"]) - k * spacing_m))
                last_row = k
            prev_mode = r["mode"]
    return out


def run(scenario: str, slip: float, workdir: Path) -> tuple[list[float], dict]:
    spec = yaml.safe_load((ROOT / "scenarios" / f"{scenario}.yaml").read_text())
    spec.setdefault("control", {})["turn_slip_m"] = slip
    field = spec["field"]
    if not Path(field["file"]).is_absolute():
        field["file"] = str(ROOT / "assets" / "fields" / field["file"])
    path = workdir / f"{scenario}-{slip}.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = workdir / f"{scenario}-{slip}"
    subprocess.run([sys.executable, "-m", "agritwin.cli", "run", str(path), "--out", str(out), "--quiet"],
                   check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    metrics = json.loads((out / "metrics.json").read_text())
    field_spec = yaml.safe_load(Path(field["file"]).read_text())
    spacing = {**field_spec.get("rows", {}), **field.get("overrides", {}).get("rows", {})}.get("spacing_m", 0.75)
    return landings(out / "trajectory.csv", spacing), metrics


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slip", type=float, nargs="+", default=[0.0, 0.1, 0.2])
    ap.add_argument("--scenarios", nargs="+", default=list(DEFAULT_SCENARIOS))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for slip in args.slip:
            every = []
            for scenario in args.scenarios:
                lands, m = run(scenario, slip, Path(tmp))
                every += lands
                robots = m["robots"].values()
                print(f"slip {slip:.2f} {scenario:12s} landings {' '.join(f'{x:+.3f}' for x in lands)}  "
                      f"rms max {max(r['cte_rms_m'] for r in robots) * 100:.2f} cm, "
                      f"damaged {sum(r['plants_damaged'] for r in robots)}", flush=True)
            if every:
                print(f"slip {slip:.2f} all: {len(every)} turns, {min(every):+.3f} … {max(every):+.3f} m", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
