"""Roll and pitch on board from the simulated 3-D IMU (datasheet errors on) on rough ground, against the physics.

The filter's time constant and jolt gate were chosen on seeds 0 and 1 of this drive (scripts in docs/terrain.md);
this test drives seed 2, which they were not chosen on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agritwin.hal.samples import ImuSample, TruthState
from agritwin.robot.attitude import AttitudeEstimator, AttitudeParams, STANDARD_GRAVITY_MPS2
from agritwin.types import Pose2D

ROUGH = {"roughness": {"rms_m": 0.015, "wavelength_min_m": 0.25, "wavelength_max_m": 1.0},
         "resolution_m": 0.04, "margin_m": 0.5}


def _rough_drive(seed: int, *, drive_s: float = 8.0, still_s: float = 2.0):
    """(estimated − true roll, pitch) in degrees at every IMU sample after the first second of driving."""
    from agritwin.hal.sim_direct import DirectImu
    from agritwin.hal.sim_imu import SimImuParams
    from agritwin.sim.field import build_field
    from agritwin.sim.field_spec import FieldSpec
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.world import World

    spec = FieldSpec(name="rough", perimeter=[(-1.5, -1.5), (7.0, -1.5), (7.0, 1.5), (-1.5, 1.5)],
                     rows={"count": 1, "length_m": 1.0, "start": [5.5, 1.0]}, weeds={"density_per_m2": 0},
                     terrain=ROUGH)
    field = build_field(spec, rng=np.random.default_rng(seed), seed=seed)
    imu_params = SimImuParams(datasheet_errors=True)
    offsets = tuple(b * 1e-3 * STANDARD_GRAVITY_MPS2 for b in imu_params.accel.bias_mg)
    errors = []
    with World(field, LightingSpec()) as world:
        robot = world.add_robot("r1", Pose2D(0.0, 0.0, 0.0))
        world.step(240)  # land on the wheels first, as build_sim settles its robots
        t0 = world.time_s
        imu = DirectImu(imu_params, rng=np.random.default_rng(seed + 100))
        est = AttitudeEstimator(AttitudeParams(accel_offset_mps2=offsets))
        last_d, last_v = robot.wheel_odometry().distance_m, 0.0
        for tick in range(int((still_s + drive_s) * 10)):
            moving = tick >= still_s * 10
            robot.set_velocity_command(0.5 if moving else 0.0, 0.0)
            # What the on-board robot knows of its own acceleration: its wheel speed's change per 10 Hz tick.
            d = robot.wheel_odometry().distance_m
            v = (d - last_d) / 0.1
            accel, last_d, last_v = (v - last_v) / 0.1, d, v
            for _ in range(24):
                world.step()
                m = robot.motion
                pose = robot.pose()
                imu.feed(TruthState(stamp_s=world.time_s - t0, x_m=pose.x_m, y_m=pose.y_m, yaw_rad=pose.yaw_rad,
                                    roll_rad=m.roll_rad, pitch_rad=m.pitch_rad, body_rate_radps=m.body_rate_radps,
                                    specific_force_mps2=m.specific_force_mps2))
                samples = imu.read()
                if samples:
                    est.update(samples, forward_accel_mps2=accel, stationary=not moving)
                    if tick >= (still_s + 1.0) * 10:
                        errors.append((math.degrees(est.roll_rad - m.roll_rad),
                                       math.degrees(est.pitch_rad - m.pitch_rad)))
    return np.array(errors)


def test_roll_and_pitch_within_half_a_degree_rms_on_rough_ground():
    errors = _rough_drive(2)
    rms = np.sqrt((errors ** 2).mean(axis=0))
    assert rms[0] < 0.5 and rms[1] < 0.5, f"roll, pitch rms {rms} deg"


def _sample(t_s: float, accel, gyro=(0.0, 0.0, 0.0)) -> ImuSample:
    return ImuSample(stamp_s=t_s, board_time_us=int(round(t_s * 1e6)), gyro_radps=gyro, accel_mps2=accel,
                     temperature_c=25.0, seq=0)


def test_a_still_tilted_imu_converges_to_its_tilt_and_learns_its_gyro_bias():
    roll, pitch = math.radians(4.0), math.radians(-3.0)
    g = STANDARD_GRAVITY_MPS2
    accel = (g * math.sin(pitch) * -1.0, g * math.sin(roll) * math.cos(pitch), g * math.cos(roll) * math.cos(pitch))
    bias = (0.01, -0.008, 0.0)
    est = AttitudeEstimator()
    est.update([_sample(k / 100, accel, bias) for k in range(200)], stationary=True)
    est.update([_sample(2 + k / 100, accel, bias) for k in range(3000)])
    assert math.degrees(est.roll_rad) == pytest.approx(4.0, abs=0.05)
    assert math.degrees(est.pitch_rad) == pytest.approx(-3.0, abs=0.05)
    np.testing.assert_allclose(est.gyro_bias_radps[:2], bias[:2], atol=2e-4)
    # Standing on a steady slope the attitude relative to the ground goes to zero.
    rel = est.relative_at(32.0)
    assert abs(rel[0]) < math.radians(0.05) and abs(rel[1]) < math.radians(0.05)
