"""What handing a 400×300 frame from a render worker to the main process costs: pickled through a pipe (before
i16f) or written into a shared-memory buffer and copied out (render_pool's way), alternated frame by frame; CPU of
both sides (the sender is a child process, measured by its own process time).

    PYTHONPATH=$PWD python benchmarks/frame_ipc.py [--frames 400]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import tempfile
import time

import numpy as np

SHAPE = (300, 400, 3)


def _sender(conn, path: str, frames: int) -> None:
    buf = np.memmap(path, dtype=np.uint8, mode="r+", shape=SHAPE)
    rng = np.random.default_rng(0)
    frame = rng.integers(0, 256, SHAPE, dtype=np.uint8)
    cpu = {"pipe": 0.0, "shm": 0.0}
    for _ in range(frames):
        for way in ("pipe", "shm"):
            conn.recv()
            c0 = time.process_time()
            if way == "pipe":
                conn.send(("r1", frame))
            else:
                buf[:] = frame
                conn.send("r1")
            cpu[way] += time.process_time() - c0
    conn.send(cpu)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=400)
    args = ap.parse_args()
    d = tempfile.mkdtemp(dir="/dev/shm" if os.path.isdir("/dev/shm") else None)
    path = os.path.join(d, "f.rgb")
    buf = np.memmap(path, dtype=np.uint8, mode="w+", shape=SHAPE)
    parent, child = mp.get_context("spawn").Pipe()
    proc = mp.get_context("spawn").Process(target=_sender, args=(child, path, args.frames))
    proc.start()
    cpu = {"pipe": 0.0, "shm": 0.0}
    try:
        for _ in range(args.frames):
            for way in ("pipe", "shm"):
                parent.send(None)
                c0 = time.process_time()
                msg = parent.recv()
                frame = msg[1] if way == "pipe" else np.array(buf)
                cpu[way] += time.process_time() - c0
                assert frame.shape == SHAPE
        sent = parent.recv()
    finally:
        proc.join(timeout=10)
        os.unlink(path)
        os.rmdir(d)
    for way in ("pipe", "shm"):
        print(f"{way}: receiver {1e3 * cpu[way] / args.frames:.3f} ms, sender {1e3 * sent[way] / args.frames:.3f} ms a frame")
    print(f"both sides, shm / pipe: {(cpu['shm'] + sent['shm']) / (cpu['pipe'] + sent['pipe']):.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
