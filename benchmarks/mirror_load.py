"""Load on the mirror over loopback: many robots streaming telemetry, many browsers watching, no message lost?

Usage: .venv/bin/python benchmarks/mirror_load.py [--robots 50] [--rate-hz 10] [--browsers 20] [--duration 60]

Three processes, as on a farm the server, the robots and the farmers' browsers are different machines:
- the server: `agritwin mirror --port 0 --field assets/fields/demo-6rows.yaml --no-twin` (the real command);
- the robots: one `MirrorClient` (the client `agritwin run --mirror` uses) with --robots connections, fed from a
  thread at --rate-hz per robot (phases spread over the period), each Telemetry stamped with the wall clock;
- the browsers: --browsers WebSocket clients of `/ws` in one asyncio loop, taking every batch apart.
Every browser connects (and has its snapshot) before the robots start. A message is lost for a browser when a
(robot, seq) the robots sent never arrives there; the delay is the browser's receive time minus the message's
stamp (robot queue + network + server + batching + browser decode). Prints sent / received / lost and the delay
percentiles over every (browser, message) pair, and the server's own counters.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing as mp
import os
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agritwin.fleet.messages import Telemetry  # noqa: E402
from agritwin.fleet.mirror.client import ClientParams, MirrorClient  # noqa: E402

TOKEN = "bench-token"
FIELD = "assets/fields/demo-6rows.yaml"
ROWS = 6
ROW_SPACING_M = 0.75
ROW_LENGTH_M = 20.0
SPEED_MPS = 0.5
START_TIMEOUT_S = 60.0
DRAIN_S = 2.0  # after the robots stop, for the last batches to arrive
PERCENTILES = (50, 90, 99, 99.9)


def start_server() -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "agritwin.cli", "mirror", "--port", "0", "--token", TOKEN,
                             "--field", FIELD, "--no-twin"], stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if "http://" not in line:
        proc.kill()
        raise SystemExit(f"the mirror did not start: {line!r}")
    url = line.split("open ", 1)[1].split("/?token", 1)[0]
    return proc, url


def browsers_main(url: str, n: int, conn) -> None:
    """In its own process: n browsers; reports (received (robot, seq) pairs per browser, delays) when told to."""
    from websockets.asyncio.client import connect

    ws_url = url.replace("http://", "ws://") + f"/ws?token={TOKEN}"

    async def browser(seen: set, delays: list, ready: asyncio.Event, stop: asyncio.Event, stats: dict):
        async with connect(ws_url, max_size=None, compression=None) as ws:
            await ws.recv()  # the snapshot
            ready.set()
            while not stop.is_set():
                try:
                    raw = await asyncio.wait_for(ws.recv(), 0.5)
                except asyncio.TimeoutError:
                    continue
                now = time.time()
                batch = json.loads(raw)
                stats["batches"] += 1
                for rid, seq, stamp in batch["messages"]:
                    if (rid, seq) in seen:
                        stats["duplicates"] += 1
                    seen.add((rid, seq))
                    if stamp > 0:  # a hello carries no wall-clock stamp
                        delays.append(now - stamp)

    async def main():
        seen = [set() for _ in range(n)]
        delays = [[] for _ in range(n)]
        stats = [{"batches": 0, "duplicates": 0} for _ in range(n)]
        readies = [asyncio.Event() for _ in range(n)]
        stop = asyncio.Event()
        tasks = [asyncio.create_task(browser(s, d, r, stop, st)) for s, d, r, st in zip(seen, delays, readies, stats)]
        for r in readies:
            await r.wait()
        conn.send("ready")
        await asyncio.get_running_loop().run_in_executor(None, conn.recv)  # "stop"
        stop.set()
        await asyncio.gather(*tasks)
        conn.send(([sorted(s) for s in seen], [np.asarray(d) for d in delays], stats))

    asyncio.run(main())


def feed_robots(client: MirrorClient, robots: list[str], rate_hz: float, duration_s: float) -> int:
    """Send each robot's telemetry at rate_hz for duration_s, phases spread over the period. Returns sends."""
    period = 1.0 / rate_hz
    start = time.monotonic() + period
    sent = 0
    ticks = int(duration_s * rate_hz)
    for k in range(ticks):
        for i, rid in enumerate(robots):
            due = start + k * period + i * period / len(robots)
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            row = i % ROWS
            along = (k * period * SPEED_MPS) % ROW_LENGTH_M
            client.send(Telemetry(robot_id=rid, seq=0, stamp_s=time.time(), x_m=along, y_m=row * ROW_SPACING_M,
                                  heading_rad=0.0, row_id=row, progress_pct=100.0 * along / ROW_LENGTH_M, mode="row",
                                  tank_broad_l=10.0, tank_narrow_l=10.0, battery_pct=100.0, completed_rows=(),
                                  spray_events=()))
            sent += 1
    return sent


