"""The simulated agribot: a four-wheel skid-steer robot straddling one crop row, in an existing PyBullet client.

The world owns the client and its physics settings (gravity, 1/240 s steps, solver iterations); this module
loads the body, mixes speed and yaw-rate commands to the four wheel velocity motors, integrates wheel
odometry, and tracks the two herbicide tanks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from agritwin.sim._pybullet import p

from agritwin.sim.robot_urdf import WHEEL_LINKS, AgribotGeometry, agribot_urdf_path
from agritwin.types import Pose2D

_DEFAULT_GEOMETRY = AgribotGeometry()


@dataclass(frozen=True)
class RobotParams:
    """Drive, friction and tank parameters. The track width defaults to the default row spacing so that the
    wheels run in the furrows either side of the row the robot straddles."""

    track_width_m: float = _DEFAULT_GEOMETRY.track_width_m
    wheelbase_m: float = _DEFAULT_GEOMETRY.wheelbase_m
    wheel_radius_m: float = _DEFAULT_GEOMETRY.wheel_radius_m
    chassis_mass_kg: float = _DEFAULT_GEOMETRY.chassis_mass_kg
    max_wheel_speed_mps: float = 1.5
    motor_max_torque_nm: float = 20.0
    # Bullet multiplies the wheel's and the ground's coefficients: on a ground of friction 1.0 (the ground
    # agritwin.sim.world builds) these give tyre-on-soil friction 0.8 and a rolling resistance of about 0.05
    # of the load.
    wheel_lateral_friction: float = 0.8
    # Side grip as a fraction of grip along the tread (Bullet anisotropic friction on the axle axis). Lugged
    # tyres grip less sideways, and it is what lets a skid-steer turn; 0.3 keeps the achieved yaw rate within
    # about 12 % of the mixing model at every heading (Bullet's friction pyramid is aligned with world axes).
    wheel_side_grip_fraction: float = 0.3
    wheel_rolling_friction_m: float = 0.0075
    wheel_spinning_friction_m: float = 0.0
    # Skid steering: wheels slip sideways in a turn, so the body turns as if the track were wider than it is.
    # Fitted so the achieved yaw rate averages the command over a full turn; used both to mix commands and
    # to dead-reckon heading.
    effective_track_factor: float = 1.07
    spawn_clearance_m: float = 0.002
    tank_broad_capacity_l: float = 10.0
    tank_narrow_capacity_l: float = 10.0
    tank_initial_fill_fraction: float = 1.0
    # The pump draws air below this level; also absorbs the float residue of many small draws.
    tank_empty_below_l: float = 1e-6

    def geometry(self) -> AgribotGeometry:
        return replace(_DEFAULT_GEOMETRY, track_width_m=self.track_width_m, wheelbase_m=self.wheelbase_m,
                       wheel_radius_m=self.wheel_radius_m, chassis_mass_kg=self.chassis_mass_kg)

    @property
    def effective_track_m(self) -> float:
        return self.track_width_m * self.effective_track_factor


@dataclass(frozen=True)
class SolverSettings:
    """The physics-engine settings the robot was tuned with; the world applies them to its client with
    `p.setPhysicsEngineParameter(**settings.engine_kwargs(), physicsClientId=...)`.

    Bullet's default implicit friction cone makes a skid-steer turn at 20-100 % of the commanded rate depending
    on the heading; the friction pyramid with the wheels' reduced side grip stays within about 12 %."""

    time_step_s: float = 1.0 / 240.0
    solver_iterations: int = 10
    cone_friction: bool = False

    def engine_kwargs(self) -> dict[str, float | int]:
        return {"fixedTimeStep": self.time_step_s, "numSolverIterations": self.solver_iterations,
                "enableConeFriction": int(self.cone_friction)}


@dataclass(frozen=True)
class BodyVelocity:
    """Velocity of the base in the robot frame (x forward, y left)."""

    forward_mps: float
    lateral_mps: float
    yaw_rate_radps: float


@dataclass(frozen=True)
class WheelOdometry:
    """Cumulative distance rolled by each side (m, forward positive) and the pose dead-reckoned from them."""

    left_distance_m: float
    right_distance_m: float
    pose: Pose2D

    @property
    def distance_m(self) -> float:
        return (self.left_distance_m + self.right_distance_m) / 2.0


