"""Comparing two sweeps (or two runs) over matched cells and seeds: paired differences B − A per cell and metric, a
paired bootstrap interval of their mean and a Wilcoxon signed-rank p.

Pairs are matched on scenario, robot, seed and the grid keys both sides have. A grid key only one side has must take
one value there: it is the treatment (e.g. B sets `control.gain: 2.0`), not a cell.

B is worse than A on a metric in a cell when the whole interval of the worsening lies beyond the threshold
(`threshold_rel` × |mean of A| + `threshold_abs`). The interval decides, not p: with 3 seeds the smallest two-sided
Wilcoxon p is 0.25, so p is reported for reading, not used as a gate.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from agritwin.errors import ScenarioError
from agritwin.sweep.stats import BootstrapParams, bootstrap_interval, wilcoxon_signed_rank_p
from agritwin.sweep.store import RUN_COLUMNS, flatten

# +1: a larger value is worse; -1: a smaller value is worse. Metrics not named here are shown but never judged.
DIRECTION = {
    "cte_rms_m": 1, "cte_mean_abs_m": 1, "cte_p95_m": 1, "cte_max_m": 1, "heading_rms_deg": 1,
    "plants_damaged": 1, "pose_estimate_rms_m": 1, "rows_completed": -1,
    "weeds.weeds_missed": 1, "weeds.weeds_sprayed_wrong_tank": 1, "weeds.crop_sprayed_fraction": 1,
    "weeds.weeds_sprayed_right_tank": -1, "weeds.herbicide_saving_fraction": -1,
}
DEFAULT_CHECKED = ("cte_rms_m", "cte_p95_m", "plants_damaged")


@dataclass(frozen=True)
class CompareParams:
    metrics: tuple[str, ...] = DEFAULT_CHECKED
    threshold_rel: float = 0.10  # of |mean of A| in the cell
    threshold_abs: float = 0.0  # in the metric's unit
    bootstrap: BootstrapParams = BootstrapParams()


@dataclass(frozen=True)
class Table:
    """Rows of one side: (scenario, robot, seed, {grid key: text}) → {metric: value}."""

    grid_keys: tuple[str, ...]
    rows: list[tuple[str, str, str, dict[str, str], dict[str, float]]]


@dataclass(frozen=True)
class Difference:
    cell: str
    metric: str
    n: int
    median_a: float
    median_b: float
    mean_diff: float  # B − A
    ci_low: float
    ci_high: float
    p: float
    worse: bool
    checked: bool


def _number(text: str) -> Optional[float]:
    if text in ("", None):
        return None
    if text in ("True", "False"):
        return float(text == "True")
    try:
        v = float(text)
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def load_table(path: Path) -> Table:
    """A sweep folder (its results.csv), a results.csv, a run folder (its metrics.json) or a metrics.json."""
    path = Path(path)
    if path.is_dir():
        path = path / "results.csv" if (path / "results.csv").is_file() else path / "metrics.json"
    if not path.is_file():
        raise ScenarioError(f"{path}: no such file (give a sweep folder, a run folder, results.csv or metrics.json)")
    if path.suffix == ".json":
        return _run_table(path)
    with path.open(newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if not header or tuple(header[:3]) != RUN_COLUMNS or "status" not in header:
            raise ScenarioError(f"{path}: not a sweep's results.csv (header {','.join((header or [])[:4])} …)")
        status_at = header.index("status")
        grid_keys = tuple(header[3:status_at])
        rows = []
        for line in reader:
            r = dict(zip(header, line))
            if r.get("status") != "ok" or not r.get("robot"):
                continue
            metrics = {k: v for k, t in r.items() if k not in header[:status_at + 3] and (v := _number(t)) is not None}
            rows.append((r["scenario"], r["robot"], r["seed"], {k: r[k] for k in grid_keys}, metrics))
    return Table(grid_keys, rows)


def _run_table(path: Path) -> Table:
    try:
        m = json.loads(path.read_text())
        rows = [(m["scenario"], rid, str(m["seed"]), {},
                 {k: float(v) for k, v in flatten(robot).items()
                  if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)})
                for rid, robot in m["robots"].items()]
    except (OSError, json.JSONDecodeError, KeyError, TypeError, AttributeError) as exc:
        raise ScenarioError(f"{path}: not a run's metrics.json ({type(exc).__name__}: {exc})") from None
    return Table((), rows)


def _treatment_keys(t: Table, common: set[str], side: str) -> None:
    for key in set(t.grid_keys) - common:
        values = {g[key] for _, _, _, g, _ in t.rows}
        if len(values) > 1:
            raise ScenarioError(f"{side}: grid key {key} takes {len(values)} values but the other side has no such "
                                f"key; cells cannot be matched")


def compare_tables(a: Table, b: Table, *, params: CompareParams = CompareParams()) -> list[Difference]:
    common = set(a.grid_keys) & set(b.grid_keys)
    _treatment_keys(a, common, "A")
    _treatment_keys(b, common, "B")
    keys = [k for k in a.grid_keys if k in common]

    def index(t: Table) -> dict:
        out = {}
        for scenario, robot, seed, grid, metrics in t.rows:
            cell = " ".join([scenario, *(f"{k}={grid[k]}" for k in keys), f"robot={robot}"])
            out[(cell, seed)] = metrics
        return out

    ia, ib = index(a), index(b)
    matched = sorted(set(ia) & set(ib))
    if not matched:
        raise ScenarioError("no matched runs: A and B share no (scenario, cell, robot, seed)")
    cells: dict[str, list[str]] = {}
    for cell, seed in matched:
        cells.setdefault(cell, []).append(seed)
    out = []
    for cell, seeds in cells.items():
        names = sorted(set.intersection(*(set(ia[(cell, s)]) & set(ib[(cell, s)]) for s in seeds)))
        for metric in names:
            if metric == "samples":
                continue
            va = np.array([ia[(cell, s)][metric] for s in seeds])
            vb = np.array([ib[(cell, s)][metric] for s in seeds])
            d = vb - va
            ci = bootstrap_interval(d, np.mean, params=params.bootstrap)
            direction = DIRECTION.get(metric)
            checked = metric in params.metrics and direction is not None
            limit = params.threshold_rel * abs(float(va.mean())) + params.threshold_abs
            # Worsening in the metric's bad direction; its whole interval beyond the limit makes B worse.
            worse_low = ci.low if direction == 1 else -ci.high
            out.append(Difference(cell, metric, len(seeds), float(np.median(va)), float(np.median(vb)),
                                  float(d.mean()), ci.low, ci.high, wilcoxon_signed_rank_p(d),
                                  worse=bool(direction is not None and worse_low > limit), checked=checked))
    return out


def format_table(diffs: list[Difference], *, only_checked: bool = True) -> str:
    shown = [d for d in diffs if d.checked or not only_checked]
    width = max([len(d.cell) for d in shown] + [4])
    lines = [f"{'cell':<{width}}  {'metric':<22} {'n':>3} {'A median':>11} {'B median':>11} {'mean B-A':>11} "
             f"{'95 % interval':>25} {'p':>6}  verdict"]
    for d in shown:
        verdict = "WORSE" if d.worse else ("ok" if d.checked else "")
        lines.append(f"{d.cell:<{width}}  {d.metric:<22} {d.n:>3} {d.median_a:>11.5g} {d.median_b:>11.5g} "
                     f"{d.mean_diff:>+11.4g} [{d.ci_low:>+10.4g}, {d.ci_high:>+10.4g}] {d.p:>6.3f}  {verdict}")
    return "\n".join(lines)
