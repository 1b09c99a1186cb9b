"""Scores a run's sprays against the field's ground truth: the `weeds` block of metrics.json.

The sprays are physical intervals of the boom's sections (tank, start, end); where they landed follows from the
robot's *true* trajectory, so localisation and latency errors count. The trajectory is resampled every
sample_step_m of travel and each open section's footprint rectangle is laid at every sample.

- A weed is *in the band* when the boom can reach it: its test points (the centre and four points at
  weed_cover_fraction × radius to its sides) all lie under some section's footprint at some sample.
- It is *sprayed with a tank* when all its test points were under open footprints of that tank's valves.
  Right tank: it received its own herbicide; wrong tank: only the other one; missed: none.
- A crop plant is *sprayed* when an open footprint overlaps its disc of crop_hit_fraction × radius; the crop
  plants counted are those whose centre passed under the boom's envelope (outermost section edges).
- Blanket spraying of the same band: every section open for the whole trajectory at the same flow.
Pure numpy, no PyBullet.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from agritwin.robot.sprayer import NozzleParams, SECONDS_PER_MINUTE
from agritwin.sim.field import KIND_BROAD, KIND_CROP, KIND_NARROW, Plants

TANK_OF_KIND = {KIND_BROAD: "broad", KIND_NARROW: "narrow"}
# Test points of a weed: its centre and four side points (unit offsets, scaled by cover fraction × radius).
TEST_OFFSETS = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


@dataclass(frozen=True)
class ScoringParams:
    """sample_step_m: trajectory resampling step (well below the footprint length); chunk_samples: samples
    processed at once (memory); weed_cover_fraction, crop_hit_fraction: see the module docstring."""

    sample_step_m: float = 0.005
    chunk_samples: int = 400
    weed_cover_fraction: float = 0.5
    crop_hit_fraction: float = 1.0


@dataclass(frozen=True)
class Trajectory:
    """The robot's true poses over the scored stretch: times (s), field xy (N×2), yaw (rad)."""

    t_s: np.ndarray
    xy: np.ndarray
    yaw_rad: np.ndarray


def resample(traj: Trajectory, *, step_m: float) -> Trajectory:
    """Poses every step_m of travel (and at both ends); a robot standing still keeps one sample."""
    t, xy, yaw = np.asarray(traj.t_s, float), np.asarray(traj.xy, float), np.unwrap(np.asarray(traj.yaw_rad, float))
    if len(t) < 2 or not np.all(np.diff(t) > 0):
        raise ValueError("a trajectory needs at least two poses at increasing times")
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    s_new = np.append(np.arange(0.0, s[-1], step_m), s[-1])
    keep = np.concatenate([[True], np.diff(s) > 0])  # np.interp needs increasing s
    s_k, t_k = s[keep], t[keep]
    t_new = np.interp(s_new, s_k, t_k)
    xy_new = np.stack([np.interp(t_new, t, xy[:, 0]), np.interp(t_new, t, xy[:, 1])], axis=1)
    return Trajectory(t_new, xy_new, np.interp(t_new, t, yaw))


def _open_matrix(t: np.ndarray, sprays: Sequence, n_sections: int, tanks: tuple[str, ...]) -> np.ndarray:
    """K×S×T bool: section s sprays tank T's herbicide at sample k."""
    out = np.zeros((len(t), n_sections, len(tanks)), dtype=bool)
    for sp in sprays:
        if not 0 <= sp.section < n_sections or sp.tank not in tanks:
            raise ValueError(f"spray of section {sp.section} tank {sp.tank!r} does not exist on this boom")
        out[:, sp.section, tanks.index(sp.tank)] |= (t >= sp.start_s) & (t < sp.end_s)
    return out


def _coverage(samples: Trajectory, points: np.ndarray, fp: np.ndarray, open_kst: np.ndarray, *,
              pad_m: np.ndarray, chunk: int) -> tuple[np.ndarray, np.ndarray]:
    """For P field points: reachable (P bool: under some footprint at some sample) and sprayed (P×T bool: under
    an open footprint of tank T). pad_m (P) grows each rectangle (a disc-overlap test when > 0)."""
    p, n_t = len(points), open_kst.shape[2]
    reach = np.zeros(p, dtype=bool)
    sprayed = np.zeros((p, n_t), dtype=bool)
    for k0 in range(0, len(samples.t_s), chunk):
        sl = slice(k0, k0 + chunk)
        c, s = np.cos(samples.yaw_rad[sl]), np.sin(samples.yaw_rad[sl])
        lo, hi = samples.xy[sl].min(axis=0) - 1.0, samples.xy[sl].max(axis=0) + 1.0
        near = np.flatnonzero(((points >= lo) & (points <= hi)).all(axis=1))
        if len(near) == 0:
            continue
        d = points[near][None, :, :] - samples.xy[sl][:, None, :]
        xr = c[:, None] * d[..., 0] + s[:, None] * d[..., 1]
        yr = -s[:, None] * d[..., 0] + c[:, None] * d[..., 1]
        pad = pad_m[near][None, :]
        for j, (x0, x1, y0, y1) in enumerate(fp):
            # Distance from the rectangle (0 inside); under it when within the pad.
            dx = np.maximum(np.maximum(x0 - xr, xr - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - yr, yr - y1), 0.0)
            under = (dx * dx + dy * dy <= pad * pad) if np.any(pad > 0) else (dx == 0) & (dy == 0)
            reach[near] |= under.any(axis=0)
            for k in range(n_t):
                sprayed[near, k] |= (under & open_kst[sl, j, k][:, None]).any(axis=0)
    return reach, sprayed