class HerbicideTanks:
    """Levels of the two herbicide tanks (litres): `broad` for broad-leaved weeds, `narrow` for grasses."""

    def __init__(self, capacities_l: dict[str, float], *, fill_fraction: float = 1.0, empty_below_l: float = 0.0):
        if not 0.0 <= fill_fraction <= 1.0:
            raise ValueError(f"tank fill_fraction must be in [0, 1], got {fill_fraction}")
        self._capacity_l = dict(capacities_l)
        self._level_l = {name: cap * fill_fraction for name, cap in capacities_l.items()}
        self._empty_below_l = empty_below_l

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._capacity_l)

    def _check(self, tank: str) -> None:
        if tank not in self._capacity_l:
            raise ValueError(f"unknown tank {tank!r}; tanks are {', '.join(self._capacity_l)}")

    def capacity_l(self, tank: str) -> float:
        self._check(tank)
        return self._capacity_l[tank]

    def level_l(self, tank: str) -> float:
        self._check(tank)
        return self._level_l[tank]

    def levels_l(self) -> dict[str, float]:
        return dict(self._level_l)

    def draw(self, tank: str, litres: float) -> float:
        """Take up to `litres` from `tank`; returns what was actually drawn (less once the tank runs dry)."""
        self._check(tank)
        if litres < 0.0:
            raise ValueError(f"cannot draw a negative volume ({litres} l)")
        level = self._level_l[tank]
        drawn = min(litres, level)
        remaining = level - drawn
        if remaining < self._empty_below_l:
            drawn, remaining = level, 0.0
        self._level_l[tank] = remaining
        return drawn

    def is_empty(self, tank: str) -> bool:
        self._check(tank)
        return self._level_l[tank] <= self._empty_below_l


