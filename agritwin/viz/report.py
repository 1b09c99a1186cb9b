"""report.png with matplotlib: the field in metres (axes, scale bar, row numbers, legend) with the crop rows under
the driven paths and the sprays; the cross-track error over time; for fleet runs a timeline of who drove which row.

Reads a finished RunResult only (no PyBullet). Sprays: each logged spray's ground footprint, coloured by tank;
weeds the robot passed over and did not spray are marked "missed", those sprayed from the other tank "wrong tank".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agritwin.sim.field import KIND_BROAD, KIND_CROP, KIND_NARROW

PATH_COLOURS = ("tab:orange", "tab:purple", "tab:cyan", "tab:red", "tab:brown", "tab:olive")
TANK_COLOURS = {"broad": "tab:red", "narrow": "tab:blue"}
_T, _X, _Y, _YAW, _MODE, _ROW, _CTE = 0, 2, 3, 4, 10, 11, 12


@dataclass(frozen=True)
class ReportParams:
    width_in: float = 12.0
    map_height_in: float = 6.5
    panel_height_in: float = 2.4
    dpi: int = 100
    crop_dot_pt: float = 4.0
    weed_dot_pt: float = 3.0
    cte_limit_m: float = 0.08  # the error plot's y range (±); larger errors are clipped to its edge


def _scale_bar_m(span_m: float) -> float:
    """A round length near a fifth of the map's width."""
    target = span_m / 5
    step = 10 ** math.floor(math.log10(max(target, 1e-3)))
    for k in (5, 2, 1):
        if k * step <= target:
            return k * step
    return step


def draw_report(result, *, params: ReportParams = ReportParams()):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    fleet = result.fleet is not None
    heights = [params.map_height_in, params.panel_height_in] + ([params.panel_height_in] if fleet else [])
    fig, axes = plt.subplots(len(heights), 1, figsize=(params.width_in, sum(heights)),
                             gridspec_kw={"height_ratios": heights}, squeeze=False)
    ax = axes[0, 0]
    fm = result.field
    per = np.vstack([fm.perimeter, fm.perimeter[:1]])
    ax.plot(per[:, 0], per[:, 1], color="0.4", lw=1, label="field perimeter")
    plants = fm.plants
    crop = plants.kind == KIND_CROP
    ax.scatter(plants.xy[crop, 0], plants.xy[crop, 1], s=params.crop_dot_pt, color="tab:green", alpha=0.6,
               linewidths=0, label="crop plants (as planted)")
    weeds = (plants.kind == KIND_BROAD) | (plants.kind == KIND_NARROW)
    if weeds.any():
        ax.scatter(plants.xy[weeds, 0], plants.xy[weeds, 1], s=params.weed_dot_pt, color="0.35", alpha=0.5,
                   linewidths=0, label="weeds")
    for row in fm.rows:
        line = row.centerline
        # Above the paths (zorder), so the row a robot drove stays visible under its path.
        ax.plot(line[:, 0], line[:, 1], color="darkgreen", lw=0.7, zorder=4)
        ax.annotate(str(row.index), line[-1], xytext=(6, 0), textcoords="offset points", ha="left", va="center",
                    fontsize=8, color="darkgreen")
    ax.plot([], [], color="darkgreen", lw=0.7, label="crop rows (numbered at their end)")
    _sprays(ax, result)
    for k, rec in enumerate(result.records.values()):
        if rec.samples:
            xy = np.array([(s[_X], s[_Y]) for s in rec.samples])
            ax.plot(xy[:, 0], xy[:, 1], color=PATH_COLOURS[k % len(PATH_COLOURS)], lw=3.0, alpha=0.55,
                    solid_capstyle="round", zorder=3, label=f"{rec.robot_id}: path driven (dot: start)")
            ax.plot(*xy[0], marker="o", color=PATH_COLOURS[k % len(PATH_COLOURS)], ms=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, along the rows)")
    ax.set_ylabel("y (m)")
    span = float(np.ptp(per[:, 0]))
    bar = _scale_bar_m(span)
    ax.add_artist(AnchoredSizeBar(ax.transData, bar, f"{bar:g} m", loc="lower right", frameon=False,
                                  size_vertical=span / 200, pad=0.5))
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85, bbox_to_anchor=(1.01, 1.0))
    ax.set_title(f"{result.scenario.name} (seed {result.seed}): {result.sim_time_s:.0f} s simulated")
    _cte_panel(axes[1, 0], result, params)
    if fleet:
        _timeline(axes[2, 0], result)
    fig.tight_layout()
    return fig


