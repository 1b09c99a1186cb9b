"""`agritwin robot URL --id r1 [--token T]`: a kinematic stand-in robot that joins a central unit served by
`agritwin central` over the network and works the rows it is given (see docs/fleet.md, "Over the network")."""

from __future__ import annotations

import os

from agritwin.commands.central import TOKEN_ENV
from agritwin.errors import AgritwinError
from agritwin import cli_args


def register(sub) -> None:
    p = sub.add_parser("robot", help="a kinematic robot that joins a central unit over the network")
    p.add_argument("url", help="the central unit's address, as `agritwin central` prints it (ws://HOST:PORT/)")
    p.add_argument("--id", required=True, help="the robot's id (r1 … rN)")
    p.add_argument("--token", help=f"the central unit's token (default: ${TOKEN_ENV})")
    p.add_argument("--speed", type=cli_args.positive_float, default=0.5, help="working speed, m/s (default 0.5)")
    p.add_argument("--turn-s", type=cli_args.non_negative_float, default=10.0, help="time a headland turn takes, s (default 10)")
    p.add_argument("--timeout", type=cli_args.positive_float, default=3600.0, help="give up after this long, s (default 3600)")
    p.add_argument("--offline-policy", choices=("hold", "continue_released"), default="hold",
                   help="with the link down: hold at the headland, or go on with rows released in advance")
    p.add_argument("--join-timeout", type=cli_args.positive_float, default=15.0,
                   help="stop with an error when no connection or no mission comes in this long, s (default 15)")
    p.set_defaults(func=run)


def _check_url(url: str) -> None:
    from websockets.exceptions import InvalidURI
    from websockets.uri import parse_uri

    try:
        parse_uri(url)
    except (InvalidURI, ValueError) as exc:
        raise AgritwinError(f"url: expected ws://HOST:PORT/, got {url!r} ({exc})") from None


def run(args) -> int:
    from agritwin.fleet.net_run import NetRunParams, make_robot, run_robot
    from agritwin.fleet.robot_link import RobotLinkAgent, RobotLinkParams
    from agritwin.fleet.ws_transport import RobotSocketLink, WebSocketClient

    token = args.token or os.environ.get(TOKEN_ENV)
    if not token:
        raise AgritwinError(f"--token: the central unit's token is needed (or set {TOKEN_ENV})")
    _check_url(args.url)
    if not (args.speed > 0 and args.turn_s >= 0 and args.timeout > 0 and args.join_timeout > 0):
        raise AgritwinError("--speed, --timeout and --join-timeout must be > 0, --turn-s >= 0")
    params = NetRunParams(join_timeout_s=args.join_timeout)
    agent = RobotLinkAgent(args.id, params=RobotLinkParams(offline_policy=args.offline_policy))
    client = WebSocketClient(args.url, token=token)
    try:
        robot = make_robot(agent, RobotSocketLink(agent, client), speed_mps=args.speed, turn_s=args.turn_s,
                           step_s=params.step_s)

        def on_decision(d) -> None:
            if d.action == "start":
                print(f"{args.id}: start row {d.row_id} ({d.reason})", flush=True)
            elif d.action == "done":
                print(f"{args.id}: no rows left", flush=True)
            elif d.reason:
                print(f"{args.id}: hold ({d.reason})", flush=True)

        try:
            done = run_robot(robot, client, timeout_s=args.timeout, params=params, on_decision=on_decision)
        except AgritwinError as exc:
            hint = " (a wrong token?)" if str(exc).endswith("HTTP 401") else ""
            raise AgritwinError(f"{args.url}: {exc}{hint}") from None
    finally:
        client.close()
    print(f"{args.id}: {len(agent.completed)} rows done ({', '.join(map(str, agent.completed)) or 'none'}), "
          f"{client.connections} connection(s), {client.rejected} messages refused, "
          f"{client.held_back} held back for a new connection's Hello", flush=True)
    return 0 if done else 1
