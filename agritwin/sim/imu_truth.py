"""What an IMU strapped to the robot's body really feels: attitude, body rates and specific force.

The accelerometer's specific force is the body's acceleration minus gravity, in the body frame. Bullet's
velocities jump at every wheel contact; a real ADXL345 at 100 Hz output averages over its sample period, so the
acceleration here is the velocity change over that period (a box filter), not one physics step's jolt.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from agritwin.sim._pybullet import p


@dataclass(frozen=True)
class BodyMotion:
    roll_rad: float
    pitch_rad: float
    body_rate_radps: tuple[float, float, float]
    specific_force_mps2: tuple[float, float, float]


class ImuTruth:
    """Fed every physics step with a robot body; gives the motion an IMU at the base would measure."""

    def __init__(self, client: int, body_id: int, *, dt_s: float, gravity_mps2: float,
                 averaging_s: float = 0.01) -> None:
        self._cid, self._body = client, body_id
        self._gravity = np.array([0.0, 0.0, -gravity_mps2])
        self._steps = max(1, int(round(averaging_s / dt_s)))
        self._dt_s = dt_s
        self._velocities: deque[np.ndarray] = deque(maxlen=self._steps + 1)

    def step(self) -> BodyMotion:
        _, orn = p.getBasePositionAndOrientation(self._body, physicsClientId=self._cid)
        linear, angular = p.getBaseVelocity(self._body, physicsClientId=self._cid)
        rot = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        v = np.asarray(linear, dtype=float)
        self._velocities.append(v)
        if len(self._velocities) > 1:
            accel = (v - self._velocities[0]) / ((len(self._velocities) - 1) * self._dt_s)
        else:
            accel = np.zeros(3)
        force = rot.T @ (accel - self._gravity)
        rate = rot.T @ np.asarray(angular, dtype=float)
        roll, pitch, _ = p.getEulerFromQuaternion(orn)
        return BodyMotion(roll_rad=float(roll), pitch_rad=float(pitch),
                          body_rate_radps=tuple(float(x) for x in rate),
                          specific_force_mps2=tuple(float(x) for x in force))
