"""Closed-loop figures to compare two checkouts (e.g. main before issue 17B and after), one JSON per run.

    PYTHONPATH=<checkout> .venv/bin/python benchmarks/onboard_before_after.py OUT.json

Runs straight (40 s), gnss-ekf on the wire and direct (20 s each) and spot-spray (30 s), and prints per run the
cross-track figures, the pose estimate's error and the spraying score.
"""

import json
import sys
import time

from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

RUNS = [("scenarios/straight.yaml", 40, None), ("scenarios/gnss-ekf.yaml", 20, "wire"),
        ("scenarios/gnss-ekf.yaml", 20, "direct"), ("scenarios/spot-spray.yaml", 30, None)]
KEYS = ("samples", "cte_rms_m", "cte_p95_m", "plants_damaged", "pose_estimate_rms_m", "distance_m")


def main() -> None:
    out = {}
    for name, duration_s, transport in RUNS:
        scenario, field = load_scenario(name)
        if transport:
            scenario = scenario.model_copy(update={"transport": transport})
        t0 = time.perf_counter()
        robot = run_scenario(scenario, field, duration_s=duration_s).metrics()["robots"]["r1"]
        row = {k: robot.get(k) for k in KEYS}
        if "weeds" in robot:
            row["weeds"] = {k: float(v) if hasattr(v, "item") else v for k, v in robot["weeds"].items()
                            if not isinstance(v, (list, dict))}
        row["wall_s"] = round(time.perf_counter() - t0, 1)
        out[f"{name}:{transport}"] = row
        print(name, transport, row, flush=True)
    json.dump(out, open(sys.argv[1], "w"), indent=1)


if __name__ == "__main__":
    main()
