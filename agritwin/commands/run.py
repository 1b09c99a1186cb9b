"""`agritwin run SCENARIO.yaml [--out DIR] [--seed N] [--duration S]`: a headless run with its report."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from agritwin.errors import ScenarioError


def register(sub) -> None:
    p = sub.add_parser("run", help="run a scenario headless and write metrics, trajectory and report")
    p.add_argument("scenario", type=Path, help="a scenario file, or the name of a shipped one (e.g. quickstart)")
    p.add_argument("--out", type=Path, help="output folder (default runs/<scenario>-<timestamp>/)")
    p.add_argument("--seed", type=int, help="override the scenario's seed")
    p.add_argument("--duration", type=float, help="override the scenario's duration (s of simulated time)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--mirror", metavar="URL", help="stream the robots to a mirror (agritwin mirror), e.g. "
                                                 "http://127.0.0.1:8765")
    p.add_argument("--token", help="the mirror's token (default: $AGRITWIN_MIRROR_TOKEN)")
    p.add_argument("--record", type=Path, metavar="FILE.mcap",
                   help="record frames, poses, commands, tf and markers as MCAP (ROS 2 encoding; docs/research.md)")
    p.set_defaults(func=run)


class ProgressBar:
    WIDTH = 30

    def __init__(self, stream=sys.stderr) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self._last = -1.0

    def __call__(self, t: float, total: float, wall: float) -> None:
        frac = min(t / total, 1.0) if total > 0 else 1.0
        step = 0.002 if self.tty else 0.1
        if frac - self._last < step:
            return
        self._last = frac
        bar = "#" * int(frac * self.WIDTH)
        rtf = t / wall if wall > 0 else 0.0
        line = f"[{bar:<{self.WIDTH}}] {t:6.1f}/{total:.1f} s simulated, {rtf:4.2f}x real time"
        self.stream.write(("\r" + line) if self.tty else (line + "\n"))
        self.stream.flush()

    def close(self) -> None:
        if self.tty and self._last >= 0:
            self.stream.write("\n")


def run(args) -> int:
    from agritwin.runner.outputs import summary, write_all
    from agritwin.runner.simrun import run_scenario
    from agritwin.resources import shipped_or_given
    from agritwin.scenario import load_scenario

    scenario, field_spec = load_scenario(shipped_or_given(args.scenario))
    if args.duration is not None and args.duration <= 0:
        raise ScenarioError(f"--duration: must be > 0, got {args.duration}")
    out = args.out or Path("runs") / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    bar = None if args.quiet else ProgressBar()
    client, feed = _mirror_feed(args, scenario) if args.mirror else (None, None)
    recorder = None
    if args.record is not None:
        from agritwin.recording.mcap_recorder import McapRecorder

        recorder = McapRecorder(args.record)
    observers = [o for o in (feed, recorder) if o is not None]
    try:
        result = run_scenario(scenario, field_spec, seed=args.seed, duration_s=args.duration, progress=bar,
                              observer=_fan_out(observers) if observers else None)
    finally:
        if bar is not None:
            bar.close()
        if client is not None:
            client.close()
        if recorder is not None:
            recorder.close()
    metrics = write_all(result, out)
    print(summary(metrics, out))
    if recorder is not None:
        size = args.record.stat().st_size
        print(f"recording: {args.record} ({size / 1e6:.2f} MB, {recorder.images} camera frames)")
    if client is not None:
        print(f"mirror: {client.sent} messages sent, {client.dropped} dropped" +
              (f" ({client.error})" if client.error else ""))
    return 130 if result.interrupted else 0


def _fan_out(observers):
    if len(observers) == 1:
        return observers[0]

    def observe(t, view):
        for o in observers:
            o(t, view)
    return observe


def _mirror_feed(args, scenario):
    """The robots' link to the mirror and the run's observer that feeds it."""
    import os

    from agritwin.commands.mirror import TOKEN_ENV
    from agritwin.fleet.mirror.client import MirrorClient
    from agritwin.fleet.mirror.run_feed import RunFeed

    token = args.token or os.environ.get(TOKEN_ENV, "")
    client = MirrorClient(args.mirror, token=token, robot_ids=[r.id for r in scenario.robots])
    return client, RunFeed(client)
