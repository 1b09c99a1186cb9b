"""A sweep's folder: one JSON record per finished run (written as it finishes, atomically), and results.csv built
from the records in plan order. The records are what makes a sweep resumable: a run whose record exists is done.
"""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Iterable, Optional

from agritwin.errors import ScenarioError
from agritwin.sweep.execute import RunOutcome
from agritwin.sweep.spec import PlannedRun, SweepPlan

RUNS_DIR = "runs"
# Outcomes that a rerun keeps. A timeout depends on how loaded the machine was, so it is tried again.
FINAL_STATUSES = ("ok", "error")
# Columns that change from one execution to the next; everything else in results.csv is reproducible.
TIMING_COLUMNS = ("wall_time_s", "real_time_factor")
RUN_COLUMNS = ("run_id", "scenario", "seed")


def atomic_write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class SweepStore:
    def __init__(self, out_dir: Path) -> None:
        self.out_dir = Path(out_dir)
        self.runs_dir = self.out_dir / RUNS_DIR
        try:
            self.runs_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ScenarioError(f"--out {out_dir}: cannot create the folder ({exc.strerror})") from None

    def record_path(self, run_id: str) -> Path:
        return self.runs_dir / f"{run_id}.json"

    def load(self, run_id: str) -> Optional[dict]:
        path = self.record_path(run_id)
        try:
            return json.loads(path.read_text())
        except FileNotFoundError:
            return None
        except (OSError, json.JSONDecodeError):
            # A damaged record is a run to do again, not a reason to stop.
            return None

    def done(self, run: PlannedRun) -> bool:
        rec = self.load(run.run_id)
        return rec is not None and rec.get("status") in FINAL_STATUSES

    def save(self, run: PlannedRun, outcome: RunOutcome, *, code_version: str) -> None:
        record = {
            "run_id": run.run_id, "scenario": run.scenario_name, "scenario_file": run.scenario_file,
            "seed": run.seed, "duration_s": run.duration_s, "cell": [[k, v] for k, v in run.cell],
            "code_version": code_version, "status": outcome.status, "error": outcome.error,
            "wall_time_s": round(outcome.wall_time_s, 3), "metrics": outcome.metrics,
        }
        atomic_write(self.record_path(run.run_id), json.dumps(record, indent=1, sort_keys=True, allow_nan=True) + "\n")

    def records(self, plan: SweepPlan) -> list[dict]:
        """The records of the plan's runs that have one, in plan order."""
        return [rec for run in plan.runs if (rec := self.load(run.run_id)) is not None]


def flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    """Scalar leaves of a nested mapping under dotted names; lists (plant ids, tank events) are left out."""
    out = {}
    for key, value in d.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, (bool, int, float, str)) or value is None:
            out[name] = value
    return out


def result_rows(records: Iterable[dict], grid_keys: tuple[str, ...]) -> list[dict]:
    """One row per run and robot (one row with an empty robot for a run without metrics)."""
    rows = []
    for rec in records:
        cell = {k: v for k, v in rec["cell"]}
        base = {"run_id": rec["run_id"], "scenario": rec["scenario"], "seed": rec["seed"],
                **{k: cell.get(k) for k in grid_keys}, "status": rec["status"], "error": rec["error"]}
        metrics = rec.get("metrics") or {}
        sim = metrics.get("sim", {})
        timing = {"wall_time_s": rec.get("wall_time_s"), "real_time_factor": sim.get("real_time_factor")}
        run_level = {"sim_time_s": sim.get("sim_time_s"), "all_done": sim.get("all_done")}
        robots = metrics.get("robots") or {}
        if not robots:
            rows.append({**base, "robot": "", **timing})
        for rid, robot in robots.items():
            rows.append({**base, "robot": rid, **run_level, **flatten(robot), **timing})
    return rows


def _cell_text(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(float(v))  # float(): numpy scalars print as np.float64(...)
    if isinstance(v, (list, dict)):
        return json.dumps(v, sort_keys=True)
    return str(v)


def write_results(path: Path, rows: list[dict], grid_keys: tuple[str, ...]) -> None:
    fixed = [*RUN_COLUMNS, *grid_keys, "status", "error", "robot"]
    metric_cols = sorted({k for r in rows for k in r} - set(fixed) - set(TIMING_COLUMNS))
    columns = [*fixed, *metric_cols, *TIMING_COLUMNS]
    lines = []

    class _Buf:
        def write(self, s):
            lines.append(s)

    w = csv.writer(_Buf(), lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_cell_text(r.get(c)) for c in columns])
    atomic_write(path, "".join(lines))
