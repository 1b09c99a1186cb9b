"""Wheel-soil slip per soil patch: the ground passes under the wheels at (1 - slip) of their rim speed, and the
wheel odometry (what the encoders count) sees the full rotation, as on real slipping wheels."""

from __future__ import annotations

import numpy as np
import pytest

from agritwin.sim.field import build_field
from agritwin.sim.field_spec import FieldSpec
from agritwin.types import Pose2D

WET = [[0.8, -1.0], [3.6, -1.0], [3.6, 1.0], [0.8, 1.0]]
START_X_M, END_X_M = 1.4, 3.0  # the stretch measured: the whole robot inside the patch


def _drive(slip: float) -> tuple[float, float]:
    """Drive straight through the wet patch; (ground distance, wheel distance) over its middle."""
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.world import World

    spec = FieldSpec(name="wet", perimeter=[(-1, -1.5), (4.5, -1.5), (4.5, 1.5), (-1, 1.5)],
                     rows={"count": 1, "length_m": 0.6, "start": [3.8, 1.2]}, weeds={"density_per_m2": 0},
                     terrain={"resolution_m": 0.1, "margin_m": 0.5,
                              "soil_patches": [{"polygon": WET, "slip": slip, "sinkage_m": 0.0}]})
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    with World(field, LightingSpec()) as world:
        robot = world.add_robot("r1", Pose2D(0.0, 0.0, 0.0))
        world.step(60)
        robot.set_velocity_command(0.5, 0.0)
        marks = []
        while robot.pose().x_m < END_X_M and world.time_s < 20.0:
            world.step(6)
            if not marks and robot.pose().x_m >= START_X_M:
                marks.append((robot.pose().x_m, robot.wheel_odometry().distance_m))
        marks.append((robot.pose().x_m, robot.wheel_odometry().distance_m))
    (x0, d0), (x1, d1) = marks[0], marks[-1]
    return x1 - x0, d1 - d0


@pytest.mark.parametrize("slip", [0.0, 0.3])
def test_slip_measured_from_the_trajectory_matches_the_patch(slip):
    ground, wheels = _drive(slip)
    measured = 1.0 - ground / wheels
    if slip == 0.0:
        assert measured == pytest.approx(0.0, abs=0.02)
    else:
        assert measured == pytest.approx(slip, rel=0.2)
