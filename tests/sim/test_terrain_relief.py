"""The relief pass (agritwin.sim.terrain_relief) against geometry: a ridge across the view hides the ground behind
it and shades its faces by Lambert's law. Numpy only: a hand-made heightmap and camera."""

import math

import numpy as np

from agritwin.sim.terrain import Terrain
from agritwin.sim.terrain_relief import ReliefParams, ReliefView, apply_relief, hidden_objects, relief_view
from agritwin.sim.terrain_view import plane_homography

RIDGE_X_M, RIDGE_H_M, RIDGE_SIGMA_M = 2.0, 0.2, 0.15
EYE = np.array([0.0, 0.0, 0.6])
PITCH_DOWN_RAD = math.radians(20.0)
W, H, F = 120, 90, 100.0
PLANE = (0.0, 0.0, 0.0)
AMBIENT = 0.45


def ridge_height(x):
    return RIDGE_H_M * np.exp(-0.5 * ((np.asarray(x) - RIDGE_X_M) / RIDGE_SIGMA_M) ** 2)


def ridge_slope(x):
    return -ridge_height(x) * (np.asarray(x) - RIDGE_X_M) / RIDGE_SIGMA_M ** 2


def ridge_terrain(res=0.02):
    xs = np.arange(-1.0, 6.0 + res / 2, res)
    ys = np.arange(-3.0, 3.0 + res / 2, res)
    heights = np.repeat(ridge_height(xs)[None, :], len(ys), axis=0)
    return Terrain(x0_m=-1.0, y0_m=-3.0, resolution_m=res, heights_m=heights)


def camera():
    """Looking along +x, pitched down: camera x right (world −y), y down, z forward."""
    c, s = math.cos(PITCH_DOWN_RAD), math.sin(PITCH_DOWN_RAD)
    forward, right = np.array([c, 0.0, -s]), np.array([0.0, -1.0, 0.0])
    r_wc = np.column_stack([right, np.cross(forward, right), forward])
    k = np.array([[F, 0, (W - 1) / 2], [0, F, (H - 1) / 2], [0, 0, 1.0]])
    vv, uu = np.mgrid[0:H, 0:W]
    rays_cam = np.stack([(uu - k[0, 2]) / F, (vv - k[1, 2]) / F, np.ones((H, W))], -1)
    return k, r_wc, rays_cam


def view(sun, params=ReliefParams(step_px=1)) -> tuple[ReliefView, np.ndarray]:
    k, r_wc, rays_cam = camera()
    v = relief_view(ridge_terrain(), EYE, rays_cam, r_wc, PLANE, plane_homography(k, EYE, r_wc, PLANE), sun_vector=sun,
                    ambient=AMBIENT, max_range_m=8.0, params=params)
    assert v is not None
    return v, rays_cam @ r_wc.T


def visible_by_geometry(x):
    """Whether the ground point (x, 0, h(x)) is in sight from the eye (the segment stays above the ridge)."""
    t = np.linspace(0.0, 1.0, 400)[:-2]
    px = EYE[0] + t * (x - EYE[0])
    pz = EYE[2] + t * (ridge_height(x) - EYE[2])
    return bool(np.all(pz > ridge_height(px) - 1e-4))


SUN_WEST_LOW = np.array([-math.cos(math.radians(25)), 0.0, math.sin(math.radians(25))])


def test_ridge_hides_the_ground_behind_it():
    v, rays = view(SUN_WEST_LOW)
    col = W // 2
    s = v.depth_m[:, col]
    hit_x = EYE[0] + s[np.isfinite(s)] * rays[np.isfinite(s), col, 0]
    hit_z = EYE[2] + s[np.isfinite(s)] * rays[np.isfinite(s), col, 2]
    # Every hit lies on the surface and is a point geometry says the eye can see.
    assert np.abs(hit_z - ridge_height(hit_x)).max() < 0.005
    assert all(visible_by_geometry(x) for x in hit_x)
    # The band behind the crest that the ridge hides gets no pixel, though the plane drawing had pixels there.
    hidden = [x for x in np.arange(2.1, 4.0, 0.02) if not visible_by_geometry(x)]
    assert hidden and max(hidden) - min(hidden) > 0.5
    lo, hi = min(hidden) + 0.02, max(hidden) - 0.02
    assert not np.any((hit_x > lo) & (hit_x < hi))
    plane_x = EYE[0] + (-EYE[2] / rays[:, col, 2]) * rays[:, col, 0]
    assert np.any((plane_x > lo) & (plane_x < hi))
    assert hit_x.max() > hi + 0.1  # the ground beyond comes back into view
    # Those pixels take their colour from where the plane drawing shows their surface point.
    k, r_wc, _ = camera()
    rows = np.nonzero(np.isfinite(s))[0]
    proj = plane_homography(k, EYE, r_wc, PLANE) @ np.stack([hit_x, np.zeros_like(hit_x), np.ones_like(hit_x)])
    assert np.abs(v.map_px[rows, col, 1] - proj[1] / proj[2]).max() < 0.05


