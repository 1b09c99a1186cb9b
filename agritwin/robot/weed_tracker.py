"""Weed tracks in field coordinates: detections of many frames merged into one track per weed.

Each detection's box is projected to the ground (its bottom edge, the plant's nearest ground point) with the
camera model and placed in the field frame with the pose the robot had when the frame was taken (from odometry or
the estimator), so tracks stay put while the robot moves. A detection joins the nearest track within the gate,
otherwise it starts a new one; a track's position is the mean of its observations weighted by how close the
camera was (near views are sharper and suffer less from the plant's height), its class the vote of its
detections (a track whose vote is split gets both herbicides, `WeedTrack.kinds`).

A box touching the image border holds only part of the plant: its projection is short and off-centre (the last
views before the boom, at the bottom of the frame, are such boxes and would weigh most), and its class is wrong
far more often (11 % vs 1.2 % of weed detections in `benchmarks/spray_eval.py` frames). Such *partial*
detections keep a track alive and count as hits, but move its position and size and vote on its class only
with a small weight, so a track seen whole is placed and classified by its whole views. Pure numpy, no PyBullet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.types import Pose2D

KINDS = ("broad", "narrow")
# Refinements of the centre row (the first guess is one bottom-row radius beyond the bottom edge).
ITERATIONS = 2


@dataclass(frozen=True)
class TrackerParams:
    """gate_m: a detection joins a track whose position is at most this far; min_hits: a track is confirmed
    (handed to the sprayer) after this many detections; forget_behind_m: tracks this far behind the robot
    centre are dropped; min_range_m: the ground distance (from the camera's foot) that caps the weight of the
    nearest views; edge_height_m: per class (KINDS order), the height above the ground of the leaves that make
    the box's bottom and side edges (rendered weeds: rosettes ~2 cm up, grass blades leaning out higher), so the
    edges are cut with that plane rather than the ground (measured on rendered frames: with 0 the tracks sat
    2.2 cm too far ahead and 1.2 cm too far out, `benchmarks/spray_eval.py --diagnose`).
    border_px: a box within this many pixels of the image border is partial; partial_weight: the factor on a
    partial detection's position weight and class vote. radius_gain: per class (KINDS order), true radius over
    the box's half ground width (leaves and blades do not fill the plant's disc, and a grass tuft's thin blade
    tips fall below the vegetation threshold: on rendered frames the box gives 0.92 of a broad weed's radius and
    0.65 of a grass's; the narrow gain 1.25 corrects half of it, the scheduler's margins the rest — the full 1.54
    cost 2 points of saving for no more weeds hit in `benchmarks/spray_eval.py`).
    mixed_share: a track whose minority class holds at least this share of the vote is taken for a mixed patch
    (a grass plant inside a broad-leaf rosette makes one blob whose class flips between views) and gets both
    herbicides (`WeedTrack.kinds`); above 0.5 never."""

    gate_m: float = 0.08
    min_hits: int = 2
    forget_behind_m: float = 0.5
    min_range_m: float = 0.3
    edge_height_m: tuple[float, float] = (0.02, 0.05)
    border_px: int = 1
    partial_weight: float = 0.01
    radius_gain: tuple[float, float] = (1.0, 1.25)
    mixed_share: float = 0.25


@dataclass(frozen=True)
class GroundDetections:
    """Detections of one frame on the ground: field xy (N×2), radius (m, half the box's ground width), class,
    score, the distance from the camera's foot to each (m), and whether its box touches the image border."""

    xy: np.ndarray
    radius_m: np.ndarray
    kind: tuple[str, ...]
    score: np.ndarray
    range_m: np.ndarray
    partial: np.ndarray


@dataclass
class WeedTrack:
    id: int
    xy: np.ndarray
    radius_m: float
    hits: int
    votes: dict
    last_seen_s: float
    weight: float
    mixed_share: float = 1.0

    @property
    def kind(self) -> str:
        """The class with the larger vote (each detection votes its score, a partial one a small share of it)."""
        return max(KINDS, key=lambda k: self.votes.get(k, 0.0))

    @property
    def kinds(self) -> tuple[str, ...]:
        """The herbicides to spray: the winning class, and the other one too when it holds mixed_share of the vote."""
        total = sum(self.votes.values())
        return tuple(k for k in KINDS
                     if k == self.kind or (total > 0 and self.votes.get(k, 0.0) >= self.mixed_share * total))


def lift(ground_xy: np.ndarray, height_m: np.ndarray, camera: CameraModel) -> np.ndarray:
    """Where the rays that meet the ground at ground_xy (N×2, robot frame) pass the heights height_m (N)."""
    foot = camera.position_robot[None, :2]
    return foot + (ground_xy - foot) * (1.0 - height_m / camera.height_m)[:, None]


def detections_to_ground(detections: Sequence, *, camera: CameraModel, frame_pose: Pose2D,
                         edge_height_m: tuple[float, ...] = (0.0, 0.0), border_px: int = 0) -> GroundDetections:
    """Project WeedDetection-like boxes (x_px, y_px, width_px, height_px, kind, score) to the field frame; the
    box edges are taken at edge_height_m (per class, KINDS order) above the ground. A box within border_px of
    the image border is flagged partial."""
    n = len(detections)
    if n == 0:
        z = np.zeros(0)
        return GroundDetections(np.zeros((0, 2)), z, (), z, z, np.zeros(0, dtype=bool))
    box = np.array([[d.x_px, d.y_px, d.width_px, d.height_px] for d in detections], dtype=float)
    partial = ((box[:, 0] <= border_px) | (box[:, 1] <= border_px)
               | (box[:, 0] + box[:, 2] >= camera.width_px - border_px)
               | (box[:, 1] + box[:, 3] >= camera.height_px - border_px))
    # Without camera roll an image row is a line of constant forward distance on the ground, so the box's bottom
    # edge gives the plant's nearest ground point (its top projects higher, i.e. farther away) and the centre is
    # one radius beyond it. The radius and the lateral position come from the box's side edges at the centre's
    # row. Pixel centres: a box of width w starting at column x spans pixel centres x .. x + w - 1.
    cu = box[:, 0] + (box[:, 2] - 1) / 2
    bottom = box[:, 1] + box[:, 3] - 1
    u_left, u_right = box[:, 0] - 0.5, box[:, 0] + box[:, 2] - 0.5
    h = np.array([edge_height_m[KINDS.index(d.kind)] if d.kind in KINDS else 0.0 for d in detections])

    def edges(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        left = lift(camera.pixels_to_ground(np.stack([u_left, v], axis=1)), h, camera)
        right = lift(camera.pixels_to_ground(np.stack([u_right, v], axis=1)), h, camera)
        return (left + right) / 2, np.linalg.norm(left - right, axis=1)

    near = lift(camera.pixels_to_ground(np.stack([cu, bottom], axis=1)), h, camera)
    _, width_m = edges(bottom)
    centre_r = near + np.stack([width_m / 2, np.zeros(n)], axis=1)
    for _ in range(ITERATIONS):
        v_centre = camera.ground_to_pixels(centre_r)[0][:, 1]
        mid, width_m = edges(np.minimum(v_centre, bottom))
        centre_r = np.stack([near[:, 0] + width_m / 2, mid[:, 1]], axis=1)
    rng = np.hypot(centre_r[:, 0] - camera.forward_m, centre_r[:, 1] - camera.lateral_m)
    c, s = math.cos(frame_pose.yaw_rad), math.sin(frame_pose.yaw_rad)
    xy = np.stack([frame_pose.x_m + c * centre_r[:, 0] - s * centre_r[:, 1],
                   frame_pose.y_m + s * centre_r[:, 0] + c * centre_r[:, 1]], axis=1)
    ok = np.isfinite(xy).all(axis=1) & np.isfinite(width_m)
    kinds = tuple(d.kind for d, k in zip(detections, ok) if k)
    score = np.array([d.score for d in detections], dtype=float)
    return GroundDetections(xy[ok], width_m[ok] / 2, kinds, score[ok], rng[ok], partial[ok])


@dataclass
class WeedTracker:
    """Tracks of the weeds seen so far, in field coordinates."""

    camera: CameraModel
    params: TrackerParams = field(default_factory=TrackerParams)
    tracks: list[WeedTrack] = field(default_factory=list)
    _next_id: int = 0

    def update(self, detections: Sequence, *, frame_pose: Pose2D, t_s: float) -> GroundDetections:
        """Merge one frame's detections into the tracks; returns them on the ground."""
        p = self.params
        g = detections_to_ground(detections, camera=self.camera, frame_pose=frame_pose,
                                 edge_height_m=p.edge_height_m, border_px=p.border_px)
        if len(g.xy) == 0:
            return g
        share = np.where(g.partial, p.partial_weight, 1.0)
        radius = g.radius_m * np.array([p.radius_gain[KINDS.index(k)] if k in KINDS else 1.0 for k in g.kind])
        weights = share / np.maximum(g.range_m, p.min_range_m) ** 2
        taken: set[int] = set()
        pos = np.array([t.xy for t in self.tracks]).reshape(-1, 2)
        # Greedy nearest-first association: each track takes at most one detection per frame.
        pairs = []
        if len(pos):
            d = np.linalg.norm(g.xy[:, None, :] - pos[None, :, :], axis=2)
            for i, j in zip(*np.nonzero(d <= self.params.gate_m)):
                pairs.append((d[i, j], int(i), int(j)))
            pairs.sort()
        used: set[int] = set()
        for _, i, j in pairs:
            if i in used or j in taken:
                continue
            used.add(i)
            taken.add(j)
            self._merge(self.tracks[j], g, i, float(radius[i]), float(weights[i]), float(share[i]) * float(g.score[i]),
                        t_s)
        for i in range(len(g.xy)):
            if i not in used:
                self.tracks.append(WeedTrack(self._next_id, g.xy[i].copy(), float(radius[i]), 1,
                                             {g.kind[i]: float(share[i]) * float(g.score[i])}, t_s,
                                             float(weights[i]), p.mixed_share))
                self._next_id += 1
        return g

    @staticmethod
    def _merge(tr: WeedTrack, g: GroundDetections, i: int, radius_m: float, w: float, vote: float, t_s: float) -> None:
        total = tr.weight + w
        tr.xy = (tr.xy * tr.weight + g.xy[i] * w) / total
        tr.radius_m = (tr.radius_m * tr.weight + radius_m * w) / total
        tr.weight = total
        tr.hits += 1
        tr.votes[g.kind[i]] = tr.votes.get(g.kind[i], 0.0) + vote
        tr.last_seen_s = t_s

    def confirmed(self) -> list[WeedTrack]:
        return [t for t in self.tracks if t.hits >= self.params.min_hits]

    def prune(self, pose_now: Pose2D) -> None:
        """Drop the tracks the robot has left behind."""
        if not self.tracks:
            return
        c, s = math.cos(pose_now.yaw_rad), math.sin(pose_now.yaw_rad)
        pos = np.array([t.xy for t in self.tracks])
        ahead = c * (pos[:, 0] - pose_now.x_m) + s * (pos[:, 1] - pose_now.y_m)
        self.tracks = [t for t, a in zip(self.tracks, ahead) if a > -self.params.forget_behind_m]
