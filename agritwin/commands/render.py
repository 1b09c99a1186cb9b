"""`agritwin render SCENARIO`: camera frames of a robot in a scenario.

Without --frames: one frame from the robot's start pose into --out (a file). With --frames N: N frames at poses
spread along the robot's rows (deterministic by the seed) into the folder --out, for realism checks and training.

--look: 'scenario' renders as the scenario says (the classic look unless it has an `appearance:` section);
'realistic' adds an empty `appearance: {}` when it has none (the seeded realistic look). Default: 'realistic' with
--frames (sets are for realism checks and training data), 'scenario' for one frame.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from agritwin.errors import ScenarioError
from agritwin import cli_args
from agritwin.atomic import write_image_atomic

# The photos' view (CRDLD's field robot, hand-held CRBD): a camera higher and tilted further towards the horizon.
CAMERA_PRESETS = {
    "scenario": {},
    "oblique": {"height_m": 1.3, "tilt_from_vertical_deg": 62.0},
}
MAX_FRAMES = 100_000


def register(sub) -> None:
    p = sub.add_parser("render", help="write camera frames of a robot in a scenario")
    p.add_argument("scenario", type=Path)
    p.add_argument("--robot", help="robot id (default: the first robot)")
    p.add_argument("--out", type=Path, help="output image (default frame.png), or with --frames a folder (default frames/)")
    p.add_argument("--frames", type=cli_args.count,
                   help="write this many frames spread along the robot's rows into the folder --out")
    p.add_argument("--camera", choices=sorted(CAMERA_PRESETS), default="scenario",
                   help="'oblique': 1.3 m high, 62° from vertical, as in the field photos (default: the scenario's camera)")
    p.add_argument("--look", choices=("realistic", "scenario"),
                   help="'realistic': the seeded realistic look even without an appearance section; 'scenario': as "
                        "the scenario says (default: realistic with --frames, scenario otherwise)")
    p.add_argument("--seed", type=cli_args.seed, help="override the scenario's seed")
    p.set_defaults(func=run)


def run(args) -> int:
    from agritwin.scenario import load_scenario

    if args.frames is not None and args.frames > MAX_FRAMES:
        raise ScenarioError(f"--frames: need 1..{MAX_FRAMES}, got {args.frames}")
    out = args.out or Path("frame.png" if args.frames is None else "frames")
    if args.frames is None:
        cli_args.check_output_file(out, what="--out", extensions=cli_args.IMAGE_EXTENSIONS)
    else:
        cli_args.check_output_dir(out, what="--out")
    scenario, field_spec = load_scenario(args.scenario)
    robot_id = args.robot or scenario.robots[0].id
    if robot_id not in {r.id for r in scenario.robots}:
        known = ", ".join(r.id for r in scenario.robots)
        raise ScenarioError(f"{args.scenario}: robots: no robot '{robot_id}' (known: {known})")
    look = args.look or ("scenario" if args.frames is None else "realistic")
    if look == "realistic" and scenario.appearance is None:
        from agritwin.sim.appearance import AppearanceSpec

        scenario = scenario.model_copy(update={"appearance": AppearanceSpec()})
    preset = CAMERA_PRESETS[args.camera]
    if preset:
        scenario = scenario.model_copy(update={"camera": scenario.camera.model_copy(update=preset)})
    from agritwin.sim.render_set import frame_poses, place_robot  # PyBullet loads only for a good scenario
    from agritwin.sim.setup import build_sim
    from agritwin.sim.world import robot_ground_transform

    setup = build_sim(scenario, field_spec, seed=args.seed)
    try:
        robot = setup.robots[robot_id]
        camera = setup.cameras[robot_id]
        if args.frames is None:
            img = camera.render(robot_ground_transform(setup.world, robot))
            write_image_atomic(out, cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
            print(f"{scenario.name}: robot {robot_id} camera {img.shape[1]}x{img.shape[0]} -> {out}")
            return 0
        out.mkdir(parents=True, exist_ok=True)
        spec = next(r for r in scenario.robots if r.id == robot_id)
        seed = scenario.seed if args.seed is None else args.seed
        poses = frame_poses(setup.field, list(spec.rows or [spec.start_row]), args.frames,
                            rng=np.random.default_rng([seed & 0xFFFFFFFF, 0x5E7]))
        for k, pose in enumerate(poses):
            place_robot(setup.world, robot, pose)
            img = camera.render(robot_ground_transform(setup.world, robot))
            write_image_atomic(out / f"{scenario.name}_s{seed}_{k:04d}.png", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    finally:
        setup.close()
    print(f"{scenario.name}: robot {robot_id}, {args.frames} frames ({args.camera} camera, {look} look) -> {out}/")
    return 0
