"""The ground's relief in the camera image: where each pixel's ray really meets the heightmap, and how the sun lights
the surface there.

The ground renderer draws the soil on the plane fitted under the camera's footprint (agritwin.sim.terrain_view).
Relief is drawn on top of that by resampling: every pixel's ray is marched to the terrain (bilinear heightmap, as the
physics' triangles to within a cell), the hit point's (x, y) is where the plane drawing already shows that patch of
soil, so the pixel takes its colour from there. A ridge then hides what lies behind it (no pixel's ray reaches those
points), the far side of a furrow shows more of its face, and the plane's pixels stay where they were when the relief
is flat. The hit surface's normal against the sun's direction gives a Lambert brightness relative to the plane's,
so slopes facing the sun brighten and slopes facing away darken. Plants behind a ridge are hidden by comparing the
hit depth with the rendered objects' depth. Pure numpy and OpenCV; the camera calls it.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numba import njit

from agritwin.sim.terrain import Terrain
from agritwin.sim.terrain_view import Plane, ray_distance



@dataclass(frozen=True)
class ReliefParams:
    # The march runs on every step_px-th pixel; the result is interpolated bilinearly between (6 px is 2 cm of
    # ground at the image centre, half the heightmap's 4 cm cell: a coarse grid loses only the sharpness of
    # occlusion edges).
    step_px: int = 6
    march_steps: int = 16
    refine_steps: int = 3
    # Normals by central differences over two grid cells of the heightmap (the physics' own triangle scale).
    normal_baseline_cells: float = 2.0
    # Below this deviation from the plane over the footprint the plane is the surface (no pass at all).
    min_relief_m: float = 0.002
    # An object pixel is hidden only when the terrain is this much nearer than the object (a plant's own base
    # stands on the surface: without a margin the interpolated hit depth would eat its stem).
    occlusion_margin_m: float = 0.03


@dataclass(frozen=True)
class ReliefView:
    """Per pixel (H×W): map_px[..., 0/1] the (u, v) in the plane-drawn ground image showing the surface point the
    pixel's ray meets; shade the Lambert brightness there relative to the plane's; depth_m the camera-z distance
    of that point (inf where the ray meets no ground within range)."""

    map_px: np.ndarray
    shade: np.ndarray
    depth_m: np.ndarray


def _lambert(normals: np.ndarray, sun: np.ndarray, ambient: float) -> np.ndarray:
    return ambient + (1.0 - ambient) * np.maximum(normals @ sun, 0.0)


def _unit_normals(grad: np.ndarray) -> np.ndarray:
    n = np.column_stack([-grad[:, 0], -grad[:, 1], np.ones(len(grad))])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _max_deviation(terrain: Terrain, plane: Plane, points_xy: np.ndarray, *, stride: int = 2) -> float:
    """The largest |terrain − plane| over the grid points in the bounding box of `points_xy`: on every `stride`-th
    point, plus the most the surface can rise between them (the largest step between neighbours, times stride)."""
    x0, x1, y0, y1 = terrain.extent_m
    res = terrain.resolution_m
    lo = np.clip(points_xy.min(axis=0), (x0, y0), (x1, y1))
    hi = np.clip(points_xy.max(axis=0), (x0, y0), (x1, y1))
    i0, i1 = int((lo[0] - x0) // res), int((hi[0] - x0) // res) + 2
    j0, j1 = int((lo[1] - y0) // res), int((hi[1] - y0) // res) + 2
    block = terrain.heights_m[j0:j1, i0:i1]
    if block.size == 0:
        return 0.0
    sub = block[::stride, ::stride]
    gx = x0 + res * np.arange(i0, i0 + block.shape[1], stride)
    gy = y0 + res * np.arange(j0, j0 + block.shape[0], stride)
    a, b, c = plane
    step = terrain.max_step_m * stride
    return float(np.abs(sub - (a + b * gx[None, :] + c * gy[:, None])).max()) + step


@njit(cache=True, nogil=True)
def _march_kernel(heights, x0, y0, res, eye, rays, s0, s1, steps, refine):  # pragma: no cover - compiled
    """Per ray: the first sign change of height-above-surface over `steps` equal steps from s0 to s1, then
    regula falsi `refine` times; inf where none. Bilinear heights clamped to the grid (as Terrain.height_at)."""
    ny, nx = heights.shape
    out = np.full(rays.shape[0], np.inf)
    for n in range(rays.shape[0]):
        a = s0[n]
        fa = _above(heights, x0, y0, res, nx, ny, eye, rays, n, a)
        if fa <= 0.0:
            out[n] = a
            continue
        for k in range(1, steps + 1):
            b = s0[n] + (s1[n] - s0[n]) * k / steps
            fb = _above(heights, x0, y0, res, nx, ny, eye, rays, n, b)
            if fb <= 0.0:
                for _ in range(refine):
                    m = a + (b - a) * fa / max(fa - fb, 1e-12)
                    fm = _above(heights, x0, y0, res, nx, ny, eye, rays, n, m)
                    if fm > 0.0:
                        a, fa = m, fm
                    else:
                        b, fb = m, fm
                out[n] = a + (b - a) * fa / max(fa - fb, 1e-12)
                break
            a, fa = b, fb
    return out


@njit(cache=True, nogil=True, inline="always")
def _above(heights, x0, y0, res, nx, ny, eye, rays, n, s):  # pragma: no cover - compiled
    px = eye[0] + s * rays[n, 0]
    py = eye[1] + s * rays[n, 1]
    gx = min(max((px - x0) / res, 0.0), nx - 1.000001)
    gy = min(max((py - y0) / res, 0.0), ny - 1.000001)
    i = int(gx)
    j = int(gy)
    fx = gx - i
    fy = gy - j
    h = ((1 - fx) * (1 - fy) * heights[j, i] + fx * (1 - fy) * heights[j, i + 1]
         + (1 - fx) * fy * heights[j + 1, i] + fx * fy * heights[j + 1, i + 1])
    return eye[2] + s * rays[n, 2] - h


def march(terrain: Terrain, eye: np.ndarray, rays: np.ndarray, plane: Plane, *, max_range_m: float,
          params: ReliefParams = ReliefParams()) -> np.ndarray:
    """Distance along each ray (N×3, world; camera-z 1 per unit) to its first meeting with the terrain; inf where
    it meets none within range. The search runs between where the ray crosses the plane raised and lowered by the
    footprint's largest deviation from it, so it cannot start below the surface or stop short of it."""
    s_plane = ray_distance(eye, rays, plane)
    horiz = np.maximum(np.linalg.norm(rays[:, :2], axis=1), 1e-9)
    s_far = max_range_m / horiz
    seen = np.isfinite(s_plane) & (s_plane < s_far)
    out = np.full(len(rays), np.inf)
    if not seen.any():
        return out
    pts = eye[:2] + s_plane[seen, None] * rays[seen, :2]
    dev = _max_deviation(terrain, plane, np.vstack([pts, eye[None, :2]])) + 1e-3
    a, b, c = plane
    s0 = np.maximum(ray_distance(eye, rays, (a + dev, b, c)), 0.0)
    s1 = np.minimum(ray_distance(eye, rays, (a - dev, b, c)), s_far)
    live = np.isfinite(s0) & (s0 < s1)
    res = _march_kernel(terrain.heights_m, terrain.x0_m, terrain.y0_m, terrain.resolution_m,
                        np.ascontiguousarray(eye, dtype=np.float64), np.ascontiguousarray(rays[live], dtype=np.float64),
                        s0[live], s1[live], params.march_steps, params.refine_steps)
    out[live] = res
    return out


