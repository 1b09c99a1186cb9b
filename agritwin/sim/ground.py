"""The ground, drawn without PyBullet: procedural soil tiles (texture, clods, crop residue, plant shadows)
warped into the camera image by the ground-plane homography.

Drawing the large textured ground is most of a TinyRenderer frame (PERF-NOTES); a perspective warp of a
top-down tile costs well under a millisecond. Tiles are generated on demand, deterministically from the
field seed and the tile's integer coordinates, and kept in a small LRU cache.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import cv2
import numpy as np

from agritwin.sim.appearance import Appearance
from agritwin.sim.field import FieldModel
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.tyre_tracks import plan_tracks, draw_tracks

TILE_PAD_PX = 1


@dataclass(frozen=True)
class GroundParams:
    tile_m: float = 2.0
    resolution_m_per_px: float = 0.004
    lattice_coarse_m: float = 0.5
    lattice_fine_m: float = 0.1
    lattice_crumb_m: float = 0.016
    lattice_moisture_m: float = 1.6
    moisture_darkening: float = 0.35  # fully moist soil reflects this much less
    clod_radius_m: tuple[float, float] = (0.004, 0.025)
    stone_radius_m: tuple[float, float] = (0.004, 0.015)
    residue_length_m: tuple[float, float] = (0.02, 0.30)
    residue_width_px: tuple[int, int] = (1, 4)
    residue_buried_fraction: float = 0.4  # share of straws partly under soil (drawn broken)
    shadow_margin_m: float = 0.6
    cache_tiles: int = 96
    # The classic look (a world without an appearance): main's soil before issue 16, kept bit for bit.
    classic_grain_std: float = 6.0
    classic_clod_radius_m: tuple[float, float] = (0.004, 0.02)
    classic_residue_length_m: tuple[float, float] = (0.04, 0.22)
    classic_residue_width_px: tuple[int, int] = (1, 3)
    sky_rgb: tuple[int, int, int] = (170, 190, 215)
    min_tyre_tracks: float = 0.05  # fainter wheel marks are not drawn
    object_tone_levels: int = 8  # clods, stones and straws share this many tones (one draw call per tone)


# The classic look's soil when the field file names none (SoilSpec's defaults before issue 16).
CLASSIC_SOIL_RGB = (120, 92, 68)
CLASSIC_SOIL_TEXTURE = 0.15
CLASSIC_CLOD_DENSITY_PER_M2 = 150.0
CLASSIC_RESIDUE_RGB = (186, 168, 130)


def _hash_uniform(seed: int, ix: np.ndarray, iy: np.ndarray, salt: int) -> np.ndarray:
    """Uniform [0,1) values from integer lattice coordinates: the same point gives the same value in every
    tile, so value noise is seamless across tile borders."""
    with np.errstate(over="ignore"):
        h = (ix.astype(np.uint64) * np.uint64(0x9E3779B97F4A7C15)) ^ (iy.astype(np.uint64) * np.uint64(0xC2B2AE3D27D4EB4F))
        h ^= np.uint64((seed * 0x165667B19E3779F9 + salt * 0x27D4EB2F165667C5) & 0xFFFFFFFFFFFFFFFF)
        h ^= h >> np.uint64(33)
        h *= np.uint64(0xFF51AFD7ED558CCD)
        h ^= h >> np.uint64(33)
        h *= np.uint64(0xC4CEB9FE1A85EC53)
        h ^= h >> np.uint64(33)
    return (h >> np.uint64(11)).astype(np.float64) / float(1 << 53)


def _value_noise(seed: int, x0: float, y0: float, n_px: int, res: float, lattice_m: float, salt: int) -> np.ndarray:
    """Bilinear value noise in [-1, 1] over an n_px square whose lower-left corner is (x0, y0)."""
    coords = (np.arange(n_px) + 0.5) * res
    gx = (x0 + coords) / lattice_m
    gy = (y0 + coords) / lattice_m
    ix0, iy0 = np.floor(gx).astype(np.int64), np.floor(gy).astype(np.int64)
    fx, fy = gx - ix0, gy - iy0
    fx, fy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
    lx = np.arange(ix0.min(), ix0.max() + 2)
    ly = np.arange(iy0.min(), iy0.max() + 2)
    lat = _hash_uniform(seed, lx[None, :], ly[:, None], salt) * 2 - 1  # rows: y, cols: x
    ax, ay = ix0 - lx[0], iy0 - ly[0]
    v00 = lat[np.ix_(ay, ax)]
    v10 = lat[np.ix_(ay, ax + 1)]
    v01 = lat[np.ix_(ay + 1, ax)]
    v11 = lat[np.ix_(ay + 1, ax + 1)]
    top = v00 + (v10 - v00) * fx[None, :]
    bot = v01 + (v11 - v01) * fx[None, :]
    return (top + (bot - top) * fy[:, None]).astype(np.float32)


def _value_noise_fast(seed: int, x0: float, y0: float, n_px: int, res: float, lattice_m: float,
                      salt: int) -> np.ndarray:
    """The same bilinear value noise as _value_noise, interpolated separably (along x on the few lattice rows,
    then along y by whole-row gathers) in float32 instead of four n×n fancy-index gathers in float64: several
    times cheaper. Equal to it up to float32 rounding, so only the realistic look uses it (the classic look's
    tiles stay main's bit for bit)."""
    coords = (np.arange(n_px) + 0.5) * res
    gx, gy = (x0 + coords) / lattice_m, (y0 + coords) / lattice_m
    ix0, iy0 = np.floor(gx).astype(np.int64), np.floor(gy).astype(np.int64)
    fx = (gx - ix0).astype(np.float32)
    fy = (gy - iy0).astype(np.float32)
    fx, fy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
    lx = np.arange(ix0[0], ix0[-1] + 2)
    ly = np.arange(iy0[0], iy0[-1] + 2)
    lat = (_hash_uniform(seed, lx[None, :], ly[:, None], salt) * 2 - 1).astype(np.float32)
    ax, ay = ix0 - lx[0], iy0 - ly[0]
    along_x = lat[:, ax] + (lat[:, ax + 1] - lat[:, ax]) * fx[None, :]  # lattice rows × n_px
    top, bot = along_x[ay], along_x[ay + 1]
    bot -= top
    bot *= fy[:, None]
    bot += top
    return bot


def _quantise(x: np.ndarray, lo: float, hi: float, levels: int) -> np.ndarray:
    """x snapped to `levels` evenly spaced values over [lo, hi], so that objects share a few colours and can be
    drawn in one OpenCV call per colour."""
    step = (hi - lo) / max(levels - 1, 1)
    return lo + np.clip(np.round((x - lo) / step), 0, levels - 1) * step


def _dabs(img: np.ndarray, p1_px: np.ndarray, p2_px: np.ndarray, thickness_px: np.ndarray,
          colour: np.ndarray) -> None:
    """Antialiased strokes from p1 to p2 (N×2 tile pixels; p1 = p2 draws a round dot of that diameter), grouped
    by colour and thickness: one cv2.polylines call per group instead of one call per object."""
    if len(p1_px) == 0:
        return
    segs = np.stack([p1_px, p2_px], axis=1).astype(np.int32)
    keys = np.concatenate([colour, thickness_px[:, None]], axis=1)
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    order = np.argsort(inv, kind="stable")
    bounds = np.searchsorted(inv[order], np.arange(len(uniq) + 1))
    for k, key in enumerate(uniq):
        idx = order[bounds[k]:bounds[k + 1]]
        cv2.polylines(img, segs[idx], False, tuple(float(v) for v in key[:3]), max(1, int(key[3])), cv2.LINE_AA)


class GroundRenderer:
    """Draws the ground of one field under one lighting into camera images."""

    def __init__(self, field: FieldModel, lighting: LightingSpec, appearance: Appearance | None = None, *,
                 params: GroundParams = GroundParams()) -> None:
        self.field = field
        self.lighting = lighting
        self.appearance = appearance
        self.params = params
        soil, look = field.spec.soil, appearance
        # The field file's soil knobs win over the appearance's drawn ones (or the classic look's fixed ones).
        if look is None:
            soil_rgb, residue_rgb = np.asarray(CLASSIC_SOIL_RGB, np.float32), np.asarray(CLASSIC_RESIDUE_RGB, np.float32)
            texture, clods = CLASSIC_SOIL_TEXTURE, CLASSIC_CLOD_DENSITY_PER_M2
        else:
            soil_rgb, residue_rgb = look.soil_rgb, look.residue_rgb
            texture, clods = look.soil_texture, look.clod_density_per_m2
        self.soil_rgb = np.asarray(soil.colour_rgb, dtype=np.float32) if soil.colour_rgb else soil_rgb
        self.residue_rgb = (np.asarray(soil.residue_colour_rgb, dtype=np.float32) if soil.residue_colour_rgb
                            else residue_rgb)
        self.texture = texture if soil.texture is None else soil.texture
        self.clod_density_per_m2 = clods if soil.clod_density_per_m2 is None else soil.clod_density_per_m2
        # One pixel of overlap on each side: without it BORDER_TRANSPARENT leaves a seam between tiles.
        self._n_px = int(round(params.tile_m / params.resolution_m_per_px)) + 2 * TILE_PAD_PX
        self._cache: OrderedDict[tuple[int, int], np.ndarray] = OrderedDict()
        self._tracks = None
        if look is not None and look.tyre_tracks > params.min_tyre_tracks:
            self._tracks = plan_tracks(field.rows, field.spec.rows.spacing_m, look.tyre_tracks, look.seed)

    # --- tiles -----------------------------------------------------------------------------------------
    def tile(self, tx: int, ty: int) -> np.ndarray:
        """RGB uint8 tile; texture row i is y = ty·tile + (i-pad+½)·res, column j likewise in x."""
        key = (tx, ty)
        cached = self._cache.get(key)
        if cached is not None:
            self._cache.move_to_end(key)
            return cached
        img = self._make_tile(tx, ty)
        self._cache[key] = img
        if len(self._cache) > self.params.cache_tiles:
            self._cache.popitem(last=False)
        return img

    def _objects_rng(self, tx: int, ty: int) -> np.random.Generator:
        return np.random.default_rng([self.field.seed & 0xFFFFFFFF, 0x50117, tx & 0xFFFFFFFF, ty & 0xFFFFFFFF])

    def _make_tile(self, tx: int, ty: int) -> np.ndarray:
        if self.appearance is None:
            return self._make_tile_classic(tx, ty)
        p, look, n = self.params, self.appearance, self._n_px
        res, tile_m = p.resolution_m_per_px, p.tile_m
        x0, y0 = tx * tile_m - TILE_PAD_PX * res, ty * tile_m - TILE_PAD_PX * res
        seed = self.field.seed
        shade = 1.0 + self.texture * (
            0.55 * _value_noise_fast(seed, x0, y0, n, res, p.lattice_coarse_m, 1)
            + 0.30 * _value_noise_fast(seed, x0, y0, n, res, p.lattice_fine_m, 2)
            + 0.15 * _value_noise_fast(seed, x0, y0, n, res, p.lattice_crumb_m, 3)
        )
        if look.soil_moisture > 0:
            # Moist patches: darker; wetness above a threshold of low-frequency noise, soft edges.
            wet = np.clip(_value_noise_fast(seed, x0, y0, n, res, p.lattice_moisture_m, 4) * 2.0, 0.0, 1.0)
            shade *= 1.0 - p.moisture_darkening * look.soil_moisture * wet
        img = shade[:, :, None] * self.soil_rgb[None, None, :]
        rng = self._objects_rng(tx, ty)
        grain = rng.normal(0.0, look.soil_grain_std, (n, n, 1)).astype(np.float32)
        img += grain
        # Clods, stones and residue straws of this tile and its neighbours, so objects cross tile borders seamlessly.
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                self._draw_objects(img, tx + dx, ty + dy, x0, y0)
        if self._tracks is not None:
            draw_tracks(img, self._tracks, x0, y0, res, self.soil_rgb)
        light = self._light_map(x0, y0)
        img *= light[:, :, None]
        return np.clip(img, 0, 255).astype(np.uint8)

    def _draw_objects(self, img: np.ndarray, ox: int, oy: int, x0: float, y0: float) -> None:
        p, look = self.params, self.appearance
        rng = self._objects_rng(ox, oy)
        rng.normal(size=0)  # keep the stream layout independent of the grain draw size
        tile_area = p.tile_m**2
        scale = 1.0 / p.resolution_m_per_px
        base = self.soil_rgb
        origin = np.array([x0, y0])
        # Clods: a lit face towards the sun over a shaded one, so they read as lumps, not discs.
        sun = self.lighting.sun_vector()[:2]
        n_clods = rng.poisson(self.clod_density_per_m2 * tile_area)
        cx = ox * p.tile_m + rng.uniform(0, p.tile_m, n_clods)
        cy = oy * p.tile_m + rng.uniform(0, p.tile_m, n_clods)
        cr = rng.uniform(*p.clod_radius_m, n_clods)
        tone = rng.uniform(0.75, 1.15, n_clods)
        near = self._near_tile(cx, cy, x0, y0, p.clod_radius_m[1])
        c = (np.stack([cx[near], cy[near]], axis=1) - origin) * scale
        rad = np.maximum(1, (cr[near] * scale).astype(int))
        off = sun[None, :] * rad[:, None] * 0.35
        t = _quantise(tone[near], 0.75, 1.15, p.object_tone_levels)
        _dabs(img, c - off, c - off, 2 * rad, t[:, None] * 0.7 * base[None, :])
        _dabs(img, c + off * 0.5, c + off * 0.5, 2 * np.maximum(1, (rad * 0.75).astype(int)),
              t[:, None] * 1.15 * base[None, :])
        n_stones = rng.poisson(look.stone_density_per_m2 * tile_area)
        sx = ox * p.tile_m + rng.uniform(0, p.tile_m, n_stones)
        sy = oy * p.tile_m + rng.uniform(0, p.tile_m, n_stones)
        sr = rng.uniform(*p.stone_radius_m, n_stones)
        s_ang = np.radians(rng.uniform(0, 180, n_stones))
        s_grey = rng.uniform(130, 230, n_stones)  # flint and limestone: pale and neutral, as in crdld's fields
        near = self._near_tile(sx, sy, x0, y0, p.stone_radius_m[1])
        # A stone is a capsule 1 x 0.65 of its length: a thick short stroke, so all stones of a tone and
        # thickness go in one OpenCV call.
        c = (np.stack([sx[near], sy[near]], axis=1) - origin) * scale
        r = np.maximum(1.0, sr[near] * scale)
        thick = np.maximum(1, np.round(1.3 * r).astype(int))
        half = (r - 0.5 * thick)[:, None] * np.stack([np.cos(s_ang[near]), np.sin(s_ang[near])], axis=1)
        g = _quantise(s_grey[near], 130, 230, p.object_tone_levels)
        _dabs(img, c - half, c + half, thick, g[:, None] * np.array([1.0, 0.98, 1.0])[None, :])
        self._draw_residue(img, rng, ox, oy, x0, y0)

    def _draw_residue(self, img: np.ndarray, rng: np.random.Generator, ox: int, oy: int, x0: float, y0: float) -> None:
        """Straw of varied length (log-normal), width, colour and orientation; some partly buried (broken)."""
        p = self.params
        scale = 1.0 / p.resolution_m_per_px
        lo, hi = p.residue_length_m
        mean_len = math.sqrt(lo * hi)
        mean_w = float(np.mean(p.residue_width_px)) * p.resolution_m_per_px
        n = rng.poisson(self.field.spec.soil.residue_fraction * p.tile_m**2 / (mean_len * mean_w))
        sx = ox * p.tile_m + rng.uniform(0, p.tile_m, n)
        sy = oy * p.tile_m + rng.uniform(0, p.tile_m, n)
        length = np.clip(np.exp(rng.normal(math.log(mean_len), 0.6, n)), lo, hi)
        # Straw lies loosely along the last pass of the harvester, with a wide spread.
        ang = rng.normal(rng.uniform(0, math.pi), 0.8, n)
        width = rng.integers(p.residue_width_px[0], p.residue_width_px[1] + 1, n)
        tone = rng.uniform(0.65, 1.2, n)
        grey = rng.uniform(0.0, 1.0, n)  # weathered straw goes grey
        buried = rng.random(n) < p.residue_buried_fraction
        near = self._near_tile(sx, sy, x0, y0, hi)
        if not near.any():
            return
        t = _quantise(tone[near], 0.65, 1.2, p.object_tone_levels)[:, None]
        g = _quantise(grey[near], 0.0, 1.0, p.object_tone_levels // 2)[:, None]
        bur = buried[near]
        col = self.residue_rgb[None, :] * t
        col = col + g * 0.5 * (col.mean(axis=1, keepdims=True) - col)
        col = col + (bur[:, None] * 0.35) * (float(self.soil_rgb.mean()) - col)
        d = 0.5 * length[near][:, None] * np.stack([np.cos(ang[near]), np.sin(ang[near])], axis=1)
        mid = np.stack([sx[near], sy[near]], axis=1)
        p1, p2 = (mid - d - (x0, y0)) * scale, (mid + d - (x0, y0)) * scale
        w = width[near]
        # A buried straw shows in two pieces (0-40 % and 65-100 % of its length).
        q1, q2 = p1 + (p2 - p1) * 0.4, p1 + (p2 - p1) * 0.65
        whole = ~bur
        _dabs(img, np.concatenate([p1[whole], p1[bur], q2[bur]]), np.concatenate([p2[whole], q1[bur], p2[bur]]),
              np.concatenate([w[whole], w[bur], w[bur]]), np.concatenate([col[whole], col[bur], col[bur]]))

    def _make_tile_classic(self, tx: int, ty: int) -> np.ndarray:
        """The soil as main drew it before issue 16 (the closed-loop baselines were measured on it)."""
        p, n = self.params, self._n_px
        res, tile_m = p.resolution_m_per_px, p.tile_m
        x0, y0 = tx * tile_m - TILE_PAD_PX * res, ty * tile_m - TILE_PAD_PX * res
        seed = self.field.seed
        shade = 1.0 + self.texture * (
            0.7 * _value_noise(seed, x0, y0, n, res, p.lattice_coarse_m, 1)
            + 0.3 * _value_noise(seed, x0, y0, n, res, p.lattice_fine_m, 2)
        )
        img = shade[:, :, None] * self.soil_rgb[None, None, :]
        img += self._objects_rng(tx, ty).normal(0.0, p.classic_grain_std, (n, n, 1)).astype(np.float32)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                self._draw_objects_classic(img, tx + dx, ty + dy, x0, y0)
        img *= self._light_map(x0, y0)[:, :, None]
        return np.clip(img, 0, 255).astype(np.uint8)

    def _draw_objects_classic(self, img: np.ndarray, ox: int, oy: int, x0: float, y0: float) -> None:
        p = self.params
        rng = self._objects_rng(ox, oy)
        rng.normal(size=0)  # keep the stream layout independent of the grain draw size
        tile_area = p.tile_m**2
        scale = 1.0 / p.resolution_m_per_px
        n_clods = rng.poisson(self.clod_density_per_m2 * tile_area)
        cx = ox * p.tile_m + rng.uniform(0, p.tile_m, n_clods)
        cy = oy * p.tile_m + rng.uniform(0, p.tile_m, n_clods)
        cr = rng.uniform(*p.classic_clod_radius_m, n_clods)
        tone = rng.uniform(0.65, 1.25, n_clods)
        base = self.soil_rgb
        near = self._near_tile(cx, cy, x0, y0, p.classic_clod_radius_m[1])
        for x, y, r, t in zip(cx[near], cy[near], cr[near], tone[near]):
            c = (int((x - x0) * scale), int((y - y0) * scale))
            cv2.circle(img, c, max(1, int(r * scale)), tuple(float(v) for v in base * t), -1, cv2.LINE_AA)
        mean_len = float(np.mean(p.classic_residue_length_m))
        mean_w = float(np.mean(p.classic_residue_width_px)) * p.resolution_m_per_px
        n_straws = rng.poisson(self.field.spec.soil.residue_fraction * tile_area / (mean_len * mean_w))
        sx = ox * p.tile_m + rng.uniform(0, p.tile_m, n_straws)
        sy = oy * p.tile_m + rng.uniform(0, p.tile_m, n_straws)
        length = rng.uniform(*p.classic_residue_length_m, n_straws)
        ang = rng.uniform(0, math.pi, n_straws)
        width = rng.integers(p.classic_residue_width_px[0], p.classic_residue_width_px[1] + 1, n_straws)
        tone = rng.uniform(0.8, 1.1, n_straws)
        straw = self.residue_rgb
        near = self._near_tile(sx, sy, x0, y0, p.classic_residue_length_m[1])
        for x, y, ln, a, w, t in zip(sx[near], sy[near], length[near], ang[near], width[near], tone[near]):
            dx, dy = 0.5 * ln * math.cos(a), 0.5 * ln * math.sin(a)
            p1 = (int((x - dx - x0) * scale), int((y - dy - y0) * scale))
            p2 = (int((x + dx - x0) * scale), int((y + dy - y0) * scale))
            cv2.line(img, p1, p2, tuple(float(v) for v in straw * t), int(w), cv2.LINE_AA)

    def _near_tile(self, x: np.ndarray, y: np.ndarray, x0: float, y0: float, reach_m: float) -> np.ndarray:
        t = self.params.tile_m
        return (x > x0 - reach_m) & (x < x0 + t + reach_m) & (y > y0 - reach_m) & (y < y0 + t + reach_m)

    def _light_map(self, x0: float, y0: float) -> np.ndarray:
        """Per-pixel brightness of the tile: ambient plus direct sun, minus where plants cast shadows."""
        lt, p, n = self.lighting, self.params, self._n_px
        direct = lt.direct_fraction()
        light = np.full((n, n), lt.ambient + direct, dtype=np.float32)
        # The realistic look casts the actual plant shapes' shadows per frame (agritwin.sim.sun_shadows).
        if not lt.shadows or direct <= 0 or self.appearance is not None:
            return light
        field = self.field
        m = p.shadow_margin_m
        idx = field.index.query_box(np.array([x0 - m, y0 - m]), np.array([x0 + p.tile_m + m, y0 + p.tile_m + m]))
        if len(idx) == 0:
            return light
        sun = lt.sun_vector()
        horiz = math.hypot(sun[0], sun[1])
        away = -sun[:2] / horiz if horiz > 1e-6 else np.zeros(2)
        per_height = horiz / sun[2]  # shadow length per metre of plant height
        mask = np.zeros((n, n), dtype=np.uint8)
        scale = 1.0 / p.resolution_m_per_px
        pl = field.plants
        for i in idx:
            c = pl.xy[i]
            r = pl.radius_m[i] * 0.5
            tip = c + away * pl.height_m[i] * per_height
            a = ((c + away * r * 0.3) - (x0, y0)) * scale
            b = (tip - (x0, y0)) * scale
            rad = max(1, int(r * scale))
            cv2.line(mask, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), 255, 2 * rad, cv2.LINE_AA)
        # Penumbra: the sun is not a point, and sparse leaves let light through.
        mask = cv2.GaussianBlur(mask, (0, 0), 2.0)
        return light - (mask.astype(np.float32) / 255.0) * (0.6 * direct)

    # --- drawing into an image ------------------------------------------------------------------------
    def draw(self, out: np.ndarray, h_world_to_img: np.ndarray, footprint_xy: np.ndarray) -> None:
        """Warp every tile under the camera footprint (N×2 world points) into `out` (H×W×3 uint8)."""
        p = self.params
        lo = np.floor(footprint_xy.min(axis=0) / p.tile_m).astype(int)
        hi = np.floor(footprint_xy.max(axis=0) / p.tile_m).astype(int)
        res = p.resolution_m_per_px
        h, w = out.shape[:2]
        for tx in range(lo[0], hi[0] + 1):
            for ty in range(lo[1], hi[1] + 1):
                # texture pixel (j, i) -> world (x, y): centre of the pixel
                off = (0.5 - TILE_PAD_PX) * res
                a = np.array([[res, 0, tx * p.tile_m + off], [0, res, ty * p.tile_m + off], [0, 0, 1]])
                m = h_world_to_img @ a
                cv2.warpPerspective(self.tile(tx, ty), m, (w, h), dst=out, flags=cv2.INTER_LINEAR,
                                    borderMode=cv2.BORDER_TRANSPARENT)
