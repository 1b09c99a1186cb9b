"""Build a world, its robots and their cameras from a validated scenario: the one place that joins the two."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from agritwin.scenario import Scenario
from agritwin.sim.appearance import draw_appearance
from agritwin.sim.camera import CameraParams, SimCamera
from agritwin.sim.camera_effects import effects_from_appearance
from agritwin.sim.field import FieldModel, build_field, row_pose
from agritwin.sim.field_spec import FieldSpec
from agritwin.sim.robot import RobotParams
from agritwin.sim.world import World, WorldParams
from agritwin.types import Pose2D


@dataclass
class SimSetup:
    scenario: Scenario
    field: FieldModel
    world: World
    robots: dict = field(default_factory=dict)
    cameras: dict = field(default_factory=dict)
    start_poses: dict[str, Pose2D] = field(default_factory=dict)  # the truth: where the world places each robot
    # What each robot's on-board code believes at the start: its planned row's start with the nominal offsets.
    believed_start_poses: dict[str, Pose2D] = field(default_factory=dict)
    hal_rngs: dict[str, np.random.Generator] = field(default_factory=dict)
    fleet_rng: np.random.Generator | None = None

    def close(self) -> None:
        self.world.close()


def believed_start_pose(field_model: FieldModel, spec) -> Pose2D:
    """The start pose a real robot would believe: the operator places it at the scenario's offsets from its row's
    start, and all it knows of that row is the farm's map (the planned row), not where the row was planted."""
    return row_pose(field_model.planned_rows[spec.start_row], spec.start_along_m, offset_m=spec.start_offset_m,
                    heading_offset_rad=math.radians(spec.start_heading_deg))


def build_sim(scenario: Scenario, field_spec: FieldSpec, *, seed: int | None = None, gui: bool = False,
              settle_steps: int = 60) -> SimSetup:
    """One root generator per run; the field and every camera get their own child streams."""
    seed = scenario.seed if seed is None else seed
    root = np.random.default_rng(seed)
    # Children in a fixed order: adding a stream at the end leaves the earlier ones (and their results) unchanged.
    field_rng, camera_rng, hal_rng, fleet_rng = root.spawn(4)
    field_model = build_field(field_spec, rng=field_rng, seed=seed)
    look = None if scenario.appearance is None else draw_appearance(scenario.appearance, seed)
    world = World(field_model, scenario.lighting, params=WorldParams(gui=gui), appearance=look)
    setup = SimSetup(scenario=scenario, field=field_model, world=world, fleet_rng=fleet_rng)
    cam_spec = scenario.camera
    cam_params = camera_params_for(look, noise_std=cam_spec.noise_std, auto_exposure=cam_spec.auto_exposure)
    robot_params = RobotParams(track_width_m=field_spec.rows.spacing_m)
    for spec, rng, hal_child in zip(scenario.robots, camera_rng.spawn(len(scenario.robots)),
                                    hal_rng.spawn(len(scenario.robots))):
        setup.hal_rngs[spec.id] = hal_child
        pose = row_pose(field_model.rows[spec.start_row], spec.start_along_m, offset_m=spec.start_offset_m,
                        heading_offset_rad=math.radians(spec.start_heading_deg))
        setup.start_poses[spec.id] = pose
        setup.believed_start_poses[spec.id] = believed_start_pose(field_model, spec)
        setup.robots[spec.id] = world.add_robot(spec.id, pose, params=robot_params)
        setup.cameras[spec.id] = SimCamera(world, cam_spec.model(), params=cam_params, rng=rng)
    world.step(settle_steps)  # let the robots settle on their wheels before anything is measured
    return setup


def camera_params_for(look, *, noise_std: float | None = None, auto_exposure: bool = True) -> CameraParams:
    """The camera of a world with appearance `look`: its noise, exposure target and effects; for the classic
    look (None) the plain camera main had before issue 16."""
    if look is None:
        return CameraParams(auto_exposure=auto_exposure,
                            **({} if noise_std is None else {"noise_std": noise_std}))
    return CameraParams(noise_std=look.read_noise_std if noise_std is None else noise_std,
                        auto_exposure=auto_exposure, exposure_target_luma=look.exposure_target_luma,
                        effects=effects_from_appearance(look))