def relief_view(terrain: Terrain, eye: np.ndarray, pixel_rays_cam: np.ndarray, r_world_cam: np.ndarray, plane: Plane,
                h_world_to_img: np.ndarray, *, sun_vector: np.ndarray, ambient: float, max_range_m: float,
                params: ReliefParams = ReliefParams()) -> ReliefView | None:
    """The relief for one frame (pixel_rays_cam: H×W×3 camera-frame rays with z = 1; r_world_cam: the camera's
    rotation to the world); None when the ground under the footprint is its plane to within min_relief_m (nothing
    to draw)."""
    h, w = pixel_rays_cam.shape[:2]
    st = params.step_px
    us = np.unique(np.append(np.arange(0, w, st), w - 1))
    vs = np.unique(np.append(np.arange(0, h, st), h - 1))
    coarse = pixel_rays_cam[np.ix_(vs, us)].reshape(-1, 3) @ r_world_cam.T
    s_plane = ray_distance(eye, coarse, plane)
    seen = np.isfinite(s_plane)
    if not seen.any():
        return None
    fp = eye[:2] + np.where(seen, s_plane, 0.0)[:, None] * coarse[:, :2]
    if _max_deviation(terrain, plane, fp[seen]) < params.min_relief_m:
        return None
    s = march(terrain, eye, coarse, plane, max_range_m=max_range_m, params=params)
    hit = np.isfinite(s)
    xy = eye[:2] + np.where(hit, s, 0.0)[:, None] * coarse[:, :2]
    src = np.column_stack([xy, np.ones(len(xy))]) @ h_world_to_img.T
    src = src[:, :2] / src[:, 2:3]
    gu, gv = np.meshgrid(us.astype(float), vs.astype(float))
    ident = np.column_stack([gu.ravel(), gv.ravel()])
    src = np.where(hit[:, None], src, ident)
    baseline = params.normal_baseline_cells * terrain.resolution_m
    a, b, c = plane
    flat = _lambert(_unit_normals(np.array([[b, c]])), sun_vector, ambient)[0]
    shade = np.ones(len(xy))
    if hit.any():
        shade[hit] = _lambert(_unit_normals(terrain.gradient_at(xy[hit], baseline_m=baseline)), sun_vector,
                              ambient) / max(flat, 1e-6)
    ny, nx = len(vs), len(us)
    # Coarse → full: each full pixel's position on the coarse grid (exact at the coarse samples).
    cu = np.interp(np.arange(w), us, np.arange(nx)).astype(np.float32)
    cv = np.interp(np.arange(h), vs, np.arange(ny)).astype(np.float32)
    mu, mv = np.meshgrid(cu, cv)

    def up(a_: np.ndarray, interp: int = cv2.INTER_LINEAR) -> np.ndarray:
        return cv2.remap(a_.reshape(ny, nx).astype(np.float32), mu, mv, interp, borderMode=cv2.BORDER_REPLICATE)

    # Depth: interpolated between samples (across a ridge's edge that gives an in-between depth, which the
    # occlusion test's margin absorbs); no ground where the nearest sample has none.
    far = float(np.max(s[hit])) if hit.any() else 0.0
    depth_full = up(np.where(hit, s, far))
    depth_full[up(hit.astype(np.float32), cv2.INTER_NEAREST) < 0.5] = np.inf
    return ReliefView(map_px=np.dstack([up(src[:, 0]), up(src[:, 1])]), shade=up(shade), depth_m=depth_full)


def apply_relief(ground: np.ndarray, view: ReliefView) -> np.ndarray:
    """The plane-drawn ground image (H×W×3 uint8) resampled onto the relief and shaded."""
    moved = cv2.remap(ground, view.map_px[..., 0], view.map_px[..., 1], cv2.INTER_LINEAR,
                      borderMode=cv2.BORDER_REPLICATE)
    lit = moved.astype(np.float32) * view.shade[..., None]
    return np.clip(lit + 0.5, 0, 255).astype(np.uint8)


def hidden_objects(objects_mask: np.ndarray, object_depth_m: np.ndarray, view: ReliefView, *,
                   params: ReliefParams = ReliefParams()) -> np.ndarray:
    """The object pixels the terrain stands in front of (a plant behind a ridge)."""
    return objects_mask & (view.depth_m + params.occlusion_margin_m < object_depth_m)
