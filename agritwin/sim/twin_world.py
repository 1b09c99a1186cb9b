"""The mirror's PyBullet copy of a field: robots are placed (never simulated) at the poses they report, and the
camera of any of them is rendered from its pose, with the others in view.

Nothing steps physics here: a placed robot stands level on its wheels where it said it was. The camera is the
robot camera of a run (`SimCamera`: plants by PyBullet, the ground drawn apart), so what the twin shows is what a
simulated robot at that pose would see.
"""

from __future__ import annotations

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.sim._pybullet import p
from agritwin.sim.camera import CameraParams, SimCamera, look_transform
from agritwin.sim.field import FieldModel
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.robot import RobotParams
from agritwin.sim.world import World
from agritwin.types import Pose2D


class TwinWorld:
    """Owns one PyBullet client: use it from one thread only."""

    def __init__(self, field: FieldModel, lighting: LightingSpec, camera: CameraModel, *,
                 camera_params: CameraParams = CameraParams(), seed: int = 0) -> None:
        self.world = World(field, lighting)
        self._robot_params = RobotParams(track_width_m=field.spec.rows.spacing_m)
        self._camera_model = camera
        self._camera_params = camera_params
        self._rng = np.random.default_rng(seed)
        self._cameras: dict[str, SimCamera] = {}
        self.poses: dict[str, Pose2D] = {}

    def place(self, robot_id: str, pose: Pose2D) -> None:
        robot = self.world.robots.get(robot_id)
        if robot is None:
            robot = self.world.add_robot(robot_id, pose, params=self._robot_params)
            self._cameras[robot_id] = SimCamera(self.world, self._camera_model, params=self._camera_params,
                                                rng=self._rng.spawn(1)[0])
        height = robot.geometry.chassis_centre_height_m
        p.resetBasePositionAndOrientation(robot.body_id, [pose.x_m, pose.y_m, height],
                                          p.getQuaternionFromEuler([0.0, 0.0, pose.yaw_rad]),
                                          physicsClientId=self.world.client)
        self.poses[robot_id] = pose

    def render(self, robot_id: str) -> np.ndarray:
        """H×W×3 RGB: robot_id's camera at its placed pose (KeyError if it was never placed)."""
        pose = self.poses[robot_id]
        return self._cameras[robot_id].render(look_transform(pose.x_m, pose.y_m, pose.yaw_rad))

    def close(self) -> None:
        self.world.close()
