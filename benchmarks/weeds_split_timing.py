"""detect_weeds with and without blob splitting, timed interleaved in one process (so a shared machine's load
hits both alike): the ratio is the cost of splitting. Prints wall and process CPU time per frame.

    .venv/bin/python benchmarks/weeds_split_timing.py [--frames 200] [--seed 0]

Frames: the synthetic frames of `agritwin bench perception`.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace

import cv2
import numpy as np

from agritwin.bench.perception import _frames
from agritwin.perception.weeds import WeedParams, detect_weeds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    cv2.setNumThreads(1)
    frames = _frames(np.random.default_rng(args.seed), 8)
    base = WeedParams()
    variants = {"whole blobs": replace(base, split=replace(base.split, enabled=False)), "split": base}
    spent = dict.fromkeys(variants, 0.0)
    cpu = dict.fromkeys(variants, 0.0)
    for f in frames:
        for p in variants.values():
            detect_weeds(f, params=p)
    for i in range(args.frames):
        for name, p in variants.items():
            t, c = time.perf_counter(), time.process_time()
            detect_weeds(frames[i % len(frames)], params=p)
            spent[name] += time.perf_counter() - t
            cpu[name] += time.process_time() - c
    for name, s in spent.items():
        # CPU time is less inflated than wall time when other jobs share the cores.
        print(f"{name:12s} {1e3 * s / args.frames:8.3f} ms/frame wall, {1e3 * cpu[name] / args.frames:8.3f} ms CPU")
    print(f"split / whole: {spent['split'] / spent['whole blobs']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
