"""Row-following scores from true trajectories and the planted row centre-lines: cross-track and heading error,
progress along a row, how far the robot's map was from the planted rows. Pure numpy."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np

from agritwin.model.angles import wrap_angle

POINT_CHUNK = 512


@dataclass(frozen=True)
class Projection:
    signed_m: np.ndarray  # > 0: the point lies left of the centre-line (looking along it)
    along_m: np.ndarray  # arc length of the foot point from the line's start
    tangent_rad: np.ndarray  # direction of the line at the foot point
    inside: np.ndarray  # the foot point falls strictly within the line (not clamped to an end)


def project_onto_polyline(points: np.ndarray, line: np.ndarray) -> Projection:
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    a, b = line[:-1], line[1:]
    d = b - a
    seg_len = np.linalg.norm(d, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    out = [np.empty(len(pts)) for _ in range(3)]
    inside = np.empty(len(pts), dtype=bool)
    for lo in range(0, len(pts), POINT_CHUNK):
        q = pts[lo:lo + POINT_CHUNK]
        rel = q[:, None, :] - a[None, :, :]
        t = np.clip((rel * d[None]).sum(-1) / np.maximum(seg_len**2, 1e-18)[None], 0.0, 1.0)
        foot = a[None] + t[..., None] * d[None]
        dist2 = ((q[:, None, :] - foot) ** 2).sum(-1)
        k = dist2.argmin(axis=1)
        idx = np.arange(len(q))
        dk, tk = d[k], t[idx, k]
        cross = dk[:, 0] * (q[:, 1] - a[k, 1]) - dk[:, 1] * (q[:, 0] - a[k, 0])
        out[0][lo:lo + len(q)] = np.sign(cross) * np.sqrt(dist2[idx, k])
        out[1][lo:lo + len(q)] = cum[k] + tk * seg_len[k]
        out[2][lo:lo + len(q)] = np.arctan2(dk[:, 1], dk[:, 0])
        inside[lo:lo + len(q)] = ~(((k == 0) & (tk <= 0.0)) | ((k == len(a) - 1) & (tk >= 1.0)))
    return Projection(out[0], out[1], out[2], inside)


@dataclass(frozen=True)
class FollowStats:
    cte_rms_m: float
    cte_mean_abs_m: float
    cte_p95_m: float
    cte_max_m: float
    heading_rms_deg: float
    samples: int

    def as_dict(self) -> dict:
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


def follow_stats(cte_m: np.ndarray, heading_err_rad: np.ndarray) -> FollowStats:
    cte = np.abs(np.asarray(cte_m, dtype=float))
    if len(cte) == 0:
        nan = float("nan")
        return FollowStats(nan, nan, nan, nan, nan, 0)
    return FollowStats(
        cte_rms_m=float(np.sqrt(np.mean(cte**2))),
        cte_mean_abs_m=float(np.mean(cte)),
        cte_p95_m=float(np.percentile(cte, 95)),
        cte_max_m=float(np.max(cte)),
        heading_rms_deg=float(np.degrees(np.sqrt(np.mean(wrap_angle(heading_err_rad) ** 2)))),
        samples=int(len(cte)),
    )


@dataclass(frozen=True)
class RowSample:
    """One true pose scored against the planted row it is on: cross-track and heading error (None when the foot
    point falls off the line's ends) and the distance done along the row in the driving direction."""

    cte_m: Optional[float]
    heading_rad: Optional[float]
    progress_m: Optional[float]


def row_sample(xy: np.ndarray, yaw_rad: float, line: np.ndarray) -> RowSample:
    proj = project_onto_polyline(np.asarray(xy, dtype=float)[None], line)
    if not proj.inside[0]:
        return RowSample(None, None, None)
    # Either driving direction is "along the row".
    d = float(wrap_angle(yaw_rad - proj.tangent_rad[0]))
    head = d if abs(d) <= math.pi / 2 else float(wrap_angle(d + math.pi))
    length = float(np.linalg.norm(np.diff(line, axis=0), axis=1).sum())
    forward = abs(float(wrap_angle(yaw_rad - proj.tangent_rad[0]))) <= math.pi / 2
    s = float(proj.along_m[0])
    return RowSample(float(proj.signed_m[0]), head, s if forward else length - s)


def map_error_rms(xy_by_row: Mapping[int, np.ndarray], *, planted: Mapping[int, np.ndarray],
                  planned: Mapping[int, np.ndarray]) -> Optional[float]:
    """How far the robot's map was from the planted rows where it drove them: at each scored position (on a row),
    the distance from the planted centre-line's point beside the robot to the planned centre-line; rms, metres
    (None without positions)."""
    errors = []
    for row, xy in sorted(xy_by_row.items()):
        pts = np.asarray(xy, dtype=float)
        proj = project_onto_polyline(pts, planted[row])
        foot = pts - proj.signed_m[:, None] * np.stack([-np.sin(proj.tangent_rad), np.cos(proj.tangent_rad)], axis=1)
        errors.append(project_onto_polyline(foot, planned[row]).signed_m)
    if not errors:
        return None
    return round(float(np.sqrt(np.mean(np.square(np.concatenate(errors))))), 6)
