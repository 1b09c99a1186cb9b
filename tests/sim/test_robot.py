"""The simulated agribot in its own PyBullet client: URDF, skid-steer driving, odometry, tanks, damage."""

import math

import numpy as np
import pybullet as p
import pytest

from agritwin.sim.damage import DamageParams, count_new_damage
from agritwin.sim.robot import RobotParams, SimRobot, SolverSettings
from agritwin.sim.robot_urdf import SHIPPED_URDF_PATH, TANK_LINKS, WHEEL_LINKS, AgribotGeometry, render_agribot_urdf
from agritwin.types import Pose2D

SETTINGS = SolverSettings()
GROUND_FRICTION = 1.0  # the ground agritwin.sim.world builds
STEPS_PER_S = round(1.0 / SETTINGS.time_step_s)


@pytest.fixture
def client():
    cid = p.connect(p.DIRECT)
    p.setGravity(0.0, 0.0, -9.81, physicsClientId=cid)
    p.setPhysicsEngineParameter(**SETTINGS.engine_kwargs(), physicsClientId=cid)
    ground = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
    body = p.createMultiBody(0, ground, -1, physicsClientId=cid)
    p.changeDynamics(body, -1, lateralFriction=GROUND_FRICTION, physicsClientId=cid)
    yield cid
    p.disconnect(cid)


def _run(cid, robot, seconds, on_step=None):
    for _ in range(round(seconds * STEPS_PER_S)):
        p.stepSimulation(physicsClientId=cid)
        robot.update_odometry()
        if on_step is not None:
            on_step()


def _settled_robot(cid, pose=Pose2D(0.0, 0.0, 0.0), **kw):
    robot = SimRobot(cid, pose, **kw)
    _run(cid, robot, 0.25)
    return robot


def _heading_error(a, b):
    return abs(math.remainder(a - b, math.tau))


def test_shipped_urdf_equals_template_at_defaults():
    assert SHIPPED_URDF_PATH.read_text() == render_agribot_urdf(AgribotGeometry())


def test_urdf_colours_never_read_as_vegetation():
    geometry = AgribotGeometry()
    for name in dir(geometry):
        if name.startswith("rgba_"):
            r, g, b, _ = (float(v) for v in getattr(geometry, name).split())
            assert 2 * g - r - b <= 0.0, name


def test_urdf_loads_with_wheels_mast_nozzle_and_tanks(client):
    robot = SimRobot(client, Pose2D(1.0, 2.0, 0.5))
    for name in (*WHEEL_LINKS, "camera_mast", "spray_nozzle", *TANK_LINKS.values()):
        assert name in robot.link_index
    pose = robot.pose()
    assert (pose.x_m, pose.y_m) == pytest.approx((1.0, 2.0), abs=1e-6)
    assert pose.yaw_rad == pytest.approx(0.5, abs=1e-6)
    total = sum(p.getDynamicsInfo(robot.body_id, j, physicsClientId=client)[0] for j in range(-1, 8))
    assert 20.0 < total < 30.0


def test_track_width_follows_the_row_spacing(client):
    robot = SimRobot(client, Pose2D(0.0, 0.0, 0.0), params=RobotParams(track_width_m=0.5))
    wheels = robot.wheel_contact_points()
    assert wheels.shape == (4, 2)
    assert wheels[0, 1] - wheels[1, 1] == pytest.approx(0.5, abs=1e-3)
    assert wheels[0, 0] - wheels[2, 0] == pytest.approx(robot.params.wheelbase_m, abs=1e-3)


def test_straight_run_keeps_line_and_heading_and_odometry_matches(client):
    robot = _settled_robot(client)
    start, odo_start = robot.pose(), robot.wheel_odometry().distance_m
    robot.set_velocity_command(0.5, 0.0)
    _run(client, robot, 4.0)
    robot.set_velocity_command(0.0, 0.0)
    _run(client, robot, 0.5)
    end = robot.pose()
    travelled = math.hypot(end.x_m - start.x_m, end.y_m - start.y_m)
    assert travelled == pytest.approx(2.0, rel=0.03)
    assert abs(end.y_m - start.y_m) < 0.03
    assert _heading_error(end.yaw_rad, start.yaw_rad) < math.radians(1.0)
    assert robot.wheel_odometry().distance_m - odo_start == pytest.approx(travelled, rel=0.03)


