"""The row-following table of the README: every shipped scenario at 0.5 and 1.0 m/s, full length.

Usage: .venv/bin/python benchmarks/row_following_table.py [--speeds 0.5 1.0] [--scenarios straight curved ...]
Prints a Markdown table (cross-track error of the robot centre to the planted row centre-line, on rows only; "map
cm": how far the robot's map, the planned rows, was from the planted rows where it drove them, rms).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from agritwin.runner.simrun import run_scenario  # noqa: E402
from agritwin.scenario import load_scenario  # noqa: E402

DEFAULT = ["straight", "curved", "arc", "gappy", "weedy", "low-sun", "noon", "long-field"]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.5, 1.0])
    ap.add_argument("--scenarios", nargs="+", default=DEFAULT)
    args = ap.parse_args()
    print("| scenario | speed m/s | map cm | rms cm | p95 cm | max cm | heading rms ° | rows done | crop plants damaged "
          "| real-time factor |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.scenarios:
        scenario, field = load_scenario(REPO / "scenarios" / f"{name}.yaml")
        for speed in args.speeds:
            robots = [r.model_copy(update={"speed_mps": speed}) for r in scenario.robots]
            s = scenario.model_copy(update={"robots": robots})
            # Slower robots need longer to finish the same rows.
            duration = scenario.duration_s * max(1.0, scenario.robots[0].speed_mps / speed)
            m = run_scenario(s, field, duration_s=duration).metrics()
            r = m["robots"][scenario.robots[0].id]
            print(f"| {name} | {speed:.1f} | {r['map_error_rms_m'] * 100:.2f} | {r['cte_rms_m'] * 100:.2f} | {r['cte_p95_m'] * 100:.2f} | "
                  f"{r['cte_max_m'] * 100:.2f} | {r['heading_rms_deg']:.2f} | {r['rows_completed']}/{r['rows_assigned']} | "
                  f"{r['plants_damaged']} | {m['sim']['real_time_factor']:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
