"""Headland turn paths: from the exit pose beyond one row's end to the entry pose before the next row's start.

Worked in the exit pose's frame (x along the row just left, y to its left); the next row lies |y| = w away and is
driven the opposite way. Candidates, in order of preference:
  "U"     two quarter arcs of radius r joined by a straight along the headland (r = w/2 gives the semicircle);
          r = min(turn_radius, w/2), shrunk down to min_turn_radius to fit the headland.
  "omega" when w < 2·min_turn_radius (rows too close for a U at that radius): a short arc away from the next row,
          a large arc round, a short arc back, all of radius min_turn_radius (the bulb/Ω turn).
  "tight" a U with a radius below min_turn_radius (down to the near-pivot tight_turn_radius) when the headland is
          too narrow for the others; a skid-steer can do it, at the cost of more soil scuffing.
Straights before/after take up a difference in where the two rows end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agritwin.robot.mission import MissionError
from agritwin.model.angles import wrap_angle
from agritwin.robot.path import Path
from agritwin.types import Pose2D


# Radii are compared with this slack: rows exactly 2·min_turn_radius apart (0.75 m, 0.375 m) must get their U-turn,
# whatever rounding the poses went through.
_RADIUS_TOLERANCE_M = 1e-6


@dataclass(frozen=True)
class TurnParams:
    turn_radius_m: float = 1.0
    min_turn_radius_m: float = 0.375
    tight_turn_radius_m: float = 0.1
    step_m: float = 0.02
    antiparallel_tolerance_rad: float = 0.35


@dataclass(frozen=True)
class TurnPlan:
    """path: field frame, s from 0 at the exit pose. kind: "U", "omega" or "tight". radius_m: its arc radius.
    forward_extent_m: the path's furthest point ahead of the exit pose, along the exit heading."""

    path: Path
    kind: str
    radius_m: float
    forward_extent_m: float


def plan_turn(start: Pose2D, goal: Pose2D, *, max_forward_m: float, params: TurnParams) -> TurnPlan:
    """A turn path from start to goal (the goal heading roughly opposite) reaching at most max_forward_m ahead of
    start along its heading. Raises MissionError when the legs are not opposite or no candidate fits."""
    c, s = math.cos(start.yaw_rad), math.sin(start.yaw_rad)
    dx, dy = goal.x_m - start.x_m, goal.y_m - start.y_m
    gx, gy = c * dx + s * dy, -s * dx + c * dy
    if abs(wrap_angle(goal.yaw_rad - start.yaw_rad - math.pi)) > params.antiparallel_tolerance_rad:
        raise MissionError("consecutive legs must be driven in opposite directions to be joined by a headland turn")
    w = abs(gy)
    if w <= 0:
        raise MissionError("the next row's start lies on the current row's line; no U-turn joins them")
    lead = max(gx, 0.0)  # straight driven ahead first when the next row ends further out
    budget = max_forward_m - lead
    plan = None
    r_u = min(params.turn_radius_m, w / 2.0, budget)
    if r_u >= params.min_turn_radius_m - _RADIUS_TOLERANCE_M:
        plan = ("U", r_u, _u_turn(lead, gx, w, r_u, params.step_m))
    elif w < 2.0 * params.min_turn_radius_m - _RADIUS_TOLERANCE_M:
        r = params.min_turn_radius_m
        x2 = math.sqrt(4.0 * r * r - (w / 2.0 + r) ** 2)
        if x2 + r <= budget:
            plan = ("omega", r, _omega_turn(lead, gx, w, r, params.step_m))
    if plan is None:
        r_t = min(w / 2.0, budget)
        if r_t >= params.tight_turn_radius_m:
            plan = ("tight", r_t, _u_turn(lead, gx, w, r_t, params.step_m))
    if plan is None:
        raise MissionError(f"no headland turn fits {max_forward_m:.2f} m ahead for rows {w:.2f} m apart")
    kind, radius, (pts, hd, kv) = plan
    side = 1.0 if gy > 0 else -1.0
    pts = pts * np.array([1.0, side])
    hd, kv = hd * side, kv * side
    rot = np.array([[c, -s], [s, c]])
    field_pts = pts @ rot.T + np.array([start.x_m, start.y_m])
    seg = np.linalg.norm(np.diff(field_pts, axis=0), axis=1)
    path = Path(points=field_pts, s_m=np.concatenate([[0.0], np.cumsum(seg)]), headings_rad=hd + start.yaw_rad,
                curvatures_1pm=kv)
    return TurnPlan(path=path, kind=kind, radius_m=radius, forward_extent_m=float(pts[:, 0].max()))


def _straight(p0, p1, heading: float, step: float):
    n = max(2, int(math.ceil(np.linalg.norm(np.subtract(p1, p0)) / step)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(p0) + t * (np.asarray(p1) - np.asarray(p0)), np.full(n, heading), np.zeros(n)


def _arc(center, r: float, h0: float, h1: float, step: float):
    """Arc of radius r round center, tangent heading going h0 → h1 (h1 > h0: left turn, else right)."""
    n = max(2, int(math.ceil(abs(h1 - h0) * r / step)) + 1)
    h = np.linspace(h0, h1, n)
    left = 1.0 if h1 > h0 else -1.0
    # Left turn: the centre is on the left of the tangent, so the point is centre + r·(sin h, −cos h).
    pts = np.asarray(center) + left * r * np.stack([np.sin(h), -np.cos(h)], axis=1)
    return pts, h, np.full(n, left / r)


def _join(pieces):
    pts, hd, kv = [], [], []
    for i, (p, h, k) in enumerate(pieces):
        cut = 0 if i == 0 else 1  # each piece starts where the previous one ended
        if len(p) - cut <= 0:
            continue
        pts.append(p[cut:]); hd.append(h[cut:]); kv.append(k[cut:])
    pts, hd, kv = np.concatenate(pts), np.concatenate(hd), np.concatenate(kv)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
    return pts[keep], hd[keep], kv[keep]


def _u_turn(lead: float, gx: float, w: float, r: float, step: float):
    """Left U-turn in the exit frame: ahead to x = lead, quarter arc, straight, quarter arc, back to x = gx."""
    return _join([
        _straight((0.0, 0.0), (lead, 0.0), 0.0, step),
        _arc((lead, r), r, 0.0, math.pi / 2, step),
        _straight((lead + r, r), (lead + r, w - r), math.pi / 2, step),
        _arc((lead, w - r), r, math.pi / 2, math.pi, step),
        _straight((lead, w), (gx, w), math.pi, step),
    ])


def _omega_turn(lead: float, gx: float, w: float, r: float, step: float):
    """Left Ω turn (w < 2r): right arc by α, left arc by π + 2α round a centre x2 ahead, right arc by α."""
    x2 = math.sqrt(4.0 * r * r - (w / 2.0 + r) ** 2)
    alpha = math.atan2(x2, w / 2.0 + r)
    return _join([
        _straight((0.0, 0.0), (lead, 0.0), 0.0, step),
        _arc((lead, -r), r, 0.0, -alpha, step),
        _arc((lead + x2, w / 2.0), r, -alpha, math.pi + alpha, step),
        _arc((lead, w + r), r, math.pi + alpha, math.pi, step),
        _straight((lead, w), (gx, w), math.pi, step),
    ])
