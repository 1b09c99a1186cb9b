"""What a real camera does to the light it gets, after the scene is drawn: vignetting, lens distortion, motion and
lens blur, shot and read noise, clipping, JPEG compression. Numpy and OpenCV only.

Everything that does not change from frame to frame (the vignetting map, the distortion map, a bank of Gaussian
noise) is computed once per camera, so the effects cost a few array passes a frame: a frame with them must cost
no more than one without (the budget in docs/realism.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from agritwin.camera_model import CameraModel

# Noise bank margin: each frame takes the bank at an offset within it drawn by the frame's own generator.
NOISE_BANK_MARGIN_PX = 32


@dataclass(frozen=True)
class CameraEffects:
    """The defaults are an ideal camera; `from_appearance` gives a realistic one."""

    shot_noise_gain: float = 0.0  # variance per unit of signal (0-255 units)
    defocus_sigma_px: float = 0.0
    exposure_time_ms: float = 0.0  # motion blur = image speed × exposure time
    vignetting: float = 0.0  # share of brightness lost in the corners (cos⁴-like radial fall-off)
    jpeg_quality: int = 100  # 100: no compression
    rolling_shutter_ms: float = 0.0  # readout time, top row to bottom row; 0: global shutter
    white_balance_shift: float = 0.0  # red gain 1 + s, blue 1 - s (normalised to keep the luma)
    white_balance_tint: float = 0.0  # green gain 1 + t (normalised to keep the luma): a green or magenta cast
    sharpening: float = 0.0  # the camera's unsharp mask: amount of (image - blurred image) added back; 0: none
    sharpen_sigma_px: float = 0.8  # the unsharp mask's blur, 3x3 (an IP camera's processor sharpens 1-2 px detail)
    # A pose change faster than this between frames is a jump (a new scene), not motion.
    max_speed_mps: float = 3.0
    min_blur_px: float = 0.5  # motion shorter than this is not worth a filter pass


def effects_from_appearance(look) -> CameraEffects:
    return CameraEffects(shot_noise_gain=look.shot_noise_gain, defocus_sigma_px=look.defocus_sigma_px,
                         exposure_time_ms=look.exposure_time_ms, vignetting=look.vignetting,
                         jpeg_quality=int(round(look.jpeg_quality)), rolling_shutter_ms=look.rolling_shutter_ms,
                         white_balance_shift=look.white_balance_shift,
                         white_balance_tint=look.white_balance_tint, sharpening=look.sharpening)


# Rec. 601 luma weights (R, G, B): white balance moves the colour, not the brightness auto-exposure aimed at.
LUMA_RGB = (0.299, 0.587, 0.114)


def white_balance_gains(shift: float, tint: float = 0.0) -> np.ndarray:
    """Per-channel gains of a white balance off by `shift` along the colour temperature (red 1 + s, blue 1 - s)
    and by `tint` across it (green 1 + t), scaled to luma 1."""
    g = np.array([1.0 + shift, 1.0 + tint, 1.0 - shift], dtype=np.float32)
    return g / float(np.dot(LUMA_RGB, g))


def sharpen_kernel(amount: float, sigma_px: float) -> np.ndarray:
    """A 3x3 unsharp mask, image + amount x (image - Gaussian-blurred image), as one filter: half the cost of a
    blur and a weighted sum."""
    g = cv2.getGaussianKernel(3, sigma_px).astype(np.float32)
    k = -amount * (g @ g.T)
    k[1, 1] += 1.0 + amount
    return k


def vignetting_map(model: CameraModel, strength: float) -> np.ndarray:
    """H×W×1 float32 gain, 1 at the centre falling to 1 − strength in the corners (smooth radial, like cos⁴ of the
    field angle scaled to the lens)."""
    h, w = model.height_px, model.width_px
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    r2 = ((xx - model.cx) ** 2 + (yy - model.cy) ** 2) / (model.cx ** 2 + model.cy ** 2)
    return (1.0 - strength * r2 * (0.6 + 0.4 * r2))[:, :, None].astype(np.float32)


def distortion_maps(model: CameraModel) -> tuple[np.ndarray, np.ndarray] | None:
    """For cv2.remap: for every pixel of the distorted image, where it lies in the ideal (pinhole) image; None for
    a lens without distortion."""
    if model.distortion_k1 == 0.0 and model.distortion_k2 == 0.0:
        return None
    h, w = model.height_px, model.width_px
    vv, uu = np.mgrid[0:h, 0:w].astype(np.float32)
    pts = np.stack([uu.ravel(), vv.ravel()], axis=1)[:, None, :]
    dist = np.array([model.distortion_k1, model.distortion_k2, 0.0, 0.0], dtype=np.float64)
    ideal = cv2.undistortPoints(pts, model.K, dist, P=model.K).reshape(h, w, 2)
    return ideal[..., 0].astype(np.float32), ideal[..., 1].astype(np.float32)


class EffectsState:
    """One camera's effects with its precomputed maps and its noise bank (drawn once from rng); where a frame
    takes its noise in the bank comes from that frame's generator, so no state moves on from frame to frame.

    The per-frame work is done in uint8 through lookup tables and OpenCV's saturating arithmetic: gain and
    clipping by one 3-channel table, the noise level per pixel by another, so a frame with the effects costs
    less than the plain float pipeline it replaced."""

    def __init__(self, model: CameraModel, effects: CameraEffects, rng: np.random.Generator) -> None:
        self.model = model
        self.effects = effects
        self.rng = rng
        self._vig = None
        if effects.vignetting > 0:
            # As uint8 (gain × 255): OpenCV's integer multiply with a scale is several times cheaper than a
            # uint8 × float32 one, and 1/255 steps of gain are below the noise.
            vig = np.repeat(vignetting_map(model, effects.vignetting), 3, axis=2)
            self._vig = np.clip(vig * 255.0 + 0.5, 0, 255).astype(np.uint8)
        self._maps = distortion_maps(model)
        self._bank: np.ndarray | None = None
        self._levels = np.arange(256, dtype=np.float32)
        self._wb = white_balance_gains(effects.white_balance_shift, effects.white_balance_tint)
        self._sharpen = sharpen_kernel(effects.sharpening, effects.sharpen_sigma_px) if effects.sharpening > 0 else None

    def _noise(self, h: int, w: int, frame_rng: np.random.Generator) -> np.ndarray:
        if self._bank is None:
            m = NOISE_BANK_MARGIN_PX
            self._bank = self.rng.standard_normal((h + m, w + m, 3), dtype=np.float32)
        oy, ox = (int(v) for v in frame_rng.integers(0, NOISE_BANK_MARGIN_PX, 2))
        return self._bank[oy:oy + h, ox:ox + w]

    def apply(self, img: np.ndarray, gain_rgb: np.ndarray, motion_px: np.ndarray, *,
              read_noise_std: float, frame_rng: np.random.Generator | None = None) -> np.ndarray:
        """H×W×3 uint8 scene radiance (0-255 scale) and the exposure gain per channel -> the camera's uint8 RGB
        frame: vignetting, distortion, blur, exposure with clipping, noise, sharpening, JPEG. frame_rng: the
        frame's own generator (SimCamera seeds one per frame stamp); None uses the state's rng."""
        e = self.effects
        out = img
        if self._vig is not None:
            out = cv2.multiply(out, self._vig, scale=1.0 / 255.0)
        if self._maps is not None:
            out = cv2.remap(out, self._maps[0], self._maps[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        if e.rolling_shutter_ms > 0:
            out = self._rolling_shutter(out, np.asarray(motion_px, dtype=float))
        blur = np.asarray(motion_px, dtype=float) * e.exposure_time_ms * 1e-3 * self.model.fps
        if float(np.hypot(*blur)) >= e.min_blur_px:
            out = cv2.filter2D(out, -1, _line_kernel(blur))
        if e.defocus_sigma_px > 0.05:
            out = cv2.GaussianBlur(out, (0, 0), e.defocus_sigma_px)
        # Exposure: one table per channel maps scene level to the sensor's clipped level.
        gain = np.asarray(gain_rgb, dtype=np.float32) * self._wb
        lut = np.clip(self._levels[:, None] * gain[None, :] + 0.5, 0, 255).astype(np.uint8)
        out = cv2.LUT(np.ascontiguousarray(out), lut.reshape(256, 1, 3))
        if read_noise_std > 0 or e.shot_noise_gain > 0:
            std = np.sqrt(read_noise_std ** 2 + e.shot_noise_gain * self._levels).astype(np.float32)
            sigma = cv2.LUT(out, np.repeat(std[:, None], 3, axis=1).reshape(256, 1, 3))
            h, w = out.shape[:2]
            sigma = cv2.multiply(sigma, self._noise(h, w, self.rng if frame_rng is None else frame_rng))
            out = cv2.add(out, sigma, dtype=cv2.CV_8U)
        if self._sharpen is not None:
            # The camera's processor sharpens after the sensor (so its noise is sharpened too), before JPEG.
            out = cv2.filter2D(out, -1, self._sharpen)
        if e.jpeg_quality < 100:
            # OpenCV's JPEG takes BGR: its luma weights must fall on the right channels.
            ok, buf = cv2.imencode(".jpg", cv2.cvtColor(out, cv2.COLOR_RGB2BGR),
                                   [cv2.IMWRITE_JPEG_QUALITY, int(e.jpeg_quality)])
            if ok:
                out = cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        return out


    def _rolling_shutter(self, img: np.ndarray, motion_px: np.ndarray) -> np.ndarray:
        """Rows are read one after another: row v sees the scene (v/(H-1) - ½) x readout later than the middle
        row, by when it has moved that share of the frame's image motion. A skew of under min_blur_px is skipped."""
        e, h, w = self.effects, img.shape[0], img.shape[1]
        shift = motion_px * e.rolling_shutter_ms * 1e-3 * self.model.fps  # px over the whole readout
        if float(np.hypot(*shift)) < e.min_blur_px:
            return img
        # The skew is linear in the row: one affine warp (a shear), far cheaper than a per-pixel remap.
        k = 1.0 / max(h - 1, 1)
        src_from_dst = np.array([[1.0, -shift[0] * k, shift[0] / 2.0], [0.0, 1.0 - shift[1] * k, shift[1] / 2.0]])
        return cv2.warpAffine(img, src_from_dst, (w, h), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_REPLICATE)


def _line_kernel(blur_px: np.ndarray) -> np.ndarray:
    """A normalised line of the blur's length and direction (box motion blur)."""
    length = float(np.hypot(*blur_px))
    size = int(math.ceil(length)) | 1
    k = np.zeros((size, size), np.float32)
    c = size // 2
    d = blur_px / max(length, 1e-9) * (length / 2)
    cv2.line(k, (int(round(c - d[0])), int(round(c - d[1]))), (int(round(c + d[0])), int(round(c + d[1]))), 1.0, 1,
             cv2.LINE_AA)
    return k / max(float(k.sum()), 1e-9)