def score_spraying(plants: Plants, trajectory: Trajectory, sprays: Sequence, *, nozzle: NozzleParams,
                   params: ScoringParams, detail: bool = False) -> dict:
    """The `weeds` metrics of a run (JSON-able dict): see the module docstring for the definitions. detail: also
    the plant indices of the weeds in the band that were missed / sprayed with the wrong tank (for diagnosis)."""
    samples = resample(trajectory, step_m=params.sample_step_m)
    tanks = nozzle.tanks
    fp = nozzle.footprints()
    open_kst = _open_matrix(samples.t_s, sprays, len(fp), tanks)
    weed_idx = np.flatnonzero((plants.kind == KIND_BROAD) | (plants.kind == KIND_NARROW))
    crop_idx = np.flatnonzero(plants.kind == KIND_CROP)

    # Weeds: every test point must be reached / sprayed.
    n_w = len(weed_idx)
    r = plants.radius_m[weed_idx] * params.weed_cover_fraction
    pts = (plants.xy[weed_idx][:, None, :] + r[:, None, None] * TEST_OFFSETS[None]).reshape(-1, 2)
    reach, sprayed = _coverage(samples, pts, fp, open_kst, pad_m=np.zeros(len(pts)), chunk=params.chunk_samples)
    reach = reach.reshape(n_w, len(TEST_OFFSETS)).all(axis=1)
    sprayed = sprayed.reshape(n_w, len(TEST_OFFSETS), len(tanks)).all(axis=1)
    own = np.array([tanks.index(TANK_OF_KIND[int(k)]) if TANK_OF_KIND[int(k)] in tanks else -1
                    for k in plants.kind[weed_idx]], dtype=int)
    right = reach & (own >= 0) & sprayed[np.arange(n_w), np.maximum(own, 0)]
    any_tank = sprayed.any(axis=1)
    wrong = reach & ~right & any_tank

    # Crop: the boom's envelope (one rectangle from the outermost edges) decides which plants were passed.
    envelope = np.array([[fp[:, 0].min(), fp[:, 1].max(), fp[:, 2].min(), fp[:, 3].max()]])
    crop_xy = plants.xy[crop_idx]
    passed, _ = _coverage(samples, crop_xy, envelope, np.zeros((len(samples.t_s), 1, 1), bool),
                          pad_m=np.zeros(len(crop_idx)), chunk=params.chunk_samples)
    _, hit = _coverage(samples, crop_xy, fp, open_kst, pad_m=plants.radius_m[crop_idx] * params.crop_hit_fraction,
                       chunk=params.chunk_samples)
    crop_hit = hit.any(axis=1)

    duration_s = float(samples.t_s[-1] - samples.t_s[0])
    t0, t1 = float(samples.t_s[0]), float(samples.t_s[-1])
    by_tank = {k: 0.0 for k in tanks}
    for sp in sprays:
        by_tank[sp.tank] += nozzle.flow_lpm * max(min(sp.end_s, t1) - max(sp.start_s, t0), 0.0) / SECONDS_PER_MINUTE
    used = sum(by_tank.values())
    blanket = len(fp) * nozzle.flow_lpm * duration_s / SECONDS_PER_MINUTE
    path_m = float(np.linalg.norm(np.diff(samples.xy, axis=0), axis=1).sum())
    band_area = path_m * len(fp) * nozzle.footprint_width_m
    in_band = int(reach.sum())
    kinds = plants.kind[weed_idx]
    out = {
        "weeds_in_band": in_band,
        "weeds_in_band_broad": int((reach & (kinds == KIND_BROAD)).sum()),
        "weeds_in_band_narrow": int((reach & (kinds == KIND_NARROW)).sum()),
        "weeds_sprayed_right_tank": int(right.sum()),
        "weeds_sprayed_wrong_tank": int(wrong.sum()),
        "weeds_missed": int((reach & ~any_tank).sum()),
        "right_tank_fraction": round(float(right.sum()) / in_band, 4) if in_band else None,
        "weed_cover_fraction_in_band": round(float(np.sum(np.pi * plants.radius_m[weed_idx][reach] ** 2))
                                             / band_area, 4) if band_area > 0 else None,
        "crop_plants_passed": int(passed.sum()),
        "crop_plants_sprayed": int((crop_hit & passed).sum()),
        "crop_sprayed_fraction": round(float((crop_hit & passed).sum()) / int(passed.sum()), 4)
        if passed.any() else None,
        "litres_used": round(used, 5),
        "litres_by_tank": {k: round(v, 5) for k, v in by_tank.items()},
        "litres_blanket": round(blanket, 5),
        "herbicide_saving_fraction": round(1.0 - used / blanket, 4) if blanket > 0 else None,
        "band_length_m": round(path_m, 3),
        "band_width_m": round(len(fp) * nozzle.footprint_width_m, 4),
    }
    if detail:
        out["missed_weed_indices"] = weed_idx[reach & ~any_tank].tolist()
        out["wrong_weed_indices"] = weed_idx[wrong].tolist()
    return out
