"""The per-step wheel odometry in plain floats gives numpy's integration of the same wheel angles bit for bit
(the closed-loop trajectories and baselines were made with the numpy version)."""

from __future__ import annotations

import math

import numpy as np

from agritwin.sim._pybullet import p
from agritwin.sim.field import build_field
from agritwin.sim.field_spec import FieldSpec
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.robot import WheelOdometry
from agritwin.sim.world import World
from agritwin.types import Pose2D


def _numpy_step(robot, odo: WheelOdometry, before: np.ndarray, slip) -> tuple[WheelOdometry, np.ndarray]:
    """update_odometry as it was written with numpy arrays."""
    states = p.getJointStates(robot.body_id, robot._wheels, physicsClientId=robot._cid)
    angles = np.array([s[0] for s in states])
    rolled = (angles - before) * robot.params.wheel_radius_m
    left = robot.wheel_is_left
    if slip != (0.0, 0.0):
        rolled = rolled / (1.0 - np.where(left, slip[0], slip[1]))
    d_left, d_right = float(rolled[left].mean()), float(rolled[~left].mean())
    d_centre = (d_left + d_right) / 2.0
    d_yaw = (d_right - d_left) / robot.params.effective_track_m
    heading = odo.pose.yaw_rad + d_yaw / 2.0
    pose = Pose2D(odo.pose.x_m + d_centre * math.cos(heading), odo.pose.y_m + d_centre * math.sin(heading),
                  math.remainder(odo.pose.yaw_rad + d_yaw, math.tau))
    return WheelOdometry(odo.left_distance_m + d_left, odo.right_distance_m + d_right, pose), angles


def test_float_odometry_matches_numpy_bit_for_bit():
    spec = FieldSpec(name="flat", perimeter=[(-2, -2), (6, -2), (6, 2), (-2, 2)],
                     rows={"count": 1, "length_m": 0.6, "start": [5.0, 1.5]}, weeds={"density_per_m2": 0})
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    with World(field, LightingSpec()) as world:
        robot = world.add_robot("r1", Pose2D(0.0, 0.0, 0.0))
        odo = robot.wheel_odometry()
        before = np.array(robot._wheel_angles_list)
        commands = [(0.0, 0.0), (0.5, 0.0), (0.4, 0.6), (-0.2, -0.8), (0.8, 0.1)]
        for k in range(300):
            if k % 60 == 0:
                robot.set_velocity_command(*commands[k // 60])
            slip = (0.0, 0.0) if k < 150 else (0.2, 0.35)
            robot.set_slip(*slip)
            p.stepSimulation(physicsClientId=world.client)
            odo, before = _numpy_step(robot, odo, before, slip)
            assert robot.update_odometry() == odo
        assert odo.distance_m > 0.1
