"""What the tanks lost (drawn through the valves the HAL sprayer opened) beside what the on-board sprayer logged.

    PYTHONPATH=. .venv/bin/python benchmarks/spray_tanks.py [direct|wire] [--scenario scenarios/spot-spray.yaml]
"""

from __future__ import annotations

import argparse


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("transport", nargs="?", choices=("direct", "wire"), default="direct")
    ap.add_argument("--scenario", default="scenarios/spot-spray.yaml")
    ap.add_argument("--duration-s", type=float, default=15.0)
    args = ap.parse_args()
    from agritwin.runner.simrun import run_scenario
    from agritwin.scenario import load_scenario

    scenario, field = load_scenario(args.scenario)
    scenario = scenario.model_copy(update={"transport": args.transport})
    harnesses = {}
    result = run_scenario(scenario, field, duration_s=args.duration_s,
                          observer=lambda t_s, view: harnesses.update(view.harnesses))
    for rid, robot in result.metrics()["robots"].items():
        w = robot["weeds"]
        drawn = harnesses[rid].valves.litres_drawn
        print(f"{rid} ({args.transport}): sprayer log {float(w['litres_used']):.5f} l, tanks lost {drawn:.5f} l, "
              f"weeds sprayed right {w['weeds_sprayed_right_tank']}, missed {w['weeds_missed']}")


if __name__ == "__main__":
    main()
