"""Speed of the perception units on 400×300 frames, single-threaded (frames per second, ms per frame)."""

from __future__ import annotations

import time

import numpy as np
from agritwin import cli_args

FRAME_WIDTH_PX = 400
FRAME_HEIGHT_PX = 300
ROW_SPACING_PX = 70
ROW_HALF_WIDTH_PX = 8
SOIL_RGB = (120, 90, 60)
PLANT_RGB = (60, 150, 40)
NOISE_GREY = 12


def add_arguments(parser) -> None:
    parser.add_argument("--frames", type=cli_args.count, default=2000, help="frames per unit (default 2000)")
    parser.add_argument("--seed", type=cli_args.seed, default=0, help="seed of the synthetic frames")


def _frames(rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """A few synthetic field frames (green rows converging upwards on noisy soil), cycled through the timing."""
    ys, xs = np.mgrid[0:FRAME_HEIGHT_PX, 0:FRAME_WIDTH_PX]
    frames = []
    for _ in range(count):
        shift = rng.uniform(-ROW_SPACING_PX / 2, ROW_SPACING_PX / 2)
        # Rows spread out towards the bottom, as under a tilted camera.
        spread = 0.5 + 0.5 * ys / (FRAME_HEIGHT_PX - 1)
        u = (xs - FRAME_WIDTH_PX / 2) / spread - shift
        near = np.abs((u + ROW_SPACING_PX / 2) % ROW_SPACING_PX - ROW_SPACING_PX / 2) < ROW_HALF_WIDTH_PX
        img = np.where(near[..., None], np.array(PLANT_RGB), np.array(SOIL_RGB)).astype(np.int16)
        img += rng.integers(-NOISE_GREY, NOISE_GREY + 1, img.shape, dtype=np.int16)
        frames.append(np.clip(img, 0, 255).astype(np.uint8))
    return frames


def _time(fn, frames: list[np.ndarray], n: int) -> float:
    for f in frames:  # warm-up: imports, caches
        fn(f)
    start = time.perf_counter()
    for i in range(n):
        fn(frames[i % len(frames)])
    return (time.perf_counter() - start) / n


def run(args) -> int:
    import cv2

    from agritwin.camera_model import CameraModel
    from agritwin.perception.guidance import row_guidance
    from agritwin.perception.rows import detect_rows
    from agritwin.perception.weeds import detect_weeds

    cv2.setNumThreads(1)
    frames = _frames(np.random.default_rng(args.seed), 8)
    camera = CameraModel(width_px=FRAME_WIDTH_PX, height_px=FRAME_HEIGHT_PX)
    units = {
        "rows (detect_rows)": detect_rows,
        "rows + guidance": lambda f: row_guidance(detect_rows(f), camera),
        "weeds (detect_weeds)": detect_weeds,
    }
    # detect_rows must be timed on one thread: the figure is per core, and the robot shares its CPU.
    print(f"perception bench: {FRAME_WIDTH_PX}×{FRAME_HEIGHT_PX} frames, {args.frames} frames, "
          f"{cv2.getNumThreads()} OpenCV thread")
    for name, fn in units.items():
        per_frame_s = _time(fn, frames, args.frames)
        print(f"{name:24s} {1.0 / per_frame_s:8.0f} fps  {per_frame_s * 1e3:7.3f} ms/frame")
    return 0
