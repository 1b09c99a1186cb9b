"""One run of a sweep, in whatever process runs it: scenario mapping in, outcome (metrics or error) out."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional


@dataclass(frozen=True)
class RunTask:
    run_id: str
    scenario_file: str  # anchors the scenario's field file and names it in errors
    data: dict
    seed: int
    duration_s: float


@dataclass(frozen=True)
class RunOutcome:
    run_id: str
    status: str  # "ok", "error" or "timeout"
    metrics: Optional[dict]
    error: str
    wall_time_s: float


def execute(task: RunTask) -> RunOutcome:
    """Run it; any exception becomes an "error" outcome naming it (a sweep goes on past a broken cell)."""
    wall0 = time.perf_counter()
    try:
        from agritwin.runner.simrun import run_scenario
        from agritwin.scenario import scenario_from_data

        scenario, field = scenario_from_data(task.data, path=Path(task.scenario_file))
        result = run_scenario(scenario, field, seed=task.seed, duration_s=task.duration_s)
        if result.interrupted:
            raise KeyboardInterrupt
        metrics = result.metrics()
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - the sweep records what broke and runs the rest
        text = " ".join(str(exc).split()) or "(no message)"
        return RunOutcome(task.run_id, "error", None, f"{type(exc).__name__}: {text}",
                          time.perf_counter() - wall0)
    return RunOutcome(task.run_id, "ok", metrics, "", time.perf_counter() - wall0)
