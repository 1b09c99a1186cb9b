"""Shadows of the actual plant and robot shapes: the scene as the sun sees it, mapped onto the ground and onto the
plants (the realistic look only; the classic look keeps its stretched-disc plant shadows in the soil tiles).

Each frame TinyRenderer draws the bodies the camera shows once more, small, from a camera far out along the sun's
direction (nearly parallel rays, like the sun's). Its segmentation mask is the silhouette of every plant and robot
as the sun sees it; the ground plane maps into that view by a homography, so one warp of the mask gives each
ground pixel of the frame whether it lies in shadow. Its depth buffer is a shadow map: an object pixel of the frame
(from the frame's depth) whose sun-view depth lies behind the nearest surface the sun sees there is shadowed too
(a plant under a robot or under a taller neighbour's leaves).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from agritwin.sim._pybullet import p

from agritwin.sim.lighting import LightingSpec


@dataclass(frozen=True)
class SunShadowParams:
    size_px: int = 160  # the sun's view, square; a few cm per pixel over a near camera footprint
    distance_m: float = 200.0  # the sun camera's distance: rays parallel within a fraction of a degree
    depth_span_m: float = 8.0  # near/far planes this far either side of the ground point aimed at
    background_depth: float = 0.9999  # normalised depth at and beyond which the sun's view saw nothing
    margin_m: float = 0.5  # sun view's reach beyond the footprint (casters just outside the frame)
    max_extent_m: float = 12.0  # the sun view never covers more than this (the far footprint of a tilted camera)
    blocked_share: float = 0.75  # share of the direct light a plant or robot blocks (leaves let some through)
    penumbra_sigma_px: float = 1.2  # softening of the shadow edge in the frame
    depth_bias_m: float = 0.04  # a surface does not shadow itself within this depth
    object_test_stride_px: int = 2


@dataclass(frozen=True)
class SunView:
    view: list[float]
    proj: list[float]
    ground_to_px: np.ndarray  # 3×3 homography: ground (x, y, 1) -> sun-view pixel
    world_to_clip: np.ndarray  # 4×4
    near_m: float
    far_m: float


def sun_view(lighting: LightingSpec, footprint_xy: np.ndarray, *, params: SunShadowParams) -> SunView:
    """A far, narrow camera looking down the sun's rays at the footprint (N×2 ground points)."""
    lo, hi = footprint_xy.min(axis=0) - params.margin_m, footprint_xy.max(axis=0) + params.margin_m
    centre = (lo + hi) / 2.0
    half = min(float(np.linalg.norm(hi - lo)) / 2.0, params.max_extent_m / 2.0)
    sun = lighting.sun_vector()
    target = np.array([centre[0], centre[1], 0.0])
    eye = target + sun * params.distance_m
    # Any up vector not parallel to the sun's rays; for a sun near the zenith "north" is.
    up = np.array([0.0, 1.0, 0.0]) if abs(sun[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    view = p.computeViewMatrix(eye.tolist(), target.tolist(), up.tolist())
    # The footprint on the ground looks shorter to the sun along its azimuth: a square view that holds its
    # bounding circle on the plane perpendicular to the rays holds it at every elevation.
    fov_deg = math.degrees(2.0 * math.atan(half / params.distance_m))
    near, far = params.distance_m - params.depth_span_m, params.distance_m + params.depth_span_m
    proj = p.computeProjectionMatrixFOV(fov_deg, 1.0, near, far)
    m = np.asarray(proj, dtype=float).reshape(4, 4).T @ np.asarray(view, dtype=float).reshape(4, 4).T
    n = params.size_px
    to_px = np.array([[n / 2.0, 0.0, n / 2.0], [0.0, -n / 2.0, n / 2.0], [0.0, 0.0, 1.0]])
    ground = to_px @ m[[0, 1, 3]][:, [0, 1, 3]]
    return SunView(view=list(view), proj=list(proj), ground_to_px=ground / ground[2, 2], world_to_clip=m,
                   near_m=near, far_m=far)


def render_sun_view(client: int, sv: SunView, *, params: SunShadowParams) -> tuple[np.ndarray, np.ndarray]:
    """The sun's view: (silhouette mask uint8 0/255, depth along the ray in metres), each size_px square."""
    n = params.size_px
    # No segmentation buffer (TinyRenderer skips a pass): a silhouette is wherever something is nearer than the
    # far plane, which the ground (drawn without PyBullet) never is.
    _, _, _, depth, _ = p.getCameraImage(n, n, viewMatrix=sv.view, projectionMatrix=sv.proj, shadow=0,
                                         renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK,
                                         physicsClientId=client)
    d = np.asarray(depth, dtype=np.float32).reshape(n, n)
    z = sv.far_m * sv.near_m / (sv.far_m - (sv.far_m - sv.near_m) * d)
    mask = ((d < params.background_depth).astype(np.uint8)) * np.uint8(255)
    return mask, z.astype(np.float32)


def sun_light_share(lighting: LightingSpec) -> float:
    """Share of a lit ground pixel's light that comes straight from the sun (what a shadow takes away)."""
    direct = lighting.direct_fraction()
    return direct / max(lighting.ambient + direct, 1e-6)


def shade_frame(out: np.ndarray, objects_mask: np.ndarray, frame_depth_m: np.ndarray, rays_cam: np.ndarray,
                eye: np.ndarray, r_world_cam: np.ndarray, img_to_ground: np.ndarray, sv: SunView,
                sun_mask: np.ndarray, sun_depth_m: np.ndarray, *, lighting: LightingSpec,
                params: SunShadowParams) -> None:
    """Darken, in place, the pixels of `out` (H×W×3 uint8, ground and objects already composed) that the sun does
    not reach. `objects_mask` marks object pixels, `frame_depth_m` their distance along the camera's axis,
    `rays_cam` every pixel's ray in the camera frame (H×W×3, z = 1), `img_to_ground` the frame's pixel -> ground
    homography."""
    share = params.blocked_share * sun_light_share(lighting)
    if share <= 0.0:
        return
    h, w = out.shape[:2]
    n = params.size_px
    # Ground: the sun's silhouettes warped into the frame.
    ground = cv2.warpPerspective(sun_mask, sv.ground_to_px @ img_to_ground, (w, h),
                                 flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                 borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    ground[objects_mask] = 0
    # Objects: the shadow-map test on their own surface points, on every other pixel (the sun's view is coarser
    # than that, and the penumbra blur fills the gaps).
    st = params.object_test_stride_px
    sub = objects_mask[::st, ::st]
    vv, uu = np.nonzero(sub)
    if len(vv):
        vv, uu = vv * st, uu * st
        pts = eye[None, :] + (rays_cam[vv, uu] @ r_world_cam.T) * frame_depth_m[vv, uu, None]
        clip = pts @ sv.world_to_clip[:, :3].T + sv.world_to_clip[:, 3]
        cw = clip[:, 3]
        su = np.clip(((clip[:, 0] / cw + 1.0) * n / 2.0).astype(np.int32), 0, n - 1)
        sv_ = np.clip(((1.0 - clip[:, 1] / cw) * n / 2.0).astype(np.int32), 0, n - 1)
        # Depth along the sun's ray: clip w is the view-space distance for a perspective projection.
        shadowed = sun_depth_m[sv_, su] < cw - params.depth_bias_m
        if shadowed.any():
            hit = np.zeros(sub.shape, np.uint8)
            hit[vv[shadowed] // st, uu[shadowed] // st] = 255
            hit = cv2.dilate(hit, np.ones((2, 2), np.uint8))
            big = cv2.resize(hit, (w, h), interpolation=cv2.INTER_NEAREST)
            cv2.bitwise_or(ground, big, dst=ground, mask=objects_mask.view(np.uint8))
    if not ground.any():
        return
    soft = cv2.GaussianBlur(ground, (0, 0), params.penumbra_sigma_px)
    # Light kept per pixel as 0-255, applied to the three channels in one saturating uint8 multiply.
    kept = cv2.convertScaleAbs(soft, alpha=-share, beta=255.0)
    cv2.multiply(out, cv2.merge([kept, kept, kept]), dst=out, scale=1.0 / 255.0)
