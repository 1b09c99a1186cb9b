"""summary.csv (per cell, robot and metric: n, median, p95, bootstrap 95 % interval of the median) and summary.png."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from agritwin.sweep.stats import BootstrapParams, summarise
from agritwin.sweep.store import RUN_COLUMNS, TIMING_COLUMNS, _cell_text, atomic_write

PLOTTED = ("cte_rms_m", "cte_p95_m", "heading_rms_deg", "plants_damaged", "rows_completed")
NOT_METRICS = {*RUN_COLUMNS, *TIMING_COLUMNS, "status", "error", "robot", "samples"}


def _number(v: Any) -> float | None:
    if isinstance(v, bool):
        return float(v)
    if isinstance(v, (int, float)):
        return float(v)
    return None


def cell_key(row: dict, grid_keys: tuple[str, ...]) -> tuple:
    return (row["scenario"], *(_cell_text(row.get(k)) for k in grid_keys), row["robot"])


def summary_rows(rows: list[dict], grid_keys: tuple[str, ...], *,
                 params: BootstrapParams = BootstrapParams()) -> list[dict]:
    ok = [r for r in rows if r["status"] == "ok" and r["robot"]]
    metrics = sorted({k for r in ok for k, v in r.items()
                      if k not in NOT_METRICS and k not in grid_keys and _number(v) is not None})
    cells: dict[tuple, list[dict]] = {}
    for r in ok:
        cells.setdefault(cell_key(r, grid_keys), []).append(r)
    out = []
    for key, members in cells.items():
        first = members[0]
        for m in metrics:
            values = np.array([x for r in members if (x := _number(r.get(m))) is not None], dtype=float)
            s = summarise(values, params=params)
            if s.n == 0:
                continue
            out.append({"scenario": first["scenario"], **{k: first.get(k) for k in grid_keys},
                        "robot": first["robot"], "metric": m, "n": s.n, "median": s.median, "p95": s.p95,
                        "ci95_low": s.ci_low, "ci95_high": s.ci_high})
    return out


def write_summary_csv(path: Path, summary: list[dict], grid_keys: tuple[str, ...]) -> None:
    import csv

    columns = ["scenario", *grid_keys, "robot", "metric", "n", "median", "p95", "ci95_low", "ci95_high"]
    lines: list[str] = []

    class _Buf:
        def write(self, s):
            lines.append(s)

    w = csv.writer(_Buf(), lineterminator="\n")
    w.writerow(columns)
    stats = {"median", "p95", "ci95_low", "ci95_high"}
    for r in summary:
        w.writerow([_fmt(r.get(c)) if c in stats else _cell_text(r.get(c)) for c in columns])
    atomic_write(path, "".join(lines))


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.6g}"
    return _cell_text(v)


def write_summary_png(path: Path, summary: list[dict], grid_keys: tuple[str, ...]) -> None:
    """One panel per headline metric: each cell's median with its bootstrap 95 % interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [m for m in PLOTTED if any(r["metric"] == m for r in summary)]
    if not shown:
        shown = sorted({r["metric"] for r in summary})[:4]
    labels = []
    for r in summary:
        label = "\n".join([r["scenario"], *(f"{k}={_cell_text(r.get(k))}" for k in grid_keys)]
                          + ([f"robot {r['robot']}"] if r["robot"] else []))
        if label not in labels:
            labels.append(label)
    width = max(6.0, 1.2 * len(labels) + 2)
    fig, axes = plt.subplots(len(shown) or 1, 1, figsize=(width, 2.4 * max(len(shown), 1) + 1.2), squeeze=False)
    for ax, metric in zip(axes[:, 0], shown):
        rows = {}
        for r in summary:
            if r["metric"] == metric:
                rows["\n".join([r["scenario"], *(f"{k}={_cell_text(r.get(k))}" for k in grid_keys)]
                               + ([f"robot {r['robot']}"] if r["robot"] else []))] = r
        xs = [i for i, lab in enumerate(labels) if lab in rows]
        med = np.array([rows[labels[i]]["median"] for i in xs])
        lo = np.array([rows[labels[i]]["ci95_low"] for i in xs])
        hi = np.array([rows[labels[i]]["ci95_high"] for i in xs])
        ax.errorbar(xs, med, yerr=[med - lo, hi - med], fmt="o", capsize=4, color="tab:blue",
                    label="median, bootstrap 95 % interval")
        ax.set_ylabel(metric)
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels([] if ax is not axes[-1, 0] else labels, fontsize=7)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    n = max((r["n"] for r in summary), default=0)
    fig.suptitle(f"sweep summary: {len(labels)} cells, up to {n} runs each", fontsize=10)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    tmp.replace(path)
