"""`agritwin run SCENARIO.yaml [--out DIR] [--seed N] [--duration S]`: a headless run with its report."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from agritwin import cli_args


def register(sub) -> None:
    p = sub.add_parser("run", help="run a scenario headless and write metrics, trajectory and report")
    p.add_argument("scenario", type=Path, help="a scenario file, or the name of a shipped one (e.g. quickstart)")
    p.add_argument("--out", type=Path, help="output folder (default runs/<scenario>-<timestamp>/)")
    p.add_argument("--seed", type=cli_args.seed, help="override the scenario's seed")
    p.add_argument("--duration", type=cli_args.positive_float, help="override the scenario's duration (s of simulated time)")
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
    from agritwin.resources import shipped_or_given
    from agritwin.scenario import load_scenario

    scenario, field_spec = load_scenario(shipped_or_given(args.scenario))
    out = args.out or Path("runs") / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    # Before anything runs: a run whose results cannot be written is not started.
    cli_args.check_output_dir(out, what="--out")
    # The simulator loads only now: bad input is told in a second, not after all of PyBullet and perception.
    from agritwin.runner.outputs import TrajectoryStream, summary, write_all, write_interrupted_before_start
    from agritwin.runner.simrun import run_scenario
    from agritwin.runner.stop import stop_signals
    bar = None if args.quiet else ProgressBar()
    client, feed = _mirror_feed(args, scenario) if args.mirror else (None, None)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    stream = TrajectoryStream(out / "trajectory.csv") if scenario.outputs.trajectory else None
    recorder = None
    if args.record is not None:
        from agritwin.recording.mcap_recorder import McapRecorder

        recorder = McapRecorder(args.record)
    observers = [o for o in (feed, stream.observer if stream else None, recorder) if o is not None]

    def observe(t, view) -> None:
        for o in observers:
            o(t, view)

    wall0 = time.perf_counter()
    with stop_signals() as signals:
        result = None
        try:
            result = run_scenario(scenario, field_spec, seed=args.seed, duration_s=args.duration, progress=bar,
                                  observer=observe if observers else None, winding_down=signals.wind_down,
                                  should_stop=signals.should_stop)
        except KeyboardInterrupt:
            pass  # stopped before the run loop began: nothing recorded, said so in metrics.json below
        except Exception as e:
            if not _caused_by_interrupt(e):
                _discard_empty(stream, out, created)
                raise
            # The signal landed in a C extension's callback during set-up, which wrapped it: still a stop.
        except BaseException:
            _discard_empty(stream, out, created)
            raise
        finally:
            if bar is not None:
                bar.close()
            if client is not None:
                client.close()
            if recorder is not None:
                recorder.close()
        with signals.shield():
            if result is None:
                if stream is not None:
                    stream.close()
                metrics = write_interrupted_before_start(
                    out, scenario=scenario.name, seed=scenario.seed if args.seed is None else args.seed,
                    wall_time_s=time.perf_counter() - wall0)
            else:
                metrics = write_all(result, out, trajectory=stream)
    print(summary(metrics, out))
    if recorder is not None:
        size = args.record.stat().st_size
        fleet = f", {recorder.fleet_messages} fleet messages" if recorder.fleet_messages else ""
        print(f"recording: {args.record} ({size / 1e6:.2f} MB, {recorder.images} camera frames{fleet})")
    if client is not None:
        print(f"mirror: {client.sent} messages sent, {client.dropped} dropped" +
              (f" ({client.error})" if client.error else ""))
    if metrics["sim"]["interrupted"]:
        return signals.exit_status or 130
    return 0


def _mirror_feed(args, scenario):
    """The robots' link to the mirror and the run's observer that feeds it."""
    import os

    from agritwin.commands.mirror import TOKEN_ENV
    from agritwin.fleet.mirror.client import MirrorClient
    from agritwin.fleet.mirror.run_feed import RunFeed

    token = args.token or os.environ.get(TOKEN_ENV, "")
    client = MirrorClient(args.mirror, token=token, robot_ids=[r.id for r in scenario.robots])
    return client, RunFeed(client)


def _caused_by_interrupt(exc: BaseException) -> bool:
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _discard_empty(stream, out: Path, created: bool) -> None:
    """A run that failed leaves no empty trajectory and no empty output folder it created itself behind."""
    if stream is not None:
        stream.close()
        if stream.rows == 0:
            stream.path.unlink(missing_ok=True)
    if created and not any(out.iterdir()):
        out.rmdir()
