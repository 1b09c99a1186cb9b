"""detect_weeds with and without blob splitting (opening or watershed), timed interleaved in one process (so a shared machine's load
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
    variants = {"whole blobs": replace(base, split=replace(base.split, enabled=False)),
                "split": replace(base, split=replace(base.split, method="opening")),
                "watershed": replace(base, split=replace(base.split, method="watershed"))}
    from agritwin.perception.rows import detect_rows

    units = {name: (lambda f, p=p: detect_weeds(f, params=p)) for name, p in variants.items()}
    # The reference the brief asks for: detect_rows in the same process, interleaved (quiet machine: 0.41–0.46 ms).
    units["detect_rows"] = detect_rows
    spent = dict.fromkeys(units, 0.0)
    cpu = dict.fromkeys(units, 0.0)
    for f in frames:
        for fn in units.values():
            fn(f)
    for i in range(args.frames):
        for name, fn in units.items():
            t, c = time.perf_counter(), time.process_time()
            fn(frames[i % len(frames)])
            spent[name] += time.perf_counter() - t
            cpu[name] += time.process_time() - c
    for name, s in spent.items():
        # CPU time is less inflated than wall time when other jobs share the cores.
        print(f"{name:12s} {1e3 * s / args.frames:8.3f} ms/frame wall, {1e3 * cpu[name] / args.frames:8.3f} ms CPU")
    print(f"opening split / whole: {spent['split'] / spent['whole blobs']:.3f}, "
          f"watershed / whole: {spent['watershed'] / spent['whole blobs']:.3f} (wall); CPU: "
          f"{cpu['split'] / cpu['whole blobs']:.3f}, {cpu['watershed'] / cpu['whole blobs']:.3f}")
    print("/ detect_rows (CPU): " + ", ".join(f"{n} {cpu[n] / cpu['detect_rows']:.2f}" for n in variants))
    return 0


if __name__ == "__main__":
    sys.exit(main())
