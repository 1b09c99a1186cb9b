"""Crop damage by the wheels, counted geometrically (plants have no collision shapes). Pure numpy.

A wheel damages a plant when its ground footprint covers the plant's stem, widened by a fraction of the
plant's radius (a wheel brushing the outer leaves does not kill a plant; one crushing the leaves near the
stem does). The footprint is a disc as wide as the tyre; passing the wheel positions of the previous call
sweeps it along the segment between them (a capsule), so no plant is skipped between calls however fast the
robot moves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DamageParams:
    wheel_width_m: float = 0.08
    # Share of the plant's radius inside which a tyre crushes the plant.
    plant_radius_fraction: float = 0.5

    def __post_init__(self) -> None:
        if self.wheel_width_m <= 0.0:
            raise ValueError(f"wheel_width_m must be > 0, got {self.wheel_width_m}")
        if not 0.0 <= self.plant_radius_fraction <= 1.0:
            raise ValueError(f"plant_radius_fraction must be in [0, 1], got {self.plant_radius_fraction}")


def count_new_damage(
    wheel_xy: np.ndarray,
    plant_xy: np.ndarray,
    plant_radius_m: np.ndarray,
    already_damaged: np.ndarray,
    *,
    params: DamageParams = DamageParams(),
    previous_wheel_xy: np.ndarray | None = None,
) -> np.ndarray:
    """Indices (into the N plants) of plants a wheel covers now that were not damaged before.

    wheel_xy: W×2 wheel ground contacts (m); plant_xy: N×2 stems (m); plant_radius_m: N; already_damaged: N
    bool. previous_wheel_xy: W×2 contacts at the previous call, to sweep each wheel's footprint between them.
    """
    wheels = np.asarray(wheel_xy, dtype=float).reshape(-1, 2)
    plants = np.asarray(plant_xy, dtype=float).reshape(-1, 2)
    radius = np.asarray(plant_radius_m, dtype=float).reshape(-1)
    damaged = np.asarray(already_damaged, dtype=bool).reshape(-1)
    if not len(plants) == len(radius) == len(damaged):
        raise ValueError(f"plant arrays differ in length: {len(plants)}, {len(radius)}, {len(damaged)}")
    candidates = np.flatnonzero(~damaged)
    if candidates.size == 0 or wheels.size == 0:
        return candidates[:0]
    stems = plants[candidates]
    start = wheels if previous_wheel_xy is None else np.asarray(previous_wheel_xy, dtype=float).reshape(-1, 2)
    if start.shape != wheels.shape:
        raise ValueError(f"previous_wheel_xy has shape {start.shape}, wheel_xy {wheels.shape}")
    # Closest point of each wheel's swept segment to each stem: W×N.
    seg = wheels - start
    seg_len2 = np.einsum("wi,wi->w", seg, seg)
    rel = stems[None, :, :] - start[:, None, :]
    t = np.einsum("wni,wi->wn", rel, seg) / np.where(seg_len2 > 0.0, seg_len2, 1.0)[:, None]
    t = np.clip(t, 0.0, 1.0)
    gap = rel - t[:, :, None] * seg[:, None, :]
    dist2 = np.einsum("wni,wni->wn", gap, gap)
    reach = params.wheel_width_m / 2.0 + params.plant_radius_fraction * radius[candidates]
    hit = (dist2 <= reach[None, :] ** 2).any(axis=0)
    return candidates[hit]
