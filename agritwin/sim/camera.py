"""The robot camera: plants and robots by PyBullet's TinyRenderer, the ground by GroundRenderer, merged by the
segmentation mask; then the camera's own effects (agritwin.sim.camera_effects): vignetting, auto-exposure with
clipping, motion and lens blur, shot and read noise, JPEG.

A frame is a function of the camera, the pose, the time stamp and the camera's noise key only, never of which
frames were rendered before it: the noise of a frame comes from a generator seeded by (noise key, stamp), the
auto-exposure is measured on the frame itself, and the motion (blur, rolling shutter) from the pose one frame
earlier, which the caller passes. So a runner may skip the frames nobody reads and still get the same frames
for the ones it renders (docs/onboard.md, "Camera frames").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from agritwin.sim._pybullet import p

from agritwin.camera_model import CameraModel
from agritwin.sim.camera_effects import CameraEffects, EffectsState
from agritwin.sim.sun_shadows import SunShadowParams, render_sun_view, shade_frame, sun_light_share, sun_view
from agritwin.sim.surroundings import draw_beyond
from agritwin.sim.terrain_relief import ReliefParams, apply_relief, hidden_objects, relief_view
from agritwin.sim.terrain_view import Plane, plane_height, plane_homography, ray_distance, view_plane
from agritwin.sim.world import World

BORDER_SAMPLES = 24
# The classic look's noise bank: a frame takes its noise at a seeded offset in a bank this much longer than a frame.
CLASSIC_NOISE_BANK_EXTRA = 1 << 16
# Seed-sequence words that set the per-camera banks apart from the per-frame streams (which end in a stamp).
BANK_STREAM, LEAF_STREAM, EFFECTS_STREAM = 0xBA4C, 0x7E47, 0xEFFC
STAMP_UNITS_PER_S = 1_000_000  # a frame's stamp enters its seed in microseconds


@dataclass(frozen=True)
class CameraParams:
    noise_std: float = 2.0  # read noise, 0-255 units
    auto_exposure: bool = True
    exposure_target_luma: float = 105.0
    exposure_gain_range: tuple[float, float] = (0.6, 2.5)
    cull_margin_px: float = 60.0
    cull_margin_m: float = 0.4
    # Beyond this the ground is drawn as sky: a tilted-up view would otherwise generate dozens of soil tiles a frame.
    max_ground_range_m: float = 8.0
    tiny_shadows: bool = False
    # The realistic look's shadows of the actual plant and robot shapes (agritwin.sim.sun_shadows).
    sun_shadows: SunShadowParams = SunShadowParams()
    min_sun_share: float = 0.03  # below this share of direct light (overcast) shadows are not worth drawing
    # Camera effects; the defaults are an ideal camera (scenarios get realistic ones from their appearance).
    effects: CameraEffects = CameraEffects()
    # On terrain: the relief drawn over the plane-drawn ground (agritwin.sim.terrain_relief).
    relief: ReliefParams = ReliefParams()


class SimCamera:
    def __init__(self, world: World, model: CameraModel, *, params: CameraParams = CameraParams(),
                 rng: np.random.Generator | None = None, noise_key: tuple[int, int] | None = None) -> None:
        """noise_key: the two words that seed this camera's noise (a render worker's copy of a camera gets its
        owner's); None draws them from rng (default: a fixed generator)."""
        self.world = world
        self.model = model
        self.params = params
        if noise_key is None:
            rng = rng if rng is not None else np.random.default_rng(0)
            noise_key = tuple(int(v) for v in rng.integers(0, 1 << 32, 2))
        self.noise_key = tuple(int(v) for v in noise_key)
        self._effects = EffectsState(model, params.effects, self._stream(EFFECTS_STREAM))
        # Callers that give no stamps (a render set, a benchmark) get frames numbered in call order.
        self._unstamped = 0
        self._last_eye: np.ndarray | None = None
        self._classic_bank: np.ndarray | None = None
        self._leaf_bank: np.ndarray | None = None
        self._fill: np.ndarray | None = None
        proj = list(p.computeProjectionMatrixFOV(model.vfov_deg, model.width_px / model.height_px,
                                                 model.near_m, model.far_m))
        # TinyRenderer puts NDC (0, 0) at pixel (W/2, H/2 - 1) + ½; shift half a pixel so rendered images
        # follow CameraModel's convention (pixel centres at integers, cx = (W-1)/2) exactly.
        proj[8] += 1.0 / model.width_px
        proj[9] += 1.0 / model.height_px
        self._proj = proj
        m = model
        uv = self._border_pixels()
        # Border rays in the camera frame; the footprint is cast from the actual camera pose each frame, since
        # the robot pitches and rolls as it accelerates and turns.
        self._border_rays_cam = np.stack([(uv[:, 0] - m.cx) / m.fx, (uv[:, 1] - m.cy) / m.fy, np.ones(len(uv))], 1)
        vv, uu = np.mgrid[0:m.height_px, 0:m.width_px]
        self._pixel_rays_cam = np.stack([(uu - m.cx) / m.fx, (vv - m.cy) / m.fy, np.ones_like(uu, dtype=float)], -1)

    def _border_pixels(self) -> np.ndarray:
        w, h = self.model.width_px - 1, self.model.height_px - 1
        s = np.linspace(0, 1, BORDER_SAMPLES)
        return np.concatenate([
            np.stack([s * w, np.zeros_like(s)], 1), np.stack([np.full_like(s, w), s * h], 1),
            np.stack([s[::-1] * w, np.full_like(s, h)], 1), np.stack([np.zeros_like(s), s[::-1] * h], 1),
        ])

    def footprint_world(self, eye: np.ndarray, r_world_cam: np.ndarray, *,
                        plane: Plane | None = None) -> tuple[np.ndarray, bool]:
        """Ground points (N×2, world) seen along the image border, cut at max range; and whether any border ray
        misses the ground within that range (then part of the image is sky). plane: the ground's plane on
        terrain (agritwin.sim.terrain_view), None for the flat field z = 0."""
        rays = self._border_rays_cam @ r_world_cam.T
        far = self.params.max_ground_range_m
        if plane is not None:
            s = ray_distance(eye, rays, plane)
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.where(rays[:, 2] < -1e-9, -eye[2] / rays[:, 2], np.inf)
        horiz = np.linalg.norm(rays[:, :2], axis=1)
        reach = s * horiz
        miss = ~np.isfinite(reach) | (reach > far)
        dirs = rays[:, :2] / np.maximum(horiz, 1e-9)[:, None]
        dist = np.where(miss, far, reach)
        return eye[:2] + dirs * dist[:, None], bool(miss.any())

    def _beyond_range(self, eye: np.ndarray, r_world_cam: np.ndarray, *,
                      plane: Plane | None = None) -> tuple[np.ndarray, np.ndarray]:
        """World rays of every pixel, and which pixels see no ground within max range (far field or sky)."""
        rays = self._pixel_rays_cam @ r_world_cam.T
        if plane is not None:
            s = ray_distance(eye, rays, plane)
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.where(rays[..., 2] < -1e-9, -eye[2] / rays[..., 2], np.inf)
        reach = s * np.linalg.norm(rays[..., :2], axis=-1)
        return rays, ~np.isfinite(reach) | (reach > self.params.max_ground_range_m)

    def pose_world(self, t_world_robot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera optical centre and camera-to-world rotation for a robot ground-frame transform."""
        r = t_world_robot[:3, :3]
        eye = t_world_robot[:3, :3] @ self.model.position_robot + t_world_robot[:3, 3]
        return eye, r @ self.model.rotation_cam_to_robot

    def ground_homography(self, eye: np.ndarray, r_world_cam: np.ndarray, *, plane: Plane | None = None) -> np.ndarray:
        if plane is not None:
            return plane_homography(self.model.K, eye, r_world_cam, plane)
        r_cam_world = r_world_cam.T
        t = -r_cam_world @ eye
        h = self.model.K @ np.stack([r_cam_world[:, 0], r_cam_world[:, 1], t], axis=1)
        return h / h[2, 2]

    def visible_plants(self, t_world_robot: np.ndarray, eye: np.ndarray, r_world_cam: np.ndarray, *,
                       plane: Plane | None = None) -> np.ndarray:
        prm, m = self.params, self.model
        fp, _ = self.footprint_world(eye, r_world_cam, plane=plane)
        field = self.world.field
        cand = field.index.query_box(fp.min(0) - prm.cull_margin_m, fp.max(0) + prm.cull_margin_m)
        if len(cand) == 0:
            return cand
        pl = field.plants
        terrain = field.terrain
        base_z = np.zeros(len(cand)) if terrain is None else terrain.height_at(pl.xy[cand])
        pts = np.concatenate([pl.xy[cand], base_z[:, None]], axis=1)
        tops = pts.copy()
        tops[:, 2] = base_z + pl.height_m[cand]
        keep = np.zeros(len(cand), dtype=bool)
        for q in (pts, tops):
            cam = (q - eye) @ r_world_cam
            z = cam[:, 2]
            with np.errstate(divide="ignore", invalid="ignore"):
                u = m.fx * cam[:, 0] / z + m.cx
                v = m.fy * cam[:, 1] / z + m.cy
            mg = prm.cull_margin_px
            keep |= (z > 0) & (u > -mg) & (u < m.width_px + mg) & (v > -mg) & (v < m.height_px + mg)
        return cand[keep]

    def _stream(self, word: int) -> np.random.Generator:
        return np.random.default_rng([*self.noise_key, word])

    def frame_rng(self, stamp_s: float) -> np.random.Generator:
        """The generator of the frame taken at stamp_s: the same for that stamp whatever was rendered before."""
        if not stamp_s >= 0.0:
            raise ValueError(f"camera frame stamp must be a time >= 0 s, got {stamp_s}")
        return np.random.default_rng([*self.noise_key, int(round(stamp_s * STAMP_UNITS_PER_S))])

    def render(self, t_world_robot: np.ndarray, *, stamp_s: float | None = None,
               t_world_robot_before: np.ndarray | None = None) -> np.ndarray:
        """One H×W×3 uint8 RGB frame for the robot ground-frame transform `t_world_robot` (4×4) at time stamp_s.

        t_world_robot_before: the transform one frame period (1/fps) earlier, for the image motion during the
        exposure (blur, rolling shutter); None: standing still. Without a stamp, frames are numbered in call
        order (k / fps) and the motion is taken from the previous call's pose."""
        m, prm, world = self.model, self.params, self.world
        eye, r_wc = self.pose_world(t_world_robot)
        if stamp_s is None:
            stamp_s = self._unstamped / m.fps
            self._unstamped += 1
            eye_before, self._last_eye = self._last_eye, eye.copy()
        else:
            eye_before = None if t_world_robot_before is None else self.pose_world(t_world_robot_before)[0]
        rng = self.frame_rng(stamp_s)
        plane = None
        if world.field.terrain is not None:
            plane = view_plane(world.field.terrain, eye, self._border_rays_cam @ r_wc.T,
                               max_range_m=prm.max_ground_range_m)
        world.plants.show(self.visible_plants(t_world_robot, eye, r_wc, plane=plane))
        view = p.computeViewMatrix(eye.tolist(), (eye + r_wc[:, 2]).tolist(), (-r_wc[:, 1]).tolist())
        lt = world.lighting
        _, _, rgba, depth, seg = p.getCameraImage(
            m.width_px, m.height_px, viewMatrix=view, projectionMatrix=self._proj,
            lightDirection=(lt.sun_vector() * 100.0).tolist(), lightColor=[1, 1, 1], lightDistance=100.0,
            shadow=1 if (prm.tiny_shadows and lt.shadows) else 0, lightAmbientCoeff=lt.ambient,
            lightDiffuseCoeff=1.0 - lt.ambient, lightSpecularCoeff=0.05,
            renderer=p.ER_TINY_RENDERER, physicsClientId=world.client,
        )
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(m.height_px, m.width_px, 4)
        seg = np.asarray(seg).reshape(m.height_px, m.width_px)
        fp, sees_sky = self.footprint_world(eye, r_wc, plane=plane)
        # Every pixel gets a defined value even if no tile reaches it: frames must be a function of the pose only.
        out = self._soil_fill().copy()
        look = world.appearance
        if sees_sky and look is None:  # the classic look: a flat sky colour beyond max range
            out[self._beyond_range(eye, r_wc, plane=plane)[1]] = world.ground.params.sky_rgb
        elif sees_sky:
            rays, beyond = self._beyond_range(eye, r_wc, plane=plane)
            spec = world.field.spec
            cover = min(1.0, 2 * spec.plants.radius_m / spec.rows.spacing_m)
            # The far field is drawn as level ground at the eye's height above the view plane.
            far_eye = eye if plane is None else np.array([eye[0], eye[1], eye[2] - plane_height(plane, eye[0], eye[1])])
            draw_beyond(out, beyond, rays, far_eye, look=world.appearance, lighting=world.lighting,
                        soil_rgb=world.ground.soil_rgb, crop_cover=cover, max_range_m=self.params.max_ground_range_m)
        h_ground = self.ground_homography(eye, r_wc, plane=plane)
        world.ground.draw(out, h_ground, fp)
        # OpenCV's channel drop and masked copy: the same bytes as numpy's, without its slow 3-wide inner loops.
        objects = cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB)
        if look is not None and look.leaf_texture > 0:
            # Leaves are not flat colour: veins, speckle and gloss give their pixels fine contrast.
            objects = cv2.add(objects, self._leaf_texture(rng), dtype=cv2.CV_8U)
        objects_mask = seg >= 0
        if plane is not None:
            out, objects_mask = self._draw_relief(out, objects_mask, depth, eye, r_wc, plane, h_ground)
        cv2.copyTo(objects, objects_mask.view(np.uint8), out)
        if look is None:
            return self._expose_classic(out, rng)
        if lt.shadows and sun_light_share(lt) >= prm.min_sun_share:
            self._cast_shadows(out, objects_mask, depth, eye, r_wc, fp, plane=plane)
        return self._expose(out, self._image_speed_px(eye, eye_before, r_wc, plane=plane), rng)

    def _draw_relief(self, out: np.ndarray, objects_mask: np.ndarray, depth, eye: np.ndarray, r_wc: np.ndarray,
                     plane: Plane, h_ground: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ground resampled onto the terrain's relief and shaded by it; plants behind a ridge hidden."""
        lt = self.world.lighting
        view = relief_view(self.world.field.terrain, eye, self._pixel_rays_cam, r_wc, plane, h_ground,
                           sun_vector=lt.sun_vector(), ambient=lt.ambient, max_range_m=self.params.max_ground_range_m,
                           params=self.params.relief)
        if view is None:
            return out, objects_mask
        out = apply_relief(out, view)
        if objects_mask.any():
            objects_mask = objects_mask & ~hidden_objects(objects_mask, self._object_depth(depth), view,
                                                          params=self.params.relief)
        return out, objects_mask

    def _object_depth(self, depth) -> np.ndarray:
        """Camera-z distance (m) per pixel from TinyRenderer's depth buffer."""
        m = self.model
        d = np.asarray(depth, dtype=np.float32).reshape(m.height_px, m.width_px)
        return m.far_m * m.near_m / (m.far_m - (m.far_m - m.near_m) * d)

    def _cast_shadows(self, out: np.ndarray, objects_mask: np.ndarray, depth, eye: np.ndarray, r_wc: np.ndarray,
                      footprint_xy: np.ndarray, *, plane=None) -> None:
        m, sp, world = self.model, self.params.sun_shadows, self.world
        sv = sun_view(world.lighting, footprint_xy, params=sp)
        sun_mask, sun_depth = render_sun_view(world.client, sv, params=sp)
        z = self._object_depth(depth)
        img_to_ground = np.linalg.inv(self.ground_homography(eye, r_wc, plane=plane))
        shade_frame(out, objects_mask, z, self._pixel_rays_cam, eye, r_wc, img_to_ground, sv, sun_mask, sun_depth,
                    lighting=world.lighting, params=sp)

    def _soil_fill(self) -> np.ndarray:
        """An image of the plain soil colour (cast to uint8 as numpy casts it), made once per camera."""
        if self._fill is None:
            m = self.model
            self._fill = np.empty((m.height_px, m.width_px, 3), dtype=np.uint8)
            self._fill[:] = self.world.ground.soil_rgb
        return self._fill

    def _leaf_texture(self, rng: np.random.Generator) -> np.ndarray:
        """H×W×3 float32 zero-mean texture for object pixels, a fresh window of a fixed bank each frame (placed
        by the frame's generator rng)."""
        m = self.model
        if self._leaf_bank is None:
            rng_bank = np.random.default_rng([self.world.appearance.seed & 0xFFFFFFFF, LEAF_STREAM])
            bank = rng_bank.standard_normal((m.height_px + 32, m.width_px + 32, 1), dtype=np.float32)
            bank = cv2.GaussianBlur(bank, (0, 0), 0.7)[:, :, None]
            bank *= self.world.appearance.leaf_texture / max(float(bank.std()), 1e-6)
            self._leaf_bank = np.ascontiguousarray(np.repeat(bank, 3, axis=2))
        oy, ox = (int(v) for v in rng.integers(0, 32, 2))
        return self._leaf_bank[oy:oy + m.height_px, ox:ox + m.width_px]

    def _image_speed_px(self, eye: np.ndarray, last: np.ndarray | None, r_wc: np.ndarray, *,
                        plane: Plane | None = None) -> np.ndarray:
        """Image motion of the ground at the image centre during one frame (px, as (du, dv)), from the camera's
        move since one frame earlier (`last`, its centre then); a jump faster than a robot drives (a new pose)
        counts as standing still."""
        if last is None:
            return np.zeros(2)
        step = eye - last
        if np.linalg.norm(step) * self.model.fps > self.params.effects.max_speed_mps:
            return np.zeros(2)
        m = self.model
        centre = self.pixels_ground_point(eye, r_wc, plane=plane)
        if centre is None:
            return np.zeros(2)
        cam_now = (centre - eye) @ r_wc
        cam_then = (centre - (eye - step)) @ r_wc
        uv = lambda c: np.array([m.fx * c[0] / c[2], m.fy * c[1] / c[2]])
        return uv(cam_now) - uv(cam_then)

    def pixels_ground_point(self, eye: np.ndarray, r_wc: np.ndarray, *, plane: Plane | None = None) -> np.ndarray | None:
        """The ground point seen at the image centre (world), or None when the optical axis misses the ground."""
        ray = r_wc[:, 2]
        if plane is not None:
            s = float(ray_distance(eye, ray, plane))
            return None if not np.isfinite(s) else eye + ray * s
        if ray[2] > -1e-6:
            return None
        return eye + ray * (-eye[2] / ray[2])

    def _exposure_gain(self, luma: float) -> float:
        """Auto-exposure measured on the frame itself (no state carried between frames: a frame must not depend
        on which frames before it were rendered)."""
        lo, hi = self.params.exposure_gain_range
        return float(np.clip(self.params.exposure_target_luma / (luma + 1e-3), lo, hi))

    def _expose_classic(self, img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Exposure, colour cast and Gaussian noise (the classic look): floor(clip(img × gain + N(0, σ²))).

        The noise is a window of a per-camera bank of independent normals at an offset drawn by the frame's
        generator: within a frame every pixel's noise is a distinct draw, and two frames share a pixel's value
        only when their offsets coincide (1 in CLASSIC_NOISE_BANK_EXTRA); drawing 360 000 normals a frame cost
        more than the rest of the exposure."""
        prm = self.params
        h, w = img.shape[:2]
        gain = np.asarray(self.world.lighting.gain_rgb(), dtype=np.float64)
        if prm.auto_exposure:
            # The mean of img × gain over all pixels and channels, from the channel means.
            gain = gain * self._exposure_gain(float(np.dot(cv2.mean(img)[:3], gain)) / 3.0)
        # The per-channel gain as one image row (W×3 wide): numpy's inner loop a whole row long, not 3 wide.
        gain_row = np.tile(gain.astype(np.float32), w)
        f = img.reshape(h, w * 3).astype(np.float32)
        f *= gain_row
        if prm.noise_std <= 0:
            return np.clip(f, 0, 255).astype(np.uint8).reshape(h, w, 3)
        n = h * w * 3
        if self._classic_bank is None or self._classic_bank.size != n + CLASSIC_NOISE_BANK_EXTRA:
            bank = self._stream(BANK_STREAM).standard_normal(n + CLASSIC_NOISE_BANK_EXTRA, dtype=np.float32)
            # Pre-scaled, and shifted by half a level: OpenCV's saturating cast rounds, the classic look floors.
            self._classic_bank = bank * np.float32(prm.noise_std) - np.float32(0.5)
        o = int(rng.integers(0, CLASSIC_NOISE_BANK_EXTRA))
        noise = self._classic_bank[o:o + n].reshape(h, w * 3)
        return cv2.add(f, noise, dtype=cv2.CV_8U).reshape(h, w, 3)

    def _expose(self, img: np.ndarray, motion_px: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        prm = self.params
        gain = self.world.lighting.gain_rgb()
        if prm.auto_exposure:
            luma = float(np.mean(cv2.mean(img)[:3])) * float(gain.mean())
            gain = gain * self._exposure_gain(luma)
        return self._effects.apply(img, gain, motion_px, read_noise_std=prm.noise_std, frame_rng=rng)


def look_transform(x_m: float, y_m: float, yaw_rad: float) -> np.ndarray:
    """A level robot ground frame at (x, y) facing yaw: for rendering without a robot body."""
    t = np.eye(4)
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    t[:2, :2] = [[c, -s], [s, c]]
    t[0, 3], t[1, 3] = x_m, y_m
    return t
