"""A planar reference path (polyline with per-vertex heading and curvature), as driven by the controller.

Arc length s is measured from `s_origin_m` so that a leg's path, extended straight beyond both row ends, keeps
s = 0 at the row start and s = length at the row end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agritwin.model.angles import wrap_angle

from agritwin.types import Pose2D

# Segments shorter than this are dropped as duplicates: they carry no direction.
_MIN_SEGMENT_M = 1e-9


@dataclass(frozen=True)
class PathPoint:
    """The foot of a projection: arc length, signed offset of the query point (left of the path > 0), and the
    path's heading and curvature there."""

    s_m: float
    offset_m: float
    heading_rad: float
    curvature_1pm: float


@dataclass(frozen=True)
class Path:
    points: np.ndarray          # N×2 m
    s_m: np.ndarray             # N, cumulative arc length (m), starting at s_origin
    headings_rad: np.ndarray    # N, unwrapped tangent direction at each vertex
    curvatures_1pm: np.ndarray  # N, signed curvature at each vertex (left turn > 0)

    @staticmethod
    def from_polyline(points: np.ndarray, *, extend_m: float = 0.0) -> "Path":
        """A path through the polyline, headings and curvatures estimated from the vertices; extended straight by
        extend_m before the first and after the last point (s = 0 stays at the first given point)."""
        pts = _dedupe(np.asarray(points, dtype=float))
        seg = np.diff(pts, axis=0)
        seg_heading = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
        if len(pts) == 2:
            headings = np.array([seg_heading[0], seg_heading[0]])
        else:
            # A vertex's tangent is the mean of its two segments' directions (unwrapped, so no ±π jumps).
            headings = np.concatenate([[seg_heading[0]], 0.5 * (seg_heading[:-1] + seg_heading[1:]),
                                       [seg_heading[-1]]])
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(seg, axis=1))])
        curv = np.gradient(headings, s) if len(pts) > 2 else np.zeros(len(pts))
        if len(pts) > 2:
            # End vertices only see half a turn; the row is taken as straight beyond its ends.
            curv[0] = curv[-1] = 0.0
        path = Path(points=pts, s_m=s, headings_rad=headings, curvatures_1pm=curv)
        return path.extended(extend_m) if extend_m > 0 else path

    def extended(self, extend_m: float) -> "Path":
        """The path with straight pieces of extend_m added before the start and after the end."""
        h0, h1 = self.headings_rad[0], self.headings_rad[-1]
        t0 = np.array([math.cos(h0), math.sin(h0)])
        t1 = np.array([math.cos(h1), math.sin(h1)])
        pts = np.concatenate([[self.points[0] - extend_m * t0], self.points, [self.points[-1] + extend_m * t1]])
        s = np.concatenate([[self.s_m[0] - extend_m], self.s_m, [self.s_m[-1] + extend_m]])
        hd = np.concatenate([[h0], self.headings_rad, [h1]])
        kv = np.concatenate([[0.0], self.curvatures_1pm, [0.0]])
        return Path(points=pts, s_m=s, headings_rad=hd, curvatures_1pm=kv)

    @property
    def start_s_m(self) -> float:
        return float(self.s_m[0])

    @property
    def end_s_m(self) -> float:
        return float(self.s_m[-1])

    def position(self, s_m) -> np.ndarray:
        """Point(s) at arc length s (clamped to the path): shape (2,) for a scalar, (N, 2) for an array."""
        s = np.asarray(s_m, dtype=float)
        xy = np.stack([np.interp(s, self.s_m, self.points[:, 0]), np.interp(s, self.s_m, self.points[:, 1])], -1)
        return xy

    def heading(self, s_m: float) -> float:
        return float(np.interp(s_m, self.s_m, self.headings_rad))

    def curvature(self, s_m) -> np.ndarray | float:
        k = np.interp(s_m, self.s_m, self.curvatures_1pm)
        return float(k) if np.ndim(k) == 0 else k

    def pose(self, s_m: float) -> Pose2D:
        x, y = self.position(s_m)
        return Pose2D(float(x), float(y), wrap_angle(self.heading(s_m)))

    def project(self, xy, *, s_hint_m: float | None = None, window_back_m: float = 1.0,
                window_ahead_m: float = 2.0) -> PathPoint:
        """Nearest point of the path to xy. With s_hint_m, only segments within [hint - back, hint + ahead] are
        searched, so a path that comes back on itself (an Ω turn) is followed in order."""
        q = np.asarray(xy, dtype=float)
        a, b = self.points[:-1], self.points[1:]
        lo, hi = 0, len(a)
        if s_hint_m is not None:
            lo = max(0, int(np.searchsorted(self.s_m, s_hint_m - window_back_m, side="right")) - 1)
            hi = min(len(a), int(np.searchsorted(self.s_m, s_hint_m + window_ahead_m, side="left")) + 1)
            lo = min(lo, hi - 1)
        a, b = a[lo:hi], b[lo:hi]
        d = b - a
        seg_len2 = np.maximum((d * d).sum(axis=1), _MIN_SEGMENT_M)
        t = np.clip(((q - a) * d).sum(axis=1) / seg_len2, 0.0, 1.0)
        foot = a + t[:, None] * d
        dist2 = ((q - foot) ** 2).sum(axis=1)
        i = int(np.argmin(dist2))
        seg_s0 = self.s_m[lo + i]
        s = float(seg_s0 + t[i] * math.sqrt(seg_len2[i]))
        tangent = d[i] / math.sqrt(seg_len2[i])
        rel = q - foot[i]
        offset = float(tangent[0] * rel[1] - tangent[1] * rel[0])
        return PathPoint(s_m=s, offset_m=offset, heading_rad=wrap_angle(self.heading(s)),
                         curvature_1pm=float(self.curvature(s)))


def _dedupe(pts: np.ndarray) -> np.ndarray:
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"a path needs N×2 points, got shape {pts.shape}")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > _MIN_SEGMENT_M])
    pts = pts[keep]
    if len(pts) < 2:
        raise ValueError("a path needs at least two distinct points")
    return pts
