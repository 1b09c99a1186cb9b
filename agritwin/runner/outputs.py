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

import cv2
import numpy as np

from agritwin.atomic import write_image_atomic, write_text_atomic
from agritwin.runner.simrun import TRAJECTORY_COLUMNS, RunResult
from agritwin.viz.field_map import MapParams, draw_field_map

PATH_COLOURS_BGR = [(0, 215, 255), (255, 0, 255), (255, 255, 0), (0, 0, 255), (255, 128, 0), (128, 255, 0)]
PLOT_HEIGHT_PX = 260
PLOT_LIMIT_M = 0.08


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


def draw_report(result: RunResult) -> np.ndarray:
    """The field map with the driven paths on top, the cross-track error over time below."""
    canvas = draw_field_map(result.field, params=MapParams(max_size_px=1200), extra_height_px=PLOT_HEIGHT_PX)
    img = canvas.image
    for k, rec in enumerate(result.records.values()):
        colour = PATH_COLOURS_BGR[k % len(PATH_COLOURS_BGR)]
        xy = np.array([(s[2], s[3]) for s in rec.samples]) if rec.samples else np.zeros((0, 2))
        if len(xy) > 1:
            cv2.polylines(img, [canvas.to_px(xy).round().astype(np.int32)], False, colour, 2, cv2.LINE_AA)
        cv2.putText(img, rec.robot_id, (10 + 60 * k, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.55, colour, 2, cv2.LINE_AA)
    _plot_cte(img, result, top=canvas.height_px)
    return img


def _plot_cte(img: np.ndarray, result: RunResult, *, top: int) -> None:
    h, w = PLOT_HEIGHT_PX, img.shape[1]
    x0, x1, y0, y1 = 60, w - 20, top + 30, top + h - 30
    cv2.rectangle(img, (0, top), (w, top + h), (255, 255, 255), -1)
    cv2.rectangle(img, (x0, y0), (x1, y1), (120, 120, 120), 1)
    t_end = max(result.sim_time_s, 1e-3)

    def to_px(t, e):
        u = x0 + (x1 - x0) * t / t_end
        v = (y0 + y1) / 2 - (y1 - y0) / 2 * np.clip(e / PLOT_LIMIT_M, -1, 1)
        return u, v

    for e in (-PLOT_LIMIT_M / 2, 0.0, PLOT_LIMIT_M / 2):
        _, v = to_px(0, e)
        cv2.line(img, (x0, int(v)), (x1, int(v)), (220, 220, 220), 1)
        cv2.putText(img, f"{e * 100:+.0f} cm", (5, int(v) + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (60, 60, 60), 1)
    cv2.putText(img, f"cross-track error on rows (cm) over {t_end:.0f} s of simulated time", (x0, top + 20),
                cv2.FONT_HERSHEY_SIMPLEX, 0.5, (30, 30, 30), 1, cv2.LINE_AA)
    for k, rec in enumerate(result.records.values()):
        colour = PATH_COLOURS_BGR[k % len(PATH_COLOURS_BGR)]
        seg = []
        for s in rec.samples:
            if s[12] is None:
                if len(seg) > 1:
                    cv2.polylines(img, [np.array(seg, dtype=np.int32)], False, colour, 1, cv2.LINE_AA)
                seg = []
                continue
            seg.append(tuple(int(round(c)) for c in to_px(s[0], s[12])))
        if len(seg) > 1:
            cv2.polylines(img, [np.array(seg, dtype=np.int32)], False, colour, 1, cv2.LINE_AA)


def write_all(result: RunResult, out_dir: Path, *, trajectory: Optional[TrajectoryStream] = None) -> dict:
    """metrics.json and report.png; trajectory.csv too unless it was streamed (then the stream is completed)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    if result.scenario.outputs.trajectory:
        if trajectory is not None:
            trajectory.close(result.records)
        else:
            write_trajectory(result, out_dir / "trajectory.csv")
    if result.scenario.outputs.report:
        write_image_atomic(out_dir / "report.png", draw_report(result))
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
    lines.append(f"outputs: {out_dir}/")
    return "\n".join(lines)
