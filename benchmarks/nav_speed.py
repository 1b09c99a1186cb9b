"""CPU time per 400×300 frame of `detect_rows` by method, measured back to back (ratios survive a shared machine).

Usage: .venv/bin/python benchmarks/nav_speed.py [--frames 400] [--photos DIR]
Frames: the perception bench's synthetic frames, and with --photos the CRDLD photos of DIR shrunk to 400×300
(real fields have more green than the bench's frames). One OpenCV thread; time.process_time around each call;
the median over all calls, interleaving the methods so load drifts hit them alike.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from agritwin.bench.perception import _frames  # noqa: E402
from agritwin.perception.rows import FIELD_PARAMS, RowParams, detect_rows  # noqa: E402

WIDTH_PX, HEIGHT_PX = 400, 300
MAX_PHOTOS = 16


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=400)
    parser.add_argument("--photos", type=Path, default=None, help="a folder of photos (e.g. crdld-shared/image)")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    frames = _frames(np.random.default_rng(0), 8)
    if args.photos is not None:
        paths = sorted(args.photos.glob("*.jpg"))[:MAX_PHOTOS]
        frames += [cv2.resize(cv2.cvtColor(cv2.imread(str(p)), cv2.COLOR_BGR2RGB), (WIDTH_PX, HEIGHT_PX),
                              interpolation=cv2.INTER_AREA) for p in paths]
    methods = {"grid (default)": RowParams(), "paper": replace(RowParams(), method="paper"),
               "pencil (FIELD_PARAMS)": FIELD_PARAMS,
               # The detector alone: FIELD_PARAMS' calibrated confidence without its stability re-detections.
               "pencil (no stability)": replace(FIELD_PARAMS, confidence=replace(FIELD_PARAMS.confidence,
                                                                                 perturbations=())),
               # Round 3: the box-blur shrink alone (the same setting otherwise).
               "pencil (box_linear)": replace(FIELD_PARAMS, pencil=replace(FIELD_PARAMS.pencil, shrink="box_linear")),
               "auto": replace(FIELD_PARAMS, method="auto")}
    times = {name: [] for name in methods}
    for f in frames:  # warm-up (compiles or loads the kernels)
        for p in methods.values():
            detect_rows(f, p)
    for i in range(args.frames):
        f = frames[i % len(frames)]
        for name, p in methods.items():
            t0 = time.process_time()
            detect_rows(f, p)
            times[name].append(time.process_time() - t0)
    base = np.median(times["grid (default)"])
    print(f"{len(frames)} frames {WIDTH_PX}×{HEIGHT_PX}, {args.frames} calls each, 1 OpenCV thread")
    for name, t in times.items():
        print(f"  {name:24s} median {1e3 * np.median(t):.2f} ms   ×{np.median(t) / base:.2f} of grid")
    return 0


if __name__ == "__main__":
    sys.exit(main())
