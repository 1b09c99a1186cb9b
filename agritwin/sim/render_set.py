"""Sets of camera frames for realism checks and training data: poses spread along a robot's rows.

Poses are pure numpy from the field's row truth and a generator; rendering teleports the robot body to each pose
(so its own shadow and bumper are where they would be) and renders its camera there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from agritwin.sim._pybullet import p

from agritwin.sim.field import FieldModel, row_pose
from agritwin.sim.terrain import resting_attitude
from agritwin.types import Pose2D


@dataclass(frozen=True)
class FramePoseParams:
    # Keep the camera's view on the crop: the first and last metres of a row look into the headland.
    row_end_margin_m: float = 1.5
    offset_std_m: float = 0.04  # a robot following a row is off its centre-line by a few centimetres
    heading_std_deg: float = 2.0


def frame_poses(field: FieldModel, rows: list[int], n: int, *, rng: np.random.Generator,
                params: FramePoseParams = FramePoseParams()) -> list[Pose2D]:
    """`n` poses spread evenly over the rows' usable length (in the order given), each jittered across and in
    heading by the generator, so the same seed gives the same poses."""
    if n < 1:
        raise ValueError(f"frames: need at least 1, got {n}")
    usable = [max(field.rows[r].length_m - 2 * params.row_end_margin_m, 0.0) for r in rows]
    total = sum(usable)
    out = []
    for k in range(n):
        s = (k + 0.5) / n * total
        for r, length in zip(rows, usable):
            if s <= length or r == rows[-1]:
                break
            s -= length
        along = params.row_end_margin_m + min(s, length) if length > 0 else field.rows[r].length_m / 2
        out.append(row_pose(field.rows[r], along, offset_m=float(rng.normal(0, params.offset_std_m)),
                            heading_offset_rad=math.radians(float(rng.normal(0, params.heading_std_deg)))))
    return out


def place_robot(world, robot, pose: Pose2D) -> None:
    """Teleport a robot body to a pose, keeping its resting height and zeroing its velocity."""
    pos, _ = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=world.client)
    quat = (0.0, 0.0, math.sin(pose.yaw_rad / 2), math.cos(pose.yaw_rad / 2))
    base = (pose.x_m, pose.y_m, pos[2])
    if world.terrain is not None:  # on terrain: resting on the ground under its wheels (agritwin.sim.terrain)
        base, quat = resting_attitude(world.terrain, pose.x_m, pose.y_m, pose.yaw_rad,
                                      wheel_offsets_m=np.asarray(robot.geometry.wheel_offsets_m()),
                                      base_height_m=robot.geometry.chassis_centre_height_m)
    p.resetBasePositionAndOrientation(robot.body_id, base, quat, physicsClientId=world.client)
    p.resetBaseVelocity(robot.body_id, (0, 0, 0), (0, 0, 0), physicsClientId=world.client)