@pytest.mark.parametrize("speed_mps, yaw_rate_radps, start_yaw_rad", [(0.0, 0.5, 0.0), (0.3, 0.5, 0.8), (0.0, -1.0, 2.0)])
def test_yaw_rate_command_turns_the_robot(client, speed_mps, yaw_rate_radps, start_yaw_rad):
    robot = _settled_robot(client, Pose2D(0.0, 0.0, start_yaw_rad))
    robot.set_velocity_command(speed_mps, yaw_rate_radps)
    _run(client, robot, 0.5)
    rates = []
    _run(client, robot, 1.5, on_step=lambda: rates.append(robot.velocity().yaw_rate_radps))
    assert np.mean(rates) == pytest.approx(yaw_rate_radps, rel=0.2)


def test_pivot_turns_reach_the_next_row(client):
    """Headland manoeuvre: pivot left, drive one row spacing, pivot left again: straddling the next row."""
    robot = _settled_robot(client)
    spacing_m = robot.params.track_width_m
    max_steps = 10 * STEPS_PER_S

    def pivot_to(yaw_rad):
        for _ in range(max_steps):
            error = math.remainder(yaw_rad - robot.pose().yaw_rad, math.tau)
            if abs(error) < math.radians(1.0):
                break
            robot.set_velocity_command(0.0, 0.8 * float(np.clip(4.0 * error, -1.0, 1.0)))
            _run(client, robot, SETTINGS.time_step_s)
        robot.set_velocity_command(0.0, 0.0)
        _run(client, robot, 0.2)

    pivot_to(math.pi / 2)
    for _ in range(max_steps):
        pose = robot.pose()
        if pose.y_m >= spacing_m:
            break
        bearing = math.atan2(spacing_m - pose.y_m, 0.0 - pose.x_m)
        robot.set_velocity_command(0.4, 2.0 * math.remainder(bearing - pose.yaw_rad, math.tau))
        _run(client, robot, SETTINGS.time_step_s)
    robot.set_velocity_command(0.0, 0.0)
    _run(client, robot, 0.2)
    pivot_to(math.pi)
    end = robot.pose()
    assert end.y_m == pytest.approx(spacing_m, abs=0.03)
    assert abs(end.x_m) < 0.03
    assert _heading_error(end.yaw_rad, math.pi) < math.radians(2.0)


def test_velocity_command_is_clamped_keeping_curvature(client):
    robot = SimRobot(client, Pose2D(0.0, 0.0, 0.0))
    left, right = robot.set_velocity_command(5.0, 2.0)
    assert max(abs(left), abs(right)) == pytest.approx(robot.params.max_wheel_speed_mps)
    half = robot.params.effective_track_m / 2.0
    assert right / left == pytest.approx((5.0 + 2.0 * half) / (5.0 - 2.0 * half))


def test_tanks_draw_and_report_empty(client):
    robot = SimRobot(client, Pose2D(0.0, 0.0, 0.0), params=RobotParams(tank_narrow_capacity_l=1.0))
    tanks = robot.tanks
    assert set(tanks.names) == {"broad", "narrow"}
    assert tanks.draw("narrow", 0.4) == pytest.approx(0.4)
    for _ in range(5):
        tanks.draw("narrow", 0.1)
    assert not tanks.is_empty("narrow")
    assert tanks.draw("narrow", 0.5) == pytest.approx(0.1)
    assert tanks.is_empty("narrow")
    assert tanks.draw("narrow", 0.1) == 0.0
    assert tanks.level_l("broad") == pytest.approx(robot.params.tank_broad_capacity_l)
    assert not tanks.is_empty("broad")
    with pytest.raises(ValueError):
        tanks.draw("fungicide", 0.1)
    with pytest.raises(ValueError):
        tanks.draw("broad", -1.0)


def test_wheel_driven_over_a_plant_is_damage_and_the_straddled_row_is_not(client):
    robot = _settled_robot(client)
    half_track = robot.params.track_width_m / 2.0
    # one plant in the left furrow, one in the crop row under the chassis, one in the right furrow behind
    plants = np.array([[0.8, half_track], [0.8, 0.0], [-0.6, -half_track]])
    radii = np.full(len(plants), 0.06)
    damaged = np.zeros(len(plants), bool)
    previous = [robot.wheel_contact_points()]

    def check():
        wheels = robot.wheel_contact_points()
        new = count_new_damage(wheels, plants, radii, damaged, params=DamageParams(), previous_wheel_xy=previous[0])
        damaged[new] = True
        previous[0] = wheels

    robot.set_velocity_command(0.6, 0.0)
    _run(client, robot, 1.5, on_step=check)
    assert damaged.tolist() == [True, False, False]
