"""`agritwin central FIELD.yaml --robots N [--token T] [--port P]`: the fleet's central unit on a WebSocket, for
robots in other processes or on other machines (`agritwin robot`); see docs/fleet.md, "Over the network"."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from agritwin.errors import AgritwinError
from agritwin import cli_args
from agritwin.atomic import write_text_atomic

TOKEN_ENV = "AGRITWIN_FLEET_TOKEN"


def register(sub) -> None:
    p = sub.add_parser("central", help="serve the fleet's central unit for robots over the network")
    p.add_argument("field", type=Path, help="a field file (e.g. assets/fields/demo-6rows.yaml)")
    p.add_argument("--robots", type=cli_args.count, default=1, help="number of robots, r1 … rN (default 1)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default: loopback only)")
    p.add_argument("--port", type=cli_args.tcp_port, default=8770, help="port (default 8770; 0: any free port)")
    p.add_argument("--token", help=f"the robots' token (default: ${TOKEN_ENV}, else a new random one, printed)")
    p.add_argument("--speed", type=cli_args.positive_float, default=0.5, help="the robots' working speed, m/s (default 0.5)")
    p.add_argument("--lost-after", type=cli_args.positive_float, default=60.0, help="a robot silent this long is lost, s (default 60)")
    p.add_argument("--release-ahead", type=cli_args.non_negative_int, default=0,
                   help="rows released in advance to each robot, for robots that work them offline (`agritwin "
                        "robot --offline-policy continue_released`); a released row goes to another robot only "
                        "after its release horizon, 120 s (default 0)")
    p.add_argument("--timeout", type=cli_args.positive_float, default=3600.0, help="give up after this long, s (default 3600)")
    p.add_argument("--out", type=Path, help="write the fleet metrics here (JSON)")
    p.set_defaults(func=run)


def run(args) -> int:
    from agritwin.fleet.central import CentralParams, CentralUnit, rows_from_plan
    from agritwin.fleet.fleet_metrics import fleet_metrics
    from agritwin.fleet.net_run import serve_central
    from agritwin.fleet.plan import plan_dict, plan_field
    from agritwin.fleet.ws_transport import LOOPBACK_HOSTS, WebSocketServer, WsParams, resolve_token, weak_token_warning
    from agritwin.scenario import load_field_spec, resolve_field_path

    if args.robots < 1:
        raise AgritwinError(f"--robots: at least one robot is needed, got {args.robots}")
    if not (args.speed > 0 and args.timeout > 0):
        raise AgritwinError("--speed and --timeout must be > 0")
    if not 0 <= args.port <= 65535:
        raise AgritwinError(f"--port: expected 0…65535, got {args.port}")
    if args.release_ahead < 0:
        raise AgritwinError(f"--release-ahead: must be >= 0, got {args.release_ahead}")
    if args.out is not None:
        cli_args.check_output_file(args.out, what="--out")
    token, token_made = resolve_token(args.token, TOKEN_ENV)
    if not token_made and weak_token_warning(token):
        print(weak_token_warning(token), file=sys.stderr, flush=True)
    spec = load_field_spec(resolve_field_path(str(args.field)))
    assignments = rows_from_plan(plan_dict(plan_field(spec, robots=args.robots)))
    params = CentralParams(lost_after_s=args.lost_after, stale_after_s=min(5.0, args.lost_after / 2),
                           release_ahead_rows=args.release_ahead)
    central = CentralUnit(assignments, speed_mps=args.speed, headland_width_m=spec.headland_width_m, params=params)
    try:
        server = WebSocketServer(token=token, robot_ids=sorted(assignments), params=WsParams(args.host, args.port))
    except OSError as exc:
        raise AgritwinError(f"--host/--port: cannot listen on {args.host}:{args.port} "
                            f"({exc.strerror or exc or type(exc).__name__})") from None
    print(f"central unit: {server.url} for robots {', '.join(sorted(assignments))}, "
          f"{len(central.rows)} rows", flush=True)
    if token_made:
        print(f"token: {token}", flush=True)
    if args.host not in LOOPBACK_HOSTS:
        print("agritwin: warning: listening beyond loopback with plain ws:// (the token travels in clear)",
              file=sys.stderr, flush=True)

    def on_event(e) -> None:
        row = f" row {e.row_id}" if e.row_id is not None else ""
        print(f"  {e.robot_id}: {e.kind}{row} {e.detail}", flush=True)

    from agritwin.runner.stop import stop_signals

    # Ctrl-C (any number of times) or SIGTERM: what the central unit has recorded is still reported and written.
    with stop_signals() as signals:
        try:
            done = serve_central(central, server, timeout_s=args.timeout, on_event=on_event)
        except KeyboardInterrupt:
            done = False
        with signals.shield():
            server.close()
            metrics = fleet_metrics(central, transport_rejected=server.rejected)
            metrics["rejected_auth"] = server.rejected_auth
            metrics["interrupted"] = signals.stopped
            rows, msgs = metrics["rows"], metrics["messages"]
            print(f"rows {rows['completed']}/{rows['total']} done, {rows['covered_twice']} covered twice, "
                  f"{rows['reassigned']} reassigned; messages {msgs['delivered']}/{msgs['sent']} delivered, "
                  f"{msgs['lost']} lost; {metrics['rejected']} refused, {server.rejected_auth} refused at the "
                  "handshake", flush=True)
            if args.out:
                write_text_atomic(args.out, json.dumps(metrics, indent=2, sort_keys=True) + "\n")
    if signals.stopped:
        print("agritwin: interrupted", file=sys.stderr)
        return signals.exit_status
    return 0 if done else 1
