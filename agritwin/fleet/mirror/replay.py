"""A recorded run (`runs/.../trajectory.csv`, written by the runner) played into the mirror as if its robots were
on the link: `agritwin mirror --replay runs/x/trajectory.csv --scenario S.yaml`.

From the trajectory: the true pose, mode and row at the control rate; the progress along a row and the rows done
follow the run's own rule (distance done along the row in the driving direction; done within ROW_DONE_MARGIN_M of
its end, as `rows_completed` in metrics.json). The trajectory has no tank levels (the page shows none for a
replay), and crop damage and herbicide only as totals in metrics.json: when that file lies next to the trajectory,
its figures are reported at the end of the replay.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from agritwin.errors import AgritwinError
from agritwin.fleet.messages import ROBOT_ID_PATTERN, Telemetry, wire_mode
from agritwin.fleet.mirror.field_layout import FieldLayout
from agritwin.fleet.mirror.protocol import WorkReport
from agritwin.fleet.mirror.run_feed import ON_ROW_MODES, SIM_BATTERY_PCT, row_progress
from agritwin.model.angles import wrap_angle
from agritwin.scoring.follow import project_onto_polyline
from agritwin.model.trajectory import TRAJECTORY_COLUMNS

UNKNOWN_TANK_L = 0.0  # not in the trajectory; a replay robot's tanks are not shown (state.MirrorState)


@dataclass(frozen=True)
class Sample:
    t_s: float
    robot_id: str
    x_m: float
    y_m: float
    yaw_rad: float
    mode: str
    row_id: Optional[int]


def read_trajectory(path: Path) -> list[Sample]:
    """The samples of a trajectory.csv, checked: a bad file is one line naming the file, line and problem."""
    path = Path(path)
    try:
        fh = path.open(newline="")
    except OSError as exc:
        raise AgritwinError(f"{path}: cannot read ({exc.strerror})") from None
    with fh:
        try:
            samples = _samples(path, csv.reader(fh))
        except (UnicodeDecodeError, csv.Error) as exc:  # a binary or garbled file
            raise AgritwinError(f"{path}: not a trajectory.csv ({exc})") from None
    if not samples:
        raise AgritwinError(f"{path}: no samples")
    return samples


def _samples(path: Path, reader) -> list[Sample]:
    header = next(reader, None)
    if header is None or tuple(header) != TRAJECTORY_COLUMNS:
        raise AgritwinError(f"{path}: not a trajectory.csv (expected the columns {', '.join(TRAJECTORY_COLUMNS)})")
    col = {name: i for i, name in enumerate(TRAJECTORY_COLUMNS)}
    samples = []
    for n, row in enumerate(reader, start=2):
        try:
            if len(row) != len(TRAJECTORY_COLUMNS):
                raise ValueError(f"{len(row)} fields, expected {len(TRAJECTORY_COLUMNS)}")
            s = Sample(t_s=float(row[col["time_s"]]), robot_id=row[col["robot"]], x_m=float(row[col["x_m"]]),
                       y_m=float(row[col["y_m"]]), yaw_rad=float(row[col["yaw_rad"]]), mode=row[col["mode"]],
                       row_id=int(row[col["row_id"]]) if row[col["row_id"]] else None)
            if not all(math.isfinite(v) for v in (s.t_s, s.x_m, s.y_m, s.yaw_rad)):
                raise ValueError("a number is not finite")
            if not ROBOT_ID_PATTERN.match(s.robot_id):
                raise ValueError(f"robot {s.robot_id!r} is not a robot id")
        except ValueError as exc:
            raise AgritwinError(f"{path}: line {n}: {exc}") from None
        samples.append(s)
    return samples


def row_progress_m(samples: list[Sample], layout: FieldLayout) -> np.ndarray:
    """Distance done along its row at each sample (NaN off the rows), in the robot's driving direction."""
    out = np.full(len(samples), np.nan)
    by_row: dict[int, list[int]] = {}
    for i, s in enumerate(samples):
        if s.row_id is not None and layout.row(s.row_id) is None:
            raise AgritwinError(f"trajectory: row {s.row_id} is not in the field {layout.name!r} (wrong --field?)")
        if s.row_id is not None and s.mode in ON_ROW_MODES:
            by_row.setdefault(s.row_id, []).append(i)
    for row_id, idx in by_row.items():
        row = layout.row(row_id)
        xy = np.array([(samples[i].x_m, samples[i].y_m) for i in idx])
        proj = project_onto_polyline(xy, row.line)
        yaw = np.array([samples[i].yaw_rad for i in idx])
        forward = np.abs(wrap_angle(yaw - proj.tangent_rad)) <= np.pi / 2
        along = np.where(forward, proj.along_m, row.length_m - proj.along_m)
        out[np.array(idx)[proj.inside]] = along[proj.inside]
    return out


