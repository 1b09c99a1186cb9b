"""Writing a run's results: metrics.json, trajectory.csv, report.png, and the one-screen summary."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from agritwin.runner.simrun import TRAJECTORY_COLUMNS, RunResult
from agritwin.viz.report import write_report



def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6f}"
    return str(v)


def write_trajectory(result: RunResult, path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(TRAJECTORY_COLUMNS)
        for rec in result.records.values():
            for s in rec.samples:
                w.writerow([_fmt(v) for v in s])


def write_metrics(result: RunResult, path: Path) -> dict:
    metrics = result.metrics()
    path.write_text(json.dumps(metrics, indent=2, sort_keys=True, allow_nan=True) + "\n")
    return metrics


def write_all(result: RunResult, out_dir: Path) -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    metrics = write_metrics(result, out_dir / "metrics.json")
    if result.scenario.outputs.trajectory:
        write_trajectory(result, out_dir / "trajectory.csv")
    if result.scenario.outputs.report:
        write_report(result, out_dir / "report.png")
    return metrics


def summary(metrics: dict, out_dir: Path) -> str:
    sim = metrics["sim"]
    lines = [
        f"scenario {metrics['scenario']} (seed {metrics['seed']}): {sim['sim_time_s']:.1f} s simulated in "
        f"{sim['wall_time_s']:.1f} s, real-time factor {sim['real_time_factor']:.2f}"
        + ("  [INTERRUPTED]" if sim["interrupted"] else ""),
        f"{'robot':<8} {'rms cm':>7} {'mean cm':>8} {'p95 cm':>7} {'max cm':>7} {'head°':>6} {'dist m':>7} "
        f"{'rows':>5} {'damaged':>8}",
    ]
    for rid, r in metrics["robots"].items():
        def cm(v):
            return f"{v * 100:.2f}" if v == v else "-"
        lines.append(
            f"{rid:<8} {cm(r['cte_rms_m']):>7} {cm(r['cte_mean_abs_m']):>8} {cm(r['cte_p95_m']):>7} "
            f"{cm(r['cte_max_m']):>7} {r['heading_rms_deg']:>6.2f} {r['distance_m']:>7.2f} "
            f"{r['rows_completed']:>2}/{r['rows_assigned']:<2} {r['plants_damaged']:>8}"
        )
        w = r.get("weeds")
        if w:
            lines.append(f"{'':<8} weeds: {w['weeds_in_band']} in band, {w['weeds_sprayed_right_tank']} right tank, "
                         f"{w['weeds_sprayed_wrong_tank']} wrong, {w['weeds_missed']} missed; crop sprayed "
                         f"{w['crop_sprayed_fraction'] * 100:.1f} %; {w['litres_used']:.3f} l vs {w['litres_blanket']:.3f} l "
                         f"blanket ({w['herbicide_saving_fraction'] * 100:.0f} % saved)")
            for event in w.get("tank_events", []):
                lines.append(f"{'':<8} {event}")
        if r.get("pose_estimate_rms_m") is not None:
            lines.append(f"{'':<8} pose estimate (on-board) rms {r['pose_estimate_rms_m'] * 100:.1f} cm from the truth")
    lines += fleet_summary(metrics)
    lines.append(f"outputs: {out_dir}/")
    return "\n".join(lines)


def fleet_summary(metrics: dict) -> list[str]:
    """The fleet block of the console summary: rows, coverage, messages, and the robots the central unit lost."""
    fleet = metrics.get("fleet")
    if fleet is None:
        return []
    rows, msgs = fleet["rows"], fleet["messages"]
    makespan = f"{fleet['makespan_s']:.0f} s" if fleet.get("makespan_s") is not None else "not finished"
    lines = [f"fleet: {rows['completed']}/{rows['total']} rows reported done ({rows.get('driven', '?')} driven, "
             f"{rows.get('driven_twice', 0)} twice, {rows['reassigned']} handed over), coverage "
             f"{fleet['coverage_fraction'] * 100:.0f} %, makespan {makespan}; messages {msgs['sent']} sent, "
             f"{msgs['lost']} lost, {fleet.get('rejected', 0)} rejected"]
    robots = fleet.get("robots", {})
    lost = [f"{rid} ({r['status']}, {r['rows_completed']}/{r['rows_assigned']} rows)"
            for rid, r in robots.items() if r.get("status") != "online"]
    lines.append("lost robots: " + (", ".join(lost) if lost else "none"))
    return lines