def test_a_plant_behind_the_ridge_is_hidden_one_in_front_is_not():
    v, rays = view(SUN_WEST_LOW)
    col = W // 2
    s = v.depth_m[:, col]
    plane_x = EYE[0] + (-EYE[2] / rays[:, col, 2]) * rays[:, col, 0]
    behind = int(np.argmin(np.abs(plane_x - 2.6)))     # the plane ray there ends on the hidden far side
    front = int(np.argmin(np.abs(plane_x - 1.0)))
    mask = np.zeros((H, W), dtype=bool)
    mask[[behind, front], col] = True
    depth = np.full((H, W), np.inf, dtype=np.float32)
    depth[behind, col] = (2.6 - EYE[0]) / rays[behind, col, 0]   # a plant stem at x = 2.6 on that pixel's ray
    depth[front, col] = s[front] - 0.01                           # a leaf just above the ground in front
    hid = hidden_objects(mask, depth, v)
    assert hid[behind, col] and not hid[front, col]


def test_faces_shade_by_lambert_against_the_sun():
    v, rays = view(SUN_WEST_LOW)
    col = W // 2
    s = v.depth_m[:, col]
    ok = np.isfinite(s)
    x = EYE[0] + s[ok] * rays[ok, col, 0]
    n = np.stack([-ridge_slope(x), np.zeros_like(x), np.ones_like(x)], 1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    lambert = AMBIENT + (1 - AMBIENT) * np.maximum(n @ SUN_WEST_LOW, 0)
    expect = lambert / (AMBIENT + (1 - AMBIENT) * SUN_WEST_LOW[2])
    # Normals by differences over two grid cells: within 3 % of the analytic slope's.
    assert np.abs(v.shade[ok, col] - expect).max() < 0.03
    # The face towards the low sun (towards the camera here) is brighter than flat ground, the far side darker.
    front, back = (x > 1.7) & (x < 1.95), (x > 3.0) & (x < 3.5)
    assert v.shade[ok, col][front].min() > 1.2
    assert np.all(np.abs(v.shade[ok, col][(x < 1.0)] - 1.0) < 0.01)
    sun_east = SUN_WEST_LOW * np.array([-1.0, 1.0, 1.0])
    v2, _ = view(sun_east)
    assert v2.shade[ok, col][front].max() < 0.85
    assert back.sum() == 0 or v2.shade[ok, col][back].min() >= 0.99 * v.shade[ok, col][back].min()


def test_coarse_march_matches_the_full_one_and_a_flat_ground_draws_nothing():
    fine, _ = view(SUN_WEST_LOW)
    coarse, _ = view(SUN_WEST_LOW, ReliefParams(step_px=4))
    # Where a pixel takes its colour from: within 0.15 px for 95 % of pixels (the rest along the occlusion edge).
    moved = np.linalg.norm(fine.map_px - coarse.map_px, axis=2)
    assert np.percentile(moved, 95) < 0.15
    assert np.abs(fine.shade - coarse.shade).mean() < 0.01
    both = np.isfinite(fine.depth_m) & np.isfinite(coarse.depth_m)
    assert (np.abs(fine.depth_m[both] - coarse.depth_m[both]) < 0.05 * fine.depth_m[both]).mean() > 0.9
    flat = Terrain(x0_m=-1.0, y0_m=-3.0, resolution_m=0.05, heights_m=np.zeros((121, 141)))
    k, r_wc, rays_cam = camera()
    assert relief_view(flat, EYE, rays_cam, r_wc, PLANE, plane_homography(k, EYE, r_wc, PLANE), sun_vector=SUN_WEST_LOW,
                       ambient=AMBIENT, max_range_m=8.0) is None
    ground = np.full((H, W, 3), 100, dtype=np.uint8)
    lit = apply_relief(ground, fine)
    assert lit[H // 2, W // 2].tolist() == [int(100 * fine.shade[H // 2, W // 2] + 0.5)] * 3