def _sprays(ax, result) -> None:
    from matplotlib.patches import Polygon

    logs = getattr(result, "spray_logs", None) or {}
    seen_tanks = set()
    for rid, log in logs.items():
        for iv in log:
            x0, x1, y0, y1 = iv.footprint_robot
            p = iv.pose_at_start
            c, s = math.cos(p.yaw_rad), math.sin(p.yaw_rad)
            corners = np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
            world = np.column_stack([p.x_m + c * corners[:, 0] - s * corners[:, 1],
                                     p.y_m + s * corners[:, 0] + c * corners[:, 1]])
            colour = TANK_COLOURS.get(iv.tank, "tab:gray")
            ax.add_patch(Polygon(world, closed=True, facecolor=colour, alpha=0.35, edgecolor="none"))
            seen_tanks.add(iv.tank)
    for tank in sorted(seen_tanks):
        ax.fill([], [], color=TANK_COLOURS.get(tank, "tab:gray"), alpha=0.35, label=f"spray, {tank} tank")
    plants = result.field.plants
    missed, wrong = [], []
    for score in (result.weeds or {}).values():
        missed += score.get("missed_weed_indices", [])
        wrong += score.get("wrong_weed_indices", [])
    if missed:
        ax.scatter(plants.xy[missed, 0], plants.xy[missed, 1], marker="x", s=18, color="black", lw=0.8,
                   label="weed missed")
    if wrong:
        ax.scatter(plants.xy[wrong, 0], plants.xy[wrong, 1], marker="^", s=18, facecolor="none", edgecolor="red",
                   label="weed sprayed, wrong tank")


def _cte_panel(ax, result, params: ReportParams) -> None:
    for k, rec in enumerate(result.records.values()):
        t = np.array([s[_T] for s in rec.samples], dtype=float)
        e = np.array([np.nan if s[_CTE] is None else s[_CTE] for s in rec.samples], dtype=float)
        if len(t):
            ax.plot(t, np.clip(e, -params.cte_limit_m, params.cte_limit_m) * 100,
                    color=PATH_COLOURS[k % len(PATH_COLOURS)], lw=1, label=rec.robot_id)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_ylim(-params.cte_limit_m * 100, params.cte_limit_m * 100)
    ax.set_xlim(0, max(result.sim_time_s, 1e-3))
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("cross-track error (cm)")
    ax.set_title("cross-track error on rows (gaps: headland turns)", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)


def _timeline(ax, result) -> None:
    """Rows per robot over time (one bar per stretch on a row, labelled with the row), outages and breakdowns."""
    fs = result.scenario.fleet
    ids = list(result.records)
    for k, rid in enumerate(ids):
        rec = result.records[rid]
        stretches = []
        for s in rec.samples:
            row = s[_ROW]
            if stretches and stretches[-1][2] == row and row is not None:
                stretches[-1][1] = s[_T]
            elif row is not None:
                stretches.append([s[_T], s[_T], row])
        colour = PATH_COLOURS[k % len(PATH_COLOURS)]
        for t0, t1, row in stretches:
            ax.broken_barh([(t0, max(t1 - t0, 0.1))], (k - 0.35, 0.7), color=colour, alpha=0.8)
            ax.text((t0 + t1) / 2, k, str(row), ha="center", va="center", fontsize=7, color="white")
        for t0, t1 in fs.outages_s.get(rid, []):
            ax.broken_barh([(t0, t1 - t0)], (k - 0.45, 0.9), facecolor="none", edgecolor="black", hatch="//")
        if rid in fs.failures_s:
            ax.plot(fs.failures_s[rid], k, marker="X", color="red", ms=10)
    ax.broken_barh([], (0, 0), facecolor="none", edgecolor="black", hatch="//", label="link outage")
    ax.plot([], [], "X", color="red", label="breakdown")
    status = {rid: r.get("status") for rid, r in result.fleet.get("robots", {}).items()}
    ax.set_yticks(range(len(ids)))
    ax.set_yticklabels([f"{rid} ({status.get(rid, '?')})" for rid in ids])
    ax.set_xlim(0, max(result.sim_time_s, 1e-3))
    ax.set_xlabel("simulated time (s)")
    reassigned = result.fleet.get("rows", {}).get("reassigned", 0)
    ax.set_title(f"fleet timeline: rows driven per robot (numbers), {reassigned} rows handed over", fontsize=9)
    ax.legend(loc="upper right", fontsize=7)


def write_report(result, path: Path, *, params: ReportParams = ReportParams()) -> None:
    import matplotlib.pyplot as plt

    fig = draw_report(result, params=params)
    tmp = Path(path).with_name(f".{Path(path).name}.tmp.png")
    fig.savefig(tmp, dpi=params.dpi, bbox_inches="tight")  # the legend sits right of the map
    plt.close(fig)
    tmp.replace(path)
