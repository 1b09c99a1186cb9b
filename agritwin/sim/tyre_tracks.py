"""Wheel marks of earlier passes (spraying, fertilising) in the soil's colour and texture: compacted strips along
the inter-rows, smoother and darker than the loose soil, with the tread's bars across them. Pure numpy/OpenCV;
the ground's relief is agritwin.sim.terrain's, not drawn here.

Which inter-rows carry tracks (every 2nd or 3rd, at a seeded phase: a tractor's wheels straddle several rows) and
how worn they are follow the appearance's seed, so every tile draws the same tracks.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class TrackParams:
    every_rows: tuple[int, ...] = (2, 3)  # a track in every k-th inter-row, k drawn from these
    width_m: tuple[float, float] = (0.22, 0.40)  # tyre width
    tread_pitch_m: float = 0.12  # distance between tread bars along the track
    tread_width_px: int = 2
    compaction_darkening: float = 0.18  # at full strength the strip reflects this much less
    detail_kept: float = 0.45  # share of the loose soil's texture (crumbs, straw) left visible on the strip
    tread_darkening: float = 0.22
    edge_blur_px: float = 2.0


@dataclass(frozen=True)
class Tracks:
    polylines: tuple[np.ndarray, ...]  # each N×2 world metres, a track's centre line
    width_m: float
    bars: np.ndarray  # K×2×2 world metres: tread bars' end points
    strength: float


def plan_tracks(rows, spacing_m: float, strength: float, seed: int, *, params: TrackParams = TrackParams()) -> Tracks:
    """Track centre lines half a spacing to the left of the chosen rows' centre lines (RowTruth-like objects)."""
    rng = np.random.default_rng([seed & 0xFFFFFFFF, 0x7A2E])
    k = int(rng.choice(params.every_rows))
    phase = int(rng.integers(0, k))
    width = float(rng.uniform(*params.width_m))
    lines, bars = [], []
    for row in rows:
        if (row.index - phase) % k:
            continue
        c = np.asarray(row.centerline, dtype=float)
        if len(c) < 2:
            continue
        d = np.gradient(c, axis=0)
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
        left = np.stack([-d[:, 1], d[:, 0]], axis=1)
        line = c + left * (spacing_m / 2.0)
        lines.append(line)
        seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(seg)])
        s = np.arange(rng.uniform(0, params.tread_pitch_m), arc[-1], params.tread_pitch_m)
        at = np.stack([np.interp(s, arc, line[:, 0]), np.interp(s, arc, line[:, 1])], axis=1)
        across = np.stack([np.interp(s, arc, left[:, 0]), np.interp(s, arc, left[:, 1])], axis=1)
        half = across * (width / 2.0)
        bars.append(np.stack([at - half, at + half], axis=1))
    bars_arr = np.concatenate(bars) if bars else np.zeros((0, 2, 2))
    return Tracks(polylines=tuple(lines), width_m=width, bars=bars_arr, strength=float(strength))


def draw_tracks(img: np.ndarray, tracks: Tracks, x0: float, y0: float, res_m_per_px: float, soil_rgb: np.ndarray,
                *, params: TrackParams = TrackParams()) -> None:
    """Press the tracks into a float32 H×W×3 tile whose pixel (0, 0) centre is at (x0 + ½res, y0 + ½res)."""
    n = img.shape[0]
    size_m = n * res_m_per_px
    reach = tracks.width_m
    mask = np.zeros((n, n), np.uint8)
    thick = max(1, int(round(tracks.width_m / res_m_per_px)))
    for line in tracks.polylines:
        inside = ((line[:, 0] > x0 - reach) & (line[:, 0] < x0 + size_m + reach)
                  & (line[:, 1] > y0 - reach) & (line[:, 1] < y0 + size_m + reach))
        if not inside.any():
            continue
        idx = np.nonzero(inside)[0]
        lo, hi = max(idx[0] - 1, 0), min(idx[-1] + 2, len(line))
        pts = np.round((line[lo:hi] - (x0, y0)) / res_m_per_px).astype(np.int32)
        cv2.polylines(mask, [pts], False, 255, thick, cv2.LINE_AA)
    if not mask.any():
        return
    tread = np.zeros((n, n), np.uint8)
    b = tracks.bars
    mid = b.mean(axis=1)
    near = ((mid[:, 0] > x0 - reach) & (mid[:, 0] < x0 + size_m + reach)
            & (mid[:, 1] > y0 - reach) & (mid[:, 1] < y0 + size_m + reach))
    for p1, p2 in np.round((b[near] - (x0, y0)) / res_m_per_px).astype(int):
        cv2.line(tread, (int(p1[0]), int(p1[1])), (int(p2[0]), int(p2[1])), 255, params.tread_width_px, cv2.LINE_AA)
    m = cv2.GaussianBlur(mask, (0, 0), params.edge_blur_px).astype(np.float32) * (tracks.strength / 255.0)
    m3 = m[:, :, None]
    compact = soil_rgb[None, None, :] * (1.0 - params.compaction_darkening)
    kept = params.detail_kept
    img += m3 * (compact + kept * (img - soil_rgb[None, None, :]) - img)
    img *= 1.0 - (tread.astype(np.float32) * (params.tread_darkening / 255.0) * m)[:, :, None]
