"""`agritwin render SCENARIO --robot ID --out frame.png`: one camera frame from a robot's start pose."""

from __future__ import annotations

from pathlib import Path

import cv2

from agritwin.errors import ScenarioError
from agritwin import cli_args
from agritwin.atomic import write_image_atomic


def register(sub) -> None:
    p = sub.add_parser("render", help="write one camera frame of a robot in a scenario")
    p.add_argument("scenario", type=Path)
    p.add_argument("--robot", help="robot id (default: the first robot)")
    p.add_argument("--out", type=Path, default=Path("frame.png"))
    p.add_argument("--seed", type=cli_args.seed, help="override the scenario's seed")
    p.set_defaults(func=run)


def run(args) -> int:
    from agritwin.scenario import load_scenario

    cli_args.check_output_file(args.out, what="--out", extensions=cli_args.IMAGE_EXTENSIONS)
    scenario, field_spec = load_scenario(args.scenario)
    robot_id = args.robot or scenario.robots[0].id
    if robot_id not in {r.id for r in scenario.robots}:
        known = ", ".join(r.id for r in scenario.robots)
        raise ScenarioError(f"{args.scenario}: robots: no robot '{robot_id}' (known: {known})")
    from agritwin.sim.setup import build_sim  # PyBullet loads only for a good scenario
    from agritwin.sim.world import robot_ground_transform
    setup = build_sim(scenario, field_spec, seed=args.seed)
    try:
        robot = setup.robots[robot_id]
        img = setup.cameras[robot_id].render(robot_ground_transform(setup.world, robot))
    finally:
        setup.close()
    write_image_atomic(args.out, cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    print(f"{scenario.name}: robot {robot_id} camera {img.shape[1]}x{img.shape[0]} -> {args.out}")
    return 0
