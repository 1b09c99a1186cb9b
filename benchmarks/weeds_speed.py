"""detect_weeds' cost against detect_rows' in the same process, robust to a shared machine: per frame the least
thread CPU time of --reps calls (time.thread_time: time this thread ran, so other processes' load counts little),
averaged over the frames. Two frame sets: the synthetic frames of `agritwin bench perception` (rows only, no
`rows` passed: every row blob is classified, the worst case) and rendered PyBullet frames of the weedy-spray field
(`rows=detect_rows(frame)`, as on board).

    .venv/bin/python benchmarks/weeds_speed.py [--reps 5] [--rendered 6] [--seed 23]

Run it with PYTHONPATH at two checkouts back to back to compare code versions.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def least_cpu_ms(fn, items, reps: int) -> float:
    total = 0.0
    for item in items:
        fn(*item)
        best = float("inf")
        for _ in range(reps):
            t = time.thread_time()
            fn(*item)
            best = min(best, time.thread_time() - t)
        total += best
    return total / len(items) * 1e3


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--rendered", type=int, default=6, help="rendered frames (0: none)")
    ap.add_argument("--seed", type=int, default=23, help="field seed of the rendered frames")
    args = ap.parse_args()
    import cv2

    from agritwin.bench.perception import _frames
    from agritwin.perception.rows import detect_rows
    from agritwin.perception.weeds import detect_weeds

    cv2.setNumThreads(1)
    synthetic = [(f,) for f in _frames(np.random.default_rng(0), 8)]
    rows_ms = least_cpu_ms(detect_rows, synthetic, args.reps)
    weeds_ms = least_cpu_ms(detect_weeds, synthetic, args.reps)
    print(f"bench frames:    detect_rows {rows_ms:6.3f} ms  detect_weeds {weeds_ms:6.3f} ms  "
          f"ratio {weeds_ms / rows_ms:5.2f}")
    if args.rendered:
        from split_eval import frames

        rendered = [(rgb,) for rgb, *_ in frames(args.seed, args.rendered)]
        with_rows = [(rgb, detect_rows(rgb)) for (rgb,) in rendered]
        rows_ms = least_cpu_ms(detect_rows, rendered, args.reps)
        weeds_ms = least_cpu_ms(lambda f, r: detect_weeds(f, rows=r), with_rows, args.reps)
        print(f"rendered frames: detect_rows {rows_ms:6.3f} ms  detect_weeds {weeds_ms:6.3f} ms  "
              f"ratio {weeds_ms / rows_ms:5.2f}  (rows given)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
