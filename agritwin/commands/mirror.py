"""`agritwin mirror [--host H] [--port P] [--token T] [--field F | --scenario S] [--replay TRAJ.csv]`: the
farmer's live web page of the field and its robots (see docs/mirror.md)."""

from __future__ import annotations

import math
import signal
import sys
import time
from pathlib import Path

from agritwin.errors import AgritwinError
from agritwin import cli_args

TOKEN_ENV = "AGRITWIN_MIRROR_TOKEN"
IDLE_SLEEP_S = 0.5  # the main thread only waits for Ctrl-C; the server runs in its own thread
DEFAULT_SEED = 0  # a --field without --seed: the field's plants as a run with seed 0 has them


def register(sub) -> None:
    p = sub.add_parser("mirror", help="serve the live web page of the field and its robots")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default: loopback only)")
    p.add_argument("--port", type=cli_args.tcp_port, default=8765, help="port (default 8765; 0: any free port)")
    p.add_argument("--token", help=f"access token for robots and browsers (default: ${TOKEN_ENV}, else a new "
                                   "random one, printed)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--field", type=Path, help="the field file (assets/fields/*.yaml)")
    where.add_argument("--scenario", type=Path, help="take the field, seed, lighting and camera from a scenario")
    p.add_argument("--seed", type=cli_args.seed, help="the field's seed (default: the scenario's, else 0)")
    p.add_argument("--replay", type=Path, metavar="TRAJECTORY_CSV",
                   help="play a recorded run (runs/…/trajectory.csv) into the page")
    p.add_argument("--replay-speed", type=cli_args.positive_float, default=1.0, help="replay at this many times its pace (default 1)")
    p.add_argument("--no-twin", action="store_true", help="no twin camera view (never loads PyBullet)")
    p.set_defaults(func=run)


def _field(args):
    """(FieldModel, LightingSpec, CameraModel) or None."""
    from agritwin.fleet.mirror.field_layout import run_field
    from agritwin.scenario import CameraSpec, load_field_spec, load_scenario, resolve_field_path
    from agritwin.sim.lighting import LightingSpec

    if args.scenario is not None:
        scenario, spec = load_scenario(args.scenario)
        seed = scenario.seed if args.seed is None else args.seed
        return run_field(spec, seed), scenario.lighting, scenario.camera.model()
    if args.field is not None:
        spec = load_field_spec(resolve_field_path(str(args.field)))
        return run_field(spec, DEFAULT_SEED if args.seed is None else args.seed), LightingSpec(), CameraSpec().model()
    return None


def run(args) -> int:
    from agritwin.fleet.mirror.field_layout import layout_of
    from agritwin.fleet.mirror.server import MirrorServer, ServerParams
    from agritwin.fleet.mirror.state import MirrorState
    from agritwin.fleet.ws_transport import LOOPBACK_HOSTS, resolve_token, weak_token_warning

    if not (math.isfinite(args.replay_speed) and args.replay_speed > 0):
        raise AgritwinError(f"--replay-speed: must be a number > 0, got {args.replay_speed}")
    if args.seed is not None and args.seed < 0:
        raise AgritwinError(f"--seed: must be >= 0, got {args.seed}")
    token, token_made = resolve_token(args.token, TOKEN_ENV)
    if not token_made and weak_token_warning(token):
        print(weak_token_warning(token), file=sys.stderr, flush=True)
    world = _field(args)
    timeline = None
    if args.replay is not None:
        from agritwin.fleet.mirror.replay import read_metrics_beside, read_trajectory, replay_messages

        if world is None:
            raise AgritwinError("--replay: needs the run's field: give --scenario (or --field and --seed)")
        timeline = replay_messages(read_trajectory(args.replay), layout_of(world[0]),
                                   metrics=read_metrics_beside(args.replay))
    twin = None
    if world is not None and not args.no_twin:
        from agritwin.fleet.mirror.twin import TwinCamera

        twin = TwinCamera(*world)
    state = MirrorState(layout_of(world[0]) if world is not None else None)
    server = MirrorServer(state, token=token, params=ServerParams(host=args.host, port=args.port), twin=twin)
    server.start()
    host = args.host if ":" not in args.host else f"[{args.host}]"
    base = f"http://{host}:{server.port}"
    # A token the user chose is theirs to know; printing it would put it in logs and terminal scroll-back.
    shown = token if token_made else "TOKEN"
    print(f"mirror: open {base}/?token={shown} in a browser", flush=True)
    print(f"robots: agritwin run SCENARIO.yaml --mirror {base} --token {shown}", flush=True)
    if token_made:
        print(f"token: {token} (generated; give --token or ${TOKEN_ENV} to choose one)", flush=True)
    if args.host not in LOOPBACK_HOSTS:
        print(f"agritwin: warning: listening on {args.host}: anyone who can reach it and has the token sees the "
              "field (the link is not encrypted)", file=sys.stderr, flush=True)
    if timeline is not None:
        server.start_replay(timeline, speed=args.replay_speed, name=args.replay.name)
        print(f"replay: {args.replay} ({timeline[-1][0] - timeline[0][0]:.1f} s at {args.replay_speed:g}x)",
              flush=True)
    signal.signal(signal.SIGTERM, _interrupt)  # a service manager's stop is a Ctrl-C
    try:
        while True:
            time.sleep(IDLE_SLEEP_S)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
    print(f"mirror: stopped; {server.rejected_auth} client(s) refused for their token, "
          f"{server.rejected_messages} message(s) refused", flush=True)
    return 0


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt
