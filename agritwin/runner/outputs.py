"""Writing a run's results: metrics.json, trajectory.csv, report.png, and the one-screen summary.

The trajectory is streamed to disk while the run goes, flushed at every control tick (a write of a few hundred
bytes, nothing next to a frame's rendering), so a `kill -9` loses nothing recorded before the last tick;
metrics.json and report.png are written atomically at the end (temp + rename).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Optional

from agritwin.atomic import write_text_atomic
from agritwin.runner.simrun import TRAJECTORY_COLUMNS, RunResult
from agritwin.viz.report import write_report



def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6f}"
    return str(v)


class TrajectoryStream:
    """trajectory.csv written as the run records it: the run's observer hands it the records at every control
    tick and it appends the samples it has not written yet (rows come in time order, robots interleaved)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._fh = self.path.open("w", newline="")
        self._writer = csv.writer(self._fh)
        self._writer.writerow(TRAJECTORY_COLUMNS)
        self._fh.flush()
        self._written: dict[str, int] = {}
        self.rows = 0

    def update(self, records: dict) -> None:
        if self._fh.closed:
            return
        for rid, rec in records.items():
            start, end = self._written.get(rid, 0), len(rec.samples)
            if end == start:
                continue
            self._writer.writerows([_fmt(v) for v in s] for s in rec.samples[start:end])
            # Counted right after the write: a signal between the two would repeat at most these rows.
            self._written[rid] = end
            self.rows += end - start
        self._fh.flush()  # to the OS: a kill -9 of this process no longer loses it

    def observer(self, _t: float, view) -> None:
        self.update(view.records)

    def close(self, records: Optional[dict] = None) -> None:
        if records is not None:
            self.update(records)
        if not self._fh.closed:
            self._fh.close()


def write_trajectory(result: RunResult, path: Path) -> None:
    stream = TrajectoryStream(path)
    stream.close(result.records)


def write_metrics(result: RunResult, path: Path) -> dict:
    metrics = result.metrics()
    write_text_atomic(path, json.dumps(metrics, indent=2, sort_keys=True, allow_nan=True) + "\n")
    return metrics


def write_all(result: RunResult, out_dir: Path, *, trajectory: Optional[TrajectoryStream] = None) -> dict:
    """metrics.json and report.png; trajectory.csv too unless it was streamed (then the stream is completed)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    if result.scenario.outputs.trajectory:
        if trajectory is not None:
            trajectory.close(result.records)
        else:
            write_trajectory(result, out_dir / "trajectory.csv")
    if result.scenario.outputs.report:
        write_report(result, out_dir / "report.png")
    # Last, so a metrics.json on disk means the run's other files are complete.
    return write_metrics(result, out_dir / "metrics.json")


def write_interrupted_before_start(out_dir: Path, *, scenario: str, seed: int, wall_time_s: float) -> dict:
    """The result of a run stopped before its first step: nothing was recorded, and metrics.json says so."""
    metrics = {"scenario": scenario, "seed": seed, "robots": {},
               "sim": {"sim_time_s": 0.0, "wall_time_s": round(wall_time_s, 3), "real_time_factor": 0.0,
                       "interrupted": True, "all_done": False}}
    write_text_atomic(out_dir / "metrics.json", json.dumps(metrics, indent=2, sort_keys=True) + "\n")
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
    """The fleet block of the console summary: rows, coverage, messages; per robot its status (as the central unit
    last judged it), the rows it reported done of those it was given and the handovers; and the robots the central
    unit lost (silent past lost_after_s: their rows go to the others) apart from those only stale (silent a while)."""
    fleet = metrics.get("fleet")
    if fleet is None:
        return []
    rows, msgs = fleet["rows"], fleet["messages"]
    makespan = f"{fleet['makespan_s']:.0f} s" if fleet.get("makespan_s") is not None else "not finished"
    lines = [f"fleet: {rows['completed']}/{rows['total']} rows reported done ({rows.get('driven', '?')} driven, "
             f"{rows.get('driven_twice', 0)} twice, {rows['reassigned']} handed over), coverage "
             f"{fleet['coverage_fraction'] * 100:.0f} %, makespan {makespan}; robots' messages {msgs['sent']} sent, "
             f"{msgs['lost']} never arrived, {fleet.get('rejected', 0)} rejected"]
    link = fleet.get("link")
    if link:
        # The robots' count is of distinct messages (retransmitted until acknowledged); the link's of transmissions.
        up, down = link["uplink"], link["downlink"]
        lines[0] += (f"; link lost {up['lost']}/{up['sent']} transmissions up, {down['lost']}/{down['sent']} down")
    robots = fleet.get("robots", {})
    for rid, r in robots.items():
        moves = [f"{r[k]} {label}" for k, label in (("rows_taken_over", "taken over"),
                                                    ("rows_handed_over", "handed to others")) if r.get(k)]
        lines.append(f"  {rid:<6} {r['status']:<7} {r['rows_completed']}/{r['rows_assigned']} rows reported done"
                     + (f" ({', '.join(moves)})" if moves else "") + f", idle {r.get('idle_s', 0.0):.0f} s")
    lost = [f"{rid} ({r['rows_completed']}/{r['rows_assigned']} rows)"
            for rid, r in robots.items() if r.get("status") == "lost"]
    stale = [rid for rid, r in robots.items() if r.get("status") == "stale"]
    lines.append("lost robots: " + (", ".join(lost) if lost else "none")
                 + (f"; silent but not lost: {', '.join(stale)}" if stale else ""))
    return lines
