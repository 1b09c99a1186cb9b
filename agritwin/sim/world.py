"""The PyBullet world: a field (flat, or its terrain as a heightfield) with its plants (visual only), robots, and one simulated clock."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from agritwin.sim._pybullet import p

from agritwin.sim.appearance import Appearance
from agritwin.sim.field import FieldModel
from agritwin.sim.imu_truth import ImuTruth
from agritwin.sim.ground import GroundParams, GroundRenderer
from agritwin.sim.lighting import LightingSpec
from agritwin.sim.plant_pool import PlantPool
from agritwin.sim.robot import RobotParams, SimRobot, SolverSettings
from agritwin.sim.terrain import Terrain, resting_attitude


@dataclass(frozen=True)
class WorldParams:
    physics_rate_hz: float = 240.0
    solver_iterations: int = 10
    gravity_mps2: float = 9.81
    ground_friction: float = 1.0
    # Bullet's friction anchors on the terrain's contacts: static friction holds the contact point where it first
    # touched instead of re-solving it every step from the new (per-triangle) contact point, so a wheel standing
    # on a slope within its grip does not creep down it. Without them the body slid 2-4 cm sideways within
    # 0.3 s at bed flanks and ruts (benchmarks/terrain_slides.py, docs/terrain.md). The flat plane keeps Bullet's
    # default (its robot tuning and baselines were made without).
    terrain_friction_anchor: bool = True
    gui: bool = False


class World:
    """Owns one PyBullet client. Headless (p.DIRECT) unless params.gui."""

    def __init__(self, field: FieldModel, lighting: LightingSpec, *, params: WorldParams = WorldParams(),
                 ground: GroundParams = GroundParams(), appearance: Appearance | None = None) -> None:
        self.field = field
        self.lighting = lighting
        # None: the classic look (flat-coloured plants, main's soil and camera before issue 16), which the
        # closed-loop baselines were measured on; an Appearance: the realistic look (agritwin.sim.appearance).
        self.appearance = appearance
        if appearance is not None:  # the realistic look's sky decides how much of the sun gets through
            self.lighting = lighting = lighting.under_clouds(appearance.overcast)
        self.params = params
        self.client = p.connect(p.GUI if params.gui else p.DIRECT)
        p.setGravity(0, 0, -params.gravity_mps2, physicsClientId=self.client)
        solver = SolverSettings(time_step_s=1.0 / params.physics_rate_hz, solver_iterations=params.solver_iterations)
        # The robot's skid-steer tuning assumes the friction pyramid (cone friction off): see RobotParams.
        p.setPhysicsEngineParameter(**solver.engine_kwargs(), physicsClientId=self.client)
        # Collision only: the ground is drawn by GroundRenderer, never by PyBullet's renderer.
        self.terrain = field.terrain
        if self.terrain is None:
            plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=self.client)
            self.ground_body = p.createMultiBody(0, plane, -1, physicsClientId=self.client)
        else:
            self.ground_body = terrain_body(self.client, self.terrain)
            if params.terrain_friction_anchor:
                p.changeDynamics(self.ground_body, -1, frictionAnchor=1, physicsClientId=self.client)
        p.changeDynamics(self.ground_body, -1, lateralFriction=params.ground_friction, physicsClientId=self.client)
        # PyBullet draws a body without a visual shape from its collision shape; a transparent colour hides it.
        p.changeVisualShape(self.ground_body, -1, rgbaColor=[1, 1, 1, 0], physicsClientId=self.client)
        self.plants = PlantPool(self.client, field, appearance=self.appearance)
        self.ground = GroundRenderer(field, lighting, self.appearance, params=ground)
        self.robots: dict = {}
        self.steps = 0

    @property
    def dt_s(self) -> float:
        return 1.0 / self.params.physics_rate_hz

    @property
    def time_s(self) -> float:
        return self.steps * self.dt_s

    def add_robot(self, robot_id: str, pose, *, params=None):
        params = params or RobotParams()
        ground_z = 0.0
        if self.terrain is not None:
            # Spawned level above the highest ground under its wheels, it drops onto them as it settles.
            reach = max(params.wheelbase_m, params.track_width_m) / 2.0 + params.wheel_radius_m
            ring = np.array([[pose.x_m + dx, pose.y_m + dy] for dx in (-reach, 0.0, reach) for dy in (-reach, 0.0, reach)])
            ground_z = float(self.terrain.height_at(ring).max())
        robot = SimRobot(self.client, pose, params=params, robot_id=robot_id, ground_z_m=ground_z)
        if self.terrain is not None:
            # A real robot starts standing on the ground; dropped level onto a side slope, the uphill wheels touched
            # first and the body slid up to 8 cm downhill while it settled (benchmarks/terrain_slides.py, 7° slope).
            base, quat = resting_attitude(self.terrain, pose.x_m, pose.y_m, pose.yaw_rad,
                                          wheel_offsets_m=np.asarray(robot.geometry.wheel_offsets_m()),
                                          base_height_m=robot.geometry.chassis_centre_height_m
                                          + params.spawn_clearance_m)
            p.resetBasePositionAndOrientation(robot.body_id, base, quat, physicsClientId=self.client)
            # On terrain the IMU feels the body's attitude, rates and bumps (on the plane: the flat-field model).
            robot.imu_truth = ImuTruth(self.client, robot.body_id, dt_s=self.dt_s, gravity_mps2=self.params.gravity_mps2)
            robot.ground_offset_m = robot.geometry.chassis_centre_height_m
        self.robots[robot_id] = robot
        return robot

    def add_marker(self, xy: tuple[float, float], *, radius_m: float = 0.02, rgba=(1.0, 0.0, 0.0, 1.0)) -> int:
        """A flat visual disc on the ground, for checking camera geometry."""
        vs = p.createVisualShape(p.GEOM_CYLINDER, radius=radius_m, length=0.002, rgbaColor=list(rgba),
                                 specularColor=[0, 0, 0], physicsClientId=self.client)
        z = 0.0 if self.terrain is None else float(self.terrain.height_at(np.asarray(xy, dtype=float)))
        return p.createMultiBody(0, -1, vs, basePosition=[xy[0], xy[1], z + 0.001], physicsClientId=self.client)

    def _side_slip(self, robot) -> tuple[float, float]:
        """The soil's slip under the robot's left and right wheels (mean over each side's wheels)."""
        contacts = robot.wheel_contact_points()
        slips = np.array([self.terrain.soil_at(tuple(c)).slip for c in contacts])
        left = robot.wheel_is_left
        return float(slips[left].mean()), float(slips[~left].mean())

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)
            for robot in self.robots.values():
                if self.terrain is not None and self.terrain.patches:
                    robot.set_slip(*self._side_slip(robot))
                robot.update_odometry()
                if robot.imu_truth is not None:
                    robot.motion = robot.imu_truth.step()
            self.steps += 1

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def ground_frame_transform(position, orientation_quat, *, base_height_m: float | None = None) -> np.ndarray:
    """4×4 world transform of a robot's ground frame: under the base, on the ground, with the base's attitude.
    On flat ground (base_height_m None) the frame sits at z = 0; on terrain it is `base_height_m` below the
    base along the body's own up axis (where the wheels touch when the body is tilted)."""
    rot = np.asarray(p.getMatrixFromQuaternion(orientation_quat)).reshape(3, 3)
    t = np.eye(4)
    t[:3, :3] = rot
    if base_height_m is None:
        t[:2, 3] = position[:2]
    else:
        t[:3, 3] = np.asarray(position, dtype=float) - rot[:, 2] * base_height_m
    return t


