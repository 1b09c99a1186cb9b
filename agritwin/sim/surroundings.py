"""What the camera sees beyond the drawn ground: the field going on to the horizon (crop closing up with distance,
hazing into the sky) and the sky, with clouds by the appearance's cloud cover. Pure numpy.

The ground is drawn tile by tile only up to the camera's max range; without this, everything beyond it was a void.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np

from agritwin.sim.appearance import Appearance
from agritwin.sim.ground import _hash_uniform
from agritwin.sim.lighting import LightingSpec


@dataclass(frozen=True)
class SurroundParams:
    crop_closing_m: float = 12.0  # distance over which distant rows hide the soil between them
    far_crop_cover: float = 0.85
    haze_m: float = 500.0  # distance at which the haze reaches 63 %
    zenith_rgb: tuple[float, float, float] = (95.0, 140.0, 205.0)
    horizon_rgb: tuple[float, float, float] = (200.0, 212.0, 225.0)
    cloud_rgb: tuple[float, float, float] = (228.0, 230.0, 235.0)
    overcast_rgb: tuple[float, float, float] = (190.0, 193.0, 198.0)
    cloud_scale: float = 0.6  # cloud cells per unit of the cloud plane (ray slope)


def _noise2(seed: int, x: np.ndarray, y: np.ndarray, salt: int) -> np.ndarray:
    """Value noise in [0, 1] at scattered points (bilinear between hashed lattice values)."""
    ix, iy = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    fx, fy = x - ix, y - iy
    fx, fy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
    v = [_hash_uniform(seed, ix + dx, iy + dy, salt) for dy in (0, 1) for dx in (0, 1)]
    top = v[0] + (v[1] - v[0]) * fx
    bot = v[2] + (v[3] - v[2]) * fx
    return top + (bot - top) * fy


def leaf_rgb(look: Appearance) -> np.ndarray:
    r, g, b = colorsys.hsv_to_rgb(look.plant_hue_deg / 360.0, look.plant_saturation, look.plant_value)
    return np.array([r, g, b]) * 255.0


def draw_beyond(out: np.ndarray, mask: np.ndarray, rays: np.ndarray, eye: np.ndarray, *, look: Appearance,
                lighting: LightingSpec, soil_rgb: np.ndarray, crop_cover: float, max_range_m: float,
                params: SurroundParams = SurroundParams()) -> None:
    """Fill the pixels of `mask` (H×W bool) of `out` (H×W×3 uint8) whose world rays are `rays` (H×W×3)."""
    pr = params
    r = rays[mask]
    r = r / np.linalg.norm(r, axis=1, keepdims=True)
    down = r[:, 2] < -1e-6
    col = np.empty((len(r), 3), dtype=np.float32)
    horizon = np.asarray(pr.horizon_rgb)
    light = lighting.ambient + lighting.direct_fraction()
    sky_cover = max(look.cloud_cover, look.overcast)  # clouds that hold the sun back show in the sky
    if down.any():
        rd = r[down]
        dist = eye[2] / -rd[:, 2] * np.linalg.norm(rd[:, :2], axis=1)
        beyond = np.maximum(dist - max_range_m, 0.0)
        cover = crop_cover + (pr.far_crop_cover - crop_cover) * (1 - np.exp(-beyond / pr.crop_closing_m))
        ground = (soil_rgb[None, :] * (1 - cover[:, None]) + leaf_rgb(look)[None, :] * cover[:, None]) * light
        haze = (1 - np.exp(-dist / pr.haze_m))[:, None]
        col[down] = ground * (1 - haze) + horizon[None, :] * haze
    up = ~down
    if up.any():
        ru = r[up]
        elev = np.clip(ru[:, 2], 0.0, 1.0)[:, None]
        sky = horizon[None, :] + (np.asarray(pr.zenith_rgb) - horizon)[None, :] * np.sqrt(elev)
        # Clouds on a plane overhead: the ray's slope gives the point it meets; cover sets the threshold.
        slope = ru[:, :2] / np.maximum(ru[:, 2:3], 0.03) * pr.cloud_scale
        n = 0.65 * _noise2(look.seed, slope[:, 0], slope[:, 1], 11) + 0.35 * _noise2(
            look.seed, slope[:, 0] * 3.1, slope[:, 1] * 3.1, 12)
        cloud = np.clip((n - (1 - sky_cover)) * 4.0 + sky_cover ** 3, 0, 1)[:, None]
        cloud_col = np.asarray(pr.cloud_rgb) + (np.asarray(pr.overcast_rgb) - pr.cloud_rgb) * sky_cover
        col[up] = sky * (1 - cloud) + cloud_col[None, :] * cloud
    out[mask] = np.clip(col, 0, 255).astype(np.uint8)
