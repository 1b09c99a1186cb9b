"""`agritwin robot URL --id r1 [--token T]`: a kinematic stand-in robot that joins a central unit served by
`agritwin central` over the network and works the rows it is given (see docs/fleet.md, "Over the network")."""

from __future__ import annotations

import os

from agritwin.commands.central import TOKEN_ENV
from agritwin.errors import AgritwinError


def register(sub) -> None:
    p = sub.add_parser("robot", help="a kinematic robot that joins a central unit over the network")
    p.add_argument("url", help="the central unit's address, as `agritwin central` prints it (ws://HOST:PORT/)")
    p.add_argument("--id", required=True, help="the robot's id (r1 … rN)")
    p.add_argument("--token", help=f"the central unit's token (default: ${TOKEN_ENV})")
    p.add_argument("--speed", type=float, default=0.5, help="working speed, m/s (default 0.5)")
    p.add_argument("--turn-s", type=float, default=10.0, help="time a headland turn takes, s (default 10)")
    p.add_argument("--timeout", type=float, default=3600.0, help="give up after this long, s (default 3600)")
    p.set_defaults(func=run)


def run(args) -> int:
    from agritwin.fleet.net_run import NetRunParams, make_robot, run_robot
    from agritwin.fleet.robot_link import RobotLinkAgent
    from agritwin.fleet.ws_transport import RobotSocketLink, WebSocketClient

    token = args.token or os.environ.get(TOKEN_ENV)
    if not token:
        raise AgritwinError(f"--token: the central unit's token is needed (or set {TOKEN_ENV})")
    if not args.url.startswith(("ws://", "wss://")):
        raise AgritwinError(f"url: expected ws://HOST:PORT/, got {args.url!r}")
    if not (args.speed > 0 and args.turn_s >= 0 and args.timeout > 0):
        raise AgritwinError("--speed and --timeout must be > 0, --turn-s >= 0")
    params = NetRunParams()
    agent = RobotLinkAgent(args.id)
    client = WebSocketClient(args.url, token=token)
    try:
        if client.wait_connected(params.linger_s + 5.0) and client.error is not None:
            raise AgritwinError(f"{args.url}: {client.error} (a wrong token?)")
        robot = make_robot(agent, RobotSocketLink(agent, client), speed_mps=args.speed, turn_s=args.turn_s,
                           step_s=params.step_s)

        def on_decision(d) -> None:
            if d.action == "start":
                print(f"{args.id}: start row {d.row_id} ({d.reason})", flush=True)
            elif d.action == "done":
                print(f"{args.id}: no rows left", flush=True)
            elif d.reason:
                print(f"{args.id}: hold ({d.reason})", flush=True)

        done = run_robot(robot, timeout_s=args.timeout, params=params, on_decision=on_decision)
        if client.error is not None:
            raise AgritwinError(f"{args.url}: {client.error}")
    finally:
        client.close()
    print(f"{args.id}: {len(agent.completed)} rows done ({', '.join(map(str, agent.completed)) or 'none'}), "
          f"{client.connections} connection(s), {client.rejected} messages refused", flush=True)
    return 0 if done else 1