def robot_ground_transform(world: World, robot) -> np.ndarray:
    pos, orn = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=world.client)
    if world.terrain is None:
        return ground_frame_transform(pos, orn)
    return ground_frame_transform(pos, orn, base_height_m=robot.geometry.chassis_centre_height_m)


def terrain_body(client: int, terrain: Terrain) -> int:
    """A static PyBullet heightfield of the terrain. Bullet centres a heightfield on its grid's middle and on the
    middle of its height range, so the body is placed there to put every grid point at its own (x, y, z)."""
    heights = terrain.heights_m
    ny, nx = heights.shape
    res = terrain.resolution_m
    shape = p.createCollisionShape(p.GEOM_HEIGHTFIELD, meshScale=[res, res, 1.0],
                                   heightfieldData=heights.ravel().tolist(), numHeightfieldRows=nx,
                                   numHeightfieldColumns=ny, physicsClientId=client)
    centre = [terrain.x0_m + (nx - 1) * res / 2.0, terrain.y0_m + (ny - 1) * res / 2.0,
              (float(heights.min()) + float(heights.max())) / 2.0]
    return p.createMultiBody(0, shape, -1, basePosition=centre, physicsClientId=client)


def robot_base_poses(world: World) -> dict[str, tuple[tuple[float, ...], tuple[float, ...]]]:
    """Every robot's base (position, orientation quaternion): what render workers need to place the bodies."""
    return {rid: p.getBasePositionAndOrientation(r.body_id, physicsClientId=world.client)
            for rid, r in world.robots.items()}