class SimRobot:
    """One agribot body in PyBullet client `client_id`, placed with its robot-frame origin at `pose`."""

    def __init__(self, client_id: int, pose: Pose2D, *, params: RobotParams = RobotParams(), robot_id: str = "r1",
                 ground_z_m: float = 0.0):
        self.params = params
        self.robot_id = robot_id
        self._cid = client_id
        geometry = params.geometry()
        self.geometry = geometry
        start = [pose.x_m, pose.y_m, geometry.chassis_centre_height_m + params.spawn_clearance_m + ground_z_m]
        self.body_id = p.loadURDF(
            str(agribot_urdf_path(geometry)), start, p.getQuaternionFromEuler([0.0, 0.0, pose.yaw_rad]),
            flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client_id,
        )
        by_name = {p.getJointInfo(self.body_id, j, physicsClientId=client_id)[12].decode(): j
                   for j in range(p.getNumJoints(self.body_id, physicsClientId=client_id))}
        self.link_index = by_name
        self._wheels = [by_name[name] for name in WHEEL_LINKS]
        for j in self._wheels:
            p.changeDynamics(self.body_id, j, lateralFriction=params.wheel_lateral_friction,
                             rollingFriction=params.wheel_rolling_friction_m,
                             spinningFriction=params.wheel_spinning_friction_m,
                             anisotropicFriction=[1.0, params.wheel_side_grip_fraction, 1.0],
                             physicsClientId=client_id)
        self._is_left = np.array([name.endswith("left") for name in WHEEL_LINKS])
        offsets = np.array(geometry.wheel_offsets_m())
        axle_z = geometry.wheel_radius_m - geometry.chassis_centre_height_m
        self._wheel_offsets = np.column_stack([offsets, np.full(len(offsets), axle_z)])
        self.tanks = HerbicideTanks(
            {"broad": params.tank_broad_capacity_l, "narrow": params.tank_narrow_capacity_l},
            fill_fraction=params.tank_initial_fill_fraction, empty_below_l=params.tank_empty_below_l,
        )
        self._is_left_list = [bool(v) for v in self._is_left]
        self._wheel_angles_list = [float(a) for a in self._read_wheel_angles()]
        self._odometry = WheelOdometry(0.0, 0.0, pose)
        # On terrain the world attaches what the body's IMU feels (agritwin.sim.imu_truth) and updates `motion`
        # every step; on the flat plane both stay None and the IMU uses the flat-field model.
        self.imu_truth = None
        self.motion = None
        # On terrain: how far below the base (along its up axis) the robot frame's ground point is (set by the world).
        self.ground_offset_m: float | None = None
        # Longitudinal slip of the (left, right) wheels on the soil under them (agritwin.sim.terrain soil patches).
        self._slip = (0.0, 0.0)
        self._rim_mps = (0.0, 0.0)
        self.set_velocity_command(0.0, 0.0)

    # -- drive -------------------------------------------------------------------------------------------------
    def set_velocity_command(self, speed_mps: float, yaw_rate_radps: float) -> tuple[float, float]:
        """Skid-steer mixing to the wheel motors. Returns the (left, right) rim speeds commanded (m/s): both are
        scaled down together when one would exceed the limit, so the commanded curvature is kept."""
        half = self.params.effective_track_m / 2.0
        return self.set_wheel_speeds(speed_mps - yaw_rate_radps * half, speed_mps + yaw_rate_radps * half)

    def set_wheel_speeds(self, left: float, right: float) -> tuple[float, float]:
        """Rim speeds (m/s) of the left and right wheels, as the motor board drives them; both are scaled down
        together when one would exceed the limit. Returns what was commanded."""
        peak = max(abs(left), abs(right))
        if peak > self.params.max_wheel_speed_mps:
            scale = self.params.max_wheel_speed_mps / peak
            left, right = left * scale, right * scale
        self._rim_mps = (left, right)
        self._drive_motors()
        return left, right

    def set_slip(self, left: float, right: float) -> None:
        """The soil's longitudinal slip under each side: the wheels turn at their rim speed, the ground passes
        at (1 − slip) of it. Bullet rolls the wheels without slip at the ground speed, and the odometry counts
        the rotation the motors really made (rim speed), as encoders on slipping wheels do."""
        if (left, right) != self._slip:
            self._slip = (left, right)
            self._drive_motors()

    def _drive_motors(self) -> None:
        left, right = self._rim_mps
        if self._slip != (0.0, 0.0):
            left, right = left * (1.0 - self._slip[0]), right * (1.0 - self._slip[1])
        rim = np.where(self._is_left, left, right)
        p.setJointMotorControlArray(
            self.body_id, self._wheels, p.VELOCITY_CONTROL, targetVelocities=list(rim / self.params.wheel_radius_m),
            forces=[self.params.motor_max_torque_nm] * len(self._wheels), physicsClientId=self._cid,
        )

    # -- truth -------------------------------------------------------------------------------------------------
    def _base(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        return p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._cid)

    def pose(self) -> Pose2D:
        """True pose of the robot frame (ground point under the chassis centre)."""
        pos, orn = self._base()
        if self.ground_offset_m is not None:
            # On terrain the base leans with the ground: the point under it is along its own up axis, 6 cm
            # beside its plumb line on a 7° side slope.
            up = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
            pos = np.asarray(pos) - up * self.ground_offset_m
            return Pose2D(float(pos[0]), float(pos[1]), p.getEulerFromQuaternion(orn)[2])
        return Pose2D(pos[0], pos[1], p.getEulerFromQuaternion(orn)[2])

    def velocity(self, *, yaw_rad: float | None = None) -> BodyVelocity:
        """yaw_rad: the body's yaw if the caller has just read its pose (saves reading it again every step)."""
        linear, angular = p.getBaseVelocity(self.body_id, physicsClientId=self._cid)
        yaw = self.pose().yaw_rad if yaw_rad is None else yaw_rad
        c, s = math.cos(yaw), math.sin(yaw)
        return BodyVelocity(c * linear[0] + s * linear[1], -s * linear[0] + c * linear[1], angular[2])

    @property
    def wheel_is_left(self) -> np.ndarray:
        """Which wheels (WHEEL_LINKS order) are on the left side."""
        return self._is_left.copy()

    def wheel_contact_points(self) -> np.ndarray:
        """4×2 world xy of the wheel centres (their ground contact on flat ground), in WHEEL_LINKS order."""
        pos, orn = self._base()
        rotation = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return (self._wheel_offsets @ rotation.T)[:, :2] + np.asarray(pos[:2])

    # -- odometry ----------------------------------------------------------------------------------------------
    def _read_wheel_angles(self) -> np.ndarray:
        states = p.getJointStates(self.body_id, self._wheels, physicsClientId=self._cid)
        return np.array([s[0] for s in states])

    def update_odometry(self) -> WheelOdometry:
        """Integrate the wheel rotation since the last call (call every physics step, or at least every few)."""
        # Four wheels, every physics step: plain floats, not numpy (whose per-call overhead on 4-element arrays
        # was most of this), with numpy's arithmetic kept (a side's mean is (a + b) / 2, as numpy computes it).
        states = p.getJointStates(self.body_id, self._wheels, physicsClientId=self._cid)
        radius = self.params.wheel_radius_m
        before = self._wheel_angles_list
        angles = [s[0] for s in states]
        rolled = [(a - b) * radius for a, b in zip(angles, before)]
        self._wheel_angles_list = angles
        slip = self._slip
        left_w, right_w = [], []
        for d, is_left in zip(rolled, self._is_left_list):
            if slip != (0.0, 0.0):
                # Bullet rolled them at ground speed; the real wheels turned 1 / (1 - slip) as far.
                d = d / (1.0 - (slip[0] if is_left else slip[1]))
            (left_w if is_left else right_w).append(d)
        d_left, d_right = _mean(left_w), _mean(right_w)
        odo = self._odometry
        d_centre = (d_left + d_right) / 2.0
        d_yaw = (d_right - d_left) / self.params.effective_track_m
        # Midpoint heading: exact enough at per-step rates and unbiased for steady turns.
        heading = odo.pose.yaw_rad + d_yaw / 2.0
        pose = Pose2D(odo.pose.x_m + d_centre * math.cos(heading), odo.pose.y_m + d_centre * math.sin(heading),
                      math.remainder(odo.pose.yaw_rad + d_yaw, math.tau))
        self._odometry = WheelOdometry(odo.left_distance_m + d_left, odo.right_distance_m + d_right, pose)
        return self._odometry

    def wheel_odometry(self) -> WheelOdometry:
        """The odometry as of the last `update_odometry()`."""
        return self._odometry


def _mean(values: list[float]) -> float:
    """numpy's mean of a short list of floats, bit for bit (signed zeros too): its reduction starts from the
    first element and adds the pairwise sum of the rest (a plain sum from 0.0 below 8 elements), then divides."""
    rest = 0.0
    for v in values[1:]:
        rest += v
    return (values[0] + rest) / len(values)
