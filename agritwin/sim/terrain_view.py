"""The camera's view of terrain: the ground under the camera's footprint as its least-squares plane.

The ground renderer warps top-down soil tiles by a plane homography; on terrain the plane is the one fitted
to the heightmap over what the camera sees (beds, tracks and roughness below the footprint's scale are not
drawn as relief; plants and robots stand on the true surface). Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agritwin.sim.terrain import Terrain

Plane = tuple[float, float, float]  # z = a + b·x + c·y


@dataclass(frozen=True)
class ViewPlaneParams:
    samples_per_axis: int = 7
    # A footprint is cast twice: first on the plane under the eye, then on the plane fitted to that footprint.
    iterations: int = 2


def plane_height(plane: Plane, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    a, b, c = plane
    return a + b * x + c * y


def ray_distance(eye: np.ndarray, rays: np.ndarray, plane: Plane) -> np.ndarray:
    """Distance along each ray (…×3, world) from eye to the plane; inf where the ray does not go down to it."""
    a, b, c = plane
    down = rays[..., 2] - b * rays[..., 0] - c * rays[..., 1]
    gap = a + b * eye[0] + c * eye[1] - eye[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(down < -1e-9, gap / down, np.inf)


def plane_homography(k: np.ndarray, eye: np.ndarray, r_world_cam: np.ndarray, plane: Plane) -> np.ndarray:
    """Image ~ H·(x, y, 1) for world points (x, y, a + b·x + c·y) on the plane."""
    a, b, c = plane
    lift = np.array([[1.0, 0.0, -eye[0]], [0.0, 1.0, -eye[1]], [b, c, a - eye[2]]])
    h = k @ r_world_cam.T @ lift
    return h / h[2, 2]


def view_plane(terrain: Terrain, eye: np.ndarray, border_rays_world: np.ndarray, *, max_range_m: float,
               params: ViewPlaneParams = ViewPlaneParams()) -> Plane:
    """The plane fitted to the terrain over the ground the border rays reach (cut at max range)."""
    z0 = float(terrain.height_at(eye[:2]))
    plane: Plane = (z0, 0.0, 0.0)
    n = params.samples_per_axis
    for _ in range(params.iterations):
        s = ray_distance(eye, border_rays_world, plane)
        horiz = np.linalg.norm(border_rays_world[:, :2], axis=1)
        reach = np.minimum(np.where(np.isfinite(s), s * horiz, max_range_m), max_range_m)
        dirs = border_rays_world[:, :2] / np.maximum(horiz, 1e-9)[:, None]
        fp = np.vstack([eye[:2] + dirs * reach[:, None], eye[None, :2]])
        lo, hi = fp.min(axis=0), fp.max(axis=0)
        gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))
        plane = terrain.local_plane(np.column_stack([gx.ravel(), gy.ravel()]))
    return plane