def replay_messages(samples: list[Sample], layout: FieldLayout, *, metrics: Optional[dict] = None
                    ) -> list[tuple[float, object]]:
    """(time, message) in time order: a work report per robot at its start, its telemetry at every sample, and
    at its end a work report with the run's totals (`read_metrics_beside`, if given)."""
    along = row_progress_m(samples, layout)
    lengths = {r.row_id: r.length_m for r in layout.rows}
    out: list[tuple[float, object]] = []
    robots = sorted({s.robot_id for s in samples})
    rows_of = {rid: sorted({s.row_id for s in samples if s.robot_id == rid and s.row_id is not None})
               for rid in robots}
    first = {rid: min(s.t_s for s in samples if s.robot_id == rid) for rid in robots}
    last = {rid: max(s.t_s for s in samples if s.robot_id == rid) for rid in robots}
    for rid in robots:
        out.append((first[rid], _work(rid, first[rid], rows_of[rid], None)))
    best: dict[str, dict[int, float]] = {rid: {} for rid in robots}
    order = sorted(range(len(samples)), key=lambda i: (samples[i].t_s, samples[i].robot_id))
    for i in order:
        s = samples[i]
        done = best[s.robot_id]
        if not np.isnan(along[i]):
            done[s.row_id] = max(done.get(s.row_id, 0.0), float(along[i]))
        progress, completed = row_progress(s.row_id, done, lengths)
        mode = wire_mode(s.mode)
        out.append((s.t_s, Telemetry(robot_id=s.robot_id, seq=0, stamp_s=s.t_s, x_m=s.x_m, y_m=s.y_m,
                                     heading_rad=s.yaw_rad, row_id=s.row_id, progress_pct=progress,
                                     mode=mode, tank_broad_l=UNKNOWN_TANK_L,
                                     tank_narrow_l=UNKNOWN_TANK_L, battery_pct=SIM_BATTERY_PCT,
                                     completed_rows=completed, spray_events=())))
    if metrics is not None:
        for rid in robots:
            out.append((last[rid], _work(rid, last[rid], rows_of[rid], metrics.get(rid))))
    out.sort(key=lambda item: item[0])  # stable: a robot's first work report stays before its telemetry
    return out


def _work(rid: str, t_s: float, rows: list[int], final: Optional[dict]) -> WorkReport:
    final = final or {}
    return WorkReport(robot_id=rid, seq=0, stamp_s=t_s, source="replay",
                      plants_damaged=final.get("plants_damaged", 0), rows_assigned=tuple(rows),
                      herbicide_used_l=final.get("litres_used", 0.0),
                      herbicide_blanket_l=final.get("litres_blanket", 0.0))


def read_metrics_beside(trajectory: Path) -> Optional[dict]:
    """{robot: {"plants_damaged", "litres_used", "litres_blanket"}} from the metrics.json beside a trajectory
    (None without one); a file that is not a run's metrics is one line naming it and the problem."""
    path = Path(trajectory).with_name("metrics.json")
    if not path.is_file():
        return None
    try:
        metrics = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise AgritwinError(f"{path}: cannot read ({exc})") from None
    robots = metrics.get("robots") if isinstance(metrics, dict) else None
    if not isinstance(robots, dict):
        raise AgritwinError(f"{path}: not a run's metrics.json (no \"robots\" object)")
    out = {}
    for rid, m in robots.items():
        weeds = m.get("weeds") if isinstance(m, dict) else None
        weeds = weeds if isinstance(weeds, dict) else {}
        figures = {"plants_damaged": m.get("plants_damaged", 0) if isinstance(m, dict) else None,
                   "litres_used": weeds.get("litres_used", 0.0), "litres_blanket": weeds.get("litres_blanket", 0.0)}
        for name, value in figures.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise AgritwinError(f"{path}: robots.{rid}: {name} must be a number >= 0, got {value!r}")
        if not isinstance(figures["plants_damaged"], int):
            raise AgritwinError(f"{path}: robots.{rid}: plants_damaged must be a whole number")
        out[rid] = {k: (v if k == "plants_damaged" else float(v)) for k, v in figures.items()}
    return out
