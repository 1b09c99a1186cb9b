"""detect_weeds' cost against detect_rows' in the same process, robust to a shared machine: per frame the least
thread CPU time of --reps calls (time.thread_time: time this thread ran, so other processes' load counts little),
averaged over the frames. Two frame sets: the synthetic frames of `agritwin bench perception` (rows only, no
`rows` passed: every row blob is classified, the worst case) and rendered PyBullet frames of the weedy-spray field
(`rows=detect_rows(frame)`, as on board).

    .venv/bin/python benchmarks/weeds_speed.py [--reps 5] [--rendered 6] [--seed 23]

Run it with PYTHONPATH at two checkouts back to back to compare code versions.

The identity check of a speed change: the detections (boxes, areas, classes, order, scores) of 46 cases — the
bench's 8 synthetic frames and 15 rendered frames (field seeds 23, 24, 101, five each), each with and without
`rows=detect_rows(frame)` — written by one checkout and compared with another's (scores within 1e-9):

    PYTHONPATH=/work/main .venv/bin/python benchmarks/weeds_speed.py --dump /tmp/main.json
    PYTHONPATH=$PWD       .venv/bin/python benchmarks/weeds_speed.py --dump /tmp/new.json --compare /tmp/main.json

--frames-cache FILE.npz keeps the rendered frames between runs (rendering is the slow part; main and the new
code then see the very same pixels).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

# Appended, not inserted: PYTHONPATH (the checkout being measured) must win over this file's own checkout.
sys.path.append(str(Path(__file__).resolve().parents[1]))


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


IDENTITY_SEEDS = (23, 24, 101)
IDENTITY_FRAMES_PER_SEED = 5
SCORE_TOLERANCE = 1e-9


def identity_frames(cache: str | None) -> list[np.ndarray]:
    """The bench's 8 synthetic frames and the 15 rendered ones of the identity check."""
    from agritwin.bench.perception import _frames

    if cache and Path(cache).exists():
        with np.load(cache) as z:
            rendered = [z[k] for k in sorted(z.files, key=int)]
    else:
        from split_eval import frames

        rendered = [rgb for s in IDENTITY_SEEDS for rgb, *_ in frames(s, IDENTITY_FRAMES_PER_SEED)]
        if cache:
            np.savez_compressed(cache, **{str(i): f for i, f in enumerate(rendered)})
    return list(_frames(np.random.default_rng(0), 8)) + rendered


def identity_cases(cache: str | None) -> list[list[list]]:
    """Per case (frame × without/with rows) the detections as [x, y, w, h, area, kind, score] lists."""
    from agritwin.perception.rows import detect_rows
    from agritwin.perception.weeds import detect_weeds

    out = []
    for rgb in identity_frames(cache):
        for rows in (None, detect_rows(rgb)):
            out.append([[d.x_px, d.y_px, d.width_px, d.height_px, d.area_px, d.kind, d.score]
                        for d in detect_weeds(rgb, rows=rows)])
    return out


def compare_cases(new: list, ref: list) -> list[str]:
    """What differs between two dumps (empty: identical within the score tolerance)."""
    if len(new) != len(ref):
        return [f"{len(new)} cases against {len(ref)}"]
    diffs = []
    for i, (a, b) in enumerate(zip(new, ref)):
        if [d[:6] for d in a] != [d[:6] for d in b]:
            diffs.append(f"case {i}: detections differ ({len(a)} against {len(b)})")
        elif any(abs(x[6] - y[6]) > SCORE_TOLERANCE for x, y in zip(a, b)):
            diffs.append(f"case {i}: scores differ by more than {SCORE_TOLERANCE}")
    return diffs


def identity(args) -> int:
    import json

    import cv2

    cv2.setNumThreads(1)
    cases = identity_cases(args.frames_cache)
    if args.dump:
        Path(args.dump).write_text(json.dumps(cases))
    print(f"{len(cases)} cases, {sum(len(c) for c in cases)} detections")
    if args.compare:
        diffs = compare_cases(cases, json.loads(Path(args.compare).read_text()))
        print("\n".join(diffs) if diffs else f"identical to {args.compare} (scores within {SCORE_TOLERANCE})")
        return 1 if diffs else 0
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--rendered", type=int, default=6, help="rendered frames (0: none)")
    ap.add_argument("--seed", type=int, default=23, help="field seed of the rendered frames")
    ap.add_argument("--dump", help="identity check: write the 46 cases' detections to this JSON file")
    ap.add_argument("--compare", help="identity check: compare the 46 cases' detections with this dump")
    ap.add_argument("--frames-cache", help=".npz keeping the identity check's rendered frames between runs (timing: "
                    "its first --rendered frames instead of rendering --seed's)")
    args = ap.parse_args()
    if args.dump or args.compare:
        return identity(args)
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
        if args.frames_cache:  # the identity check's rendered frames (seeds 23, 24, 101), the first --rendered
            rendered = [(rgb,) for rgb in identity_frames(args.frames_cache)[8:8 + args.rendered]]
        else:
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
