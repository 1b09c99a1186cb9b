"""The row-following regression: short runs of the shipped scenarios against a committed baseline.

Used by tests/regression/ and by `agritwin regress [--update]`, so both apply the same cases and tolerance.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from agritwin.config import SCENARIOS_DIR
from agritwin.resources import baseline_path

BASELINE_PATH = baseline_path()

# Short versions: long enough for the controller to settle and to cross gaps, weeds and shadows.
CASES: dict[str, float] = {
    "straight": 20.0,
    "curved": 20.0,
    "arc": 20.0,
    "gappy": 20.0,
    "weedy": 20.0,
    "low-sun": 20.0,
    "noon": 20.0,
    "long-field": 25.0,
    # The whole run: what it guards is the row starts after its two U-turns.
    "u-turns": 110.0,
    # Issue 18's terrain (scenarios/realistic/): the first 10 s, 4 m of row over clods and a slope, to keep it under
    # 20 s of CPU (the heightfield, the relief pass and the 3-D IMU cost; docs/terrain.md).
    "realistic/rough-zero-till": 10.0,
}
GUARDED = ("cte_rms_m", "cte_p95_m", "cte_max_m")


@dataclass(frozen=True)
class Tolerance:
    """A metric fails when it exceeds baseline × (1 + relative) + absolute_m. The absolute term keeps
    millimetre-level baselines from failing on sub-millimetre noise; runs are deterministic anyway, so any
    change comes from a code change."""

    relative: float = 0.20
    absolute_m: float = 0.003


def run_case(name: str) -> dict:
    from agritwin.runner.simrun import run_scenario
    from agritwin.scenario import load_scenario

    scenario, field_spec = load_scenario(SCENARIOS_DIR / f"{name}.yaml")
    result = run_scenario(scenario, field_spec, duration_s=CASES[name])
    robot = next(iter(result.metrics()["robots"].values()))
    return {k: robot[k] for k in (*GUARDED, "plants_damaged", "samples")}


def load_baseline(path: Path = BASELINE_PATH) -> dict:
    return json.loads(path.read_text()) if path.exists() else {}


def compare(name: str, measured: dict, baseline: dict, *, tol: Tolerance = Tolerance()) -> list[str]:
    base = baseline.get(name)
    if base is None:
        return [f"{name}: no baseline (run `agritwin regress --update`)"]
    problems = []
    for key in GUARDED:
        limit = base[key] * (1 + tol.relative) + tol.absolute_m
        if not measured[key] <= limit:
            problems.append(f"{name}: {key} {measured[key]:.4f} m > {limit:.4f} m (baseline {base[key]:.4f})")
    if measured["plants_damaged"] > base["plants_damaged"]:
        problems.append(f"{name}: plants_damaged {measured['plants_damaged']} > baseline {base['plants_damaged']}")
    return problems


def write_baseline(results: dict, path: Path = BASELINE_PATH) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