def _cpu_seconds(pid: int) -> float:
    """user + system CPU time of a process so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--rate-hz", type=float, default=10.0)
    ap.add_argument("--browsers", type=int, default=20)
    ap.add_argument("--duration", type=float, default=60.0, help="seconds of streaming")
    args = ap.parse_args()

    server, url = start_server()
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe()
    watchers = ctx.Process(target=browsers_main, args=(url, args.browsers, child), daemon=True)
    watchers.start()
    client = None
    try:
        if not parent.poll(START_TIMEOUT_S) or parent.recv() != "ready":
            raise SystemExit("the browsers did not connect")
        robots = [f"robot{i:02d}" for i in range(args.robots)]
        client = MirrorClient(url, token=TOKEN, robot_ids=robots, params=ClientParams(queue_messages=10_000))
        deadline = time.monotonic() + START_TIMEOUT_S
        while len(client.connected()) < len(robots):
            if time.monotonic() > deadline:
                raise SystemExit(f"only {len(client.connected())} robots connected")
            time.sleep(0.05)
        wall0 = time.monotonic()
        fed = feed_robots(client, robots, args.rate_hz, args.duration)
        wall = time.monotonic() - wall0
        client.close()
        expected = {(rid, seq) for rid in robots for seq in range(client.numbered(rid))}
        time.sleep(DRAIN_S)
        with urllib.request.urlopen(f"{url}/api/state?token={TOKEN}", timeout=10) as resp:
            counters = json.load(resp)["server"]
        server_cpu_s = _cpu_seconds(server.pid)
        parent.send("stop")
        seen, delays, stats = parent.recv()
    finally:
        if client is not None:
            client.close()
        server.terminate()
        server_out = server.communicate(timeout=30)[0]
        watchers.join(10)
    lost = [len(expected - set(map(tuple, s))) for s in seen]
    all_delays_ms = np.concatenate(delays) * 1000.0
    print(f"mirror load: {args.robots} robots at {args.rate_hz:g} Hz, {args.browsers} browsers, "
          f"{args.duration:g} s (loopback, 3 processes; fed for {wall:.1f} s wall)")
    print(f"robot messages: {fed} telemetry fed, {len(expected)} sent incl. hellos, {client.dropped} dropped by "
          f"the client; server accepted {counters['telemetry_accepted']} telemetry")
    print(f"browsers: {sum(len(s) for s in seen)} (robot, seq) received over {sum(st['batches'] for st in stats)} "
          f"batches; lost {sum(lost)} (worst browser {max(lost)}), duplicates "
          f"{sum(st['duplicates'] for st in stats)}, browsers dropped by the server {counters['browsers_dropped']}")
    pct = np.percentile(all_delays_ms, PERCENTILES)
    print("delay robot -> browser ms: " + ", ".join(f"p{p:g} {v:.1f}" for p, v in zip(PERCENTILES, pct)) +
          f", max {all_delays_ms.max():.1f}, mean {all_delays_ms.mean():.1f} over {len(all_delays_ms)} deliveries")
    print(f"server: {server_cpu_s:.1f} s of CPU in total ({100 * server_cpu_s / (wall + DRAIN_S):.0f} % of one core "
          f"while streaming); rejected auth {counters['rejected_auth']}, rejected messages "
          f"{counters['rejected_messages']}; " + server_out.strip().splitlines()[-1])
    ok = sum(lost) == 0 and pct[PERCENTILES.index(99)] < 100.0
    print("target (no loss, p99 < 100 ms): " + ("met" if ok else "NOT met"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
