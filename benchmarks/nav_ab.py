"""CPU time per frame of the row detector in two checkouts, interleaved (ratios that survive a shared machine).

Usage: .venv/bin/python benchmarks/nav_ab.py BASE_CHECKOUT [--unit grid|field|guidance] [--rounds 20] [--batch 16]
       [--photos ../shared/datasets/crdld-shared/image]
BASE_CHECKOUT: another checkout of the repository (e.g. `git worktree add --detach /tmp/base main`); this file's
checkout is the other side. Each side runs in its own long-lived process (its own `agritwin` on PYTHONPATH), and
the two take turns, a batch of frames at a time, so load drifts hit both alike. Frames: the perception bench's 8
synthetic 400×300 frames, and with --photos the first 16 photos of that folder shrunk to 400×300. Units: grid =
`detect_rows(f)` (`RowParams()`), field = `detect_rows(f, FIELD_PARAMS)`, guidance = `row_guidance(detect_rows(f))`
with the bench's camera. One OpenCV thread; `time.thread_time` around each call; the median over all calls.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MAX_PHOTOS = 16


def _worker(unit: str, photos: str | None) -> int:
    """Run inside one checkout: read a frame count per line from stdin, answer with that many call times."""
    import cv2
    import numpy as np

    from agritwin.bench.perception import FRAME_HEIGHT_PX, FRAME_WIDTH_PX, _frames
    from agritwin.perception import rows

    cv2.setNumThreads(1)
    frames = _frames(np.random.default_rng(0), 8)
    for path in sorted(Path(photos).glob("*.jpg"))[:MAX_PHOTOS] if photos else []:
        frames.append(cv2.resize(cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB),
                                 (FRAME_WIDTH_PX, FRAME_HEIGHT_PX), interpolation=cv2.INTER_AREA))
    if unit == "guidance":
        from agritwin.camera_model import CameraModel
        from agritwin.perception.guidance import row_guidance

        camera = CameraModel(width_px=FRAME_WIDTH_PX, height_px=FRAME_HEIGHT_PX)

        def fn(f):
            return row_guidance(rows.detect_rows(f), camera)
    else:
        params = rows.RowParams() if unit == "grid" else rows.FIELD_PARAMS

        def fn(f):
            return rows.detect_rows(f, params)
    for f in frames:  # warm-up: kernels loaded or compiled, caches filled
        fn(f)
    print("ready", flush=True)
    i = 0
    for line in sys.stdin:
        times = []
        for _ in range(int(line)):
            t0 = time.thread_time()
            fn(frames[i % len(frames)])
            times.append(time.thread_time() - t0)
            i += 1
        print(" ".join(f"{t:.6g}" for t in times), flush=True)
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", type=Path, nargs="?", help="the other checkout (its agritwin/ is timed as 'base')")
    parser.add_argument("--unit", choices=("grid", "field", "guidance"), default="grid")
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--photos", type=Path, default=None)
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        return _worker(args.unit, str(args.photos) if args.photos else None)
    if args.base is None or not (args.base / "agritwin" / "perception" / "rows.py").is_file():
        print(f"nav_ab: {args.base} is not a checkout of the repository", file=sys.stderr)
        return 2
    if args.photos is not None and not args.photos.is_dir():
        print(f"nav_ab: no photo folder {args.photos}", file=sys.stderr)
        return 2
    if args.rounds < 1 or args.batch < 1:
        print("nav_ab: --rounds and --batch must be at least 1", file=sys.stderr)
        return 2
    import numpy as np

    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", "--unit", args.unit]
    if args.photos is not None:
        cmd += ["--photos", str(args.photos.resolve())]
    sides = {"base": args.base.resolve(), "new": REPO}
    procs = {name: subprocess.Popen(cmd, env=dict(os.environ, PYTHONPATH=str(path)), stdin=subprocess.PIPE,
                                    stdout=subprocess.PIPE, text=True) for name, path in sides.items()}
    times: dict[str, list[float]] = {name: [] for name in procs}
    try:
        for name, proc in procs.items():
            if proc.stdout.readline().strip() != "ready":
                print(f"nav_ab: the {name} side ({sides[name]}) did not start", file=sys.stderr)
                return 2
        for _ in range(args.rounds):
            for name, proc in procs.items():
                proc.stdin.write(f"{args.batch}\n")
                proc.stdin.flush()
                times[name] += [float(v) for v in proc.stdout.readline().split()]
    finally:
        for proc in procs.values():
            proc.stdin.close()
            proc.wait()
    base, new = (float(np.median(times[n])) for n in ("base", "new"))
    print(f"{args.unit}: base {1e3 * base:.3f} ms, new {1e3 * new:.3f} ms a frame (median of {len(times['new'])} "
          f"calls each), new / base {new / base:.3f}; load average {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
