import math

import numpy as np

from agritwin.hal.board import STANDARD_GRAVITY_MPS2
from agritwin.hal.protocol import FrameDecoder, MsgType
from agritwin.hal.samples import TruthState
from agritwin.hal.sim_imu import SimImu, SimImuParams, unpack_counts

SECONDS = 60.0
TOLERANCE = 0.10


def raw_counts(params: SimImuParams, truth_fn, seconds: float, seed: int = 1) -> np.ndarray:
    imu = SimImu(params, rng=np.random.default_rng(seed))
    dec = FrameDecoder()
    frames = []
    for k in range(int(seconds * 10)):
        frames += dec.feed(imu.feed(truth_fn(k * 0.1)))
    assert all(f.msg_type == MsgType.IMU for f in frames) and dec.stats.lost == 0
    return np.array([unpack_counts(f.payload) for f in frames], dtype=float)


def sheppard_std(counts: np.ndarray) -> np.ndarray:
    # The variance of integer counts includes the 1/12 LSB² of rounding (Sheppard's correction removes it).
    return np.sqrt(np.maximum(counts.var(axis=0, ddof=1) - 1.0 / 12.0, 0.0))


def test_noise_and_bias_from_raw_counts_match_the_datasheet_values_within_10_percent():
    p = SimImuParams()
    c = raw_counts(p, lambda t: TruthState(stamp_s=t, x_m=0, y_m=0, yaw_rad=0), SECONDS)
    assert len(c) == round((SECONDS - 0.1) * p.rate_hz) + 1  # every 100 Hz tick up to the last feed at 59.9 s
    gyro, accel = c[:, 1:4], c[:, 4:7]
    g, a = p.gyro, p.accel
    gyro_bias_dps = gyro.mean(axis=0) / g.lsb_per_dps
    np.testing.assert_allclose(gyro_bias_dps, g.bias_dps, rtol=TOLERANCE)
    np.testing.assert_allclose(sheppard_std(gyro) / g.lsb_per_dps, g.noise_std_dps, rtol=TOLERANCE)
    accel_g = accel.mean(axis=0) * a.g_per_lsb - np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(accel_g * 1e3, a.bias_mg, rtol=TOLERANCE)
    np.testing.assert_allclose(sheppard_std(accel) * a.g_per_lsb, a.noise_std_g, rtol=TOLERANCE)
    noise_density_ug = sheppard_std(accel) * a.g_per_lsb / math.sqrt(a.bandwidth_hz) * 1e6
    np.testing.assert_allclose(noise_density_ug, [290, 290, 430], rtol=TOLERANCE)


def test_motion_appears_on_the_right_axes_and_saturates_at_the_range():
    p = SimImuParams()
    yaw_rate = math.radians(30.0)
    c = raw_counts(p, lambda t: TruthState(stamp_s=t, x_m=0, y_m=0, yaw_rad=0, speed_mps=0.5,
                                           yaw_rate_radps=yaw_rate, accel_fwd_mps2=0.2), 5.0)
    gz_dps = c[:, 3].mean() / p.gyro.lsb_per_dps - p.gyro.bias_dps[2]
    assert abs(gz_dps - 30.0) < 0.1
    ax, ay = c[:, 4].mean() * p.accel.g_per_lsb, c[:, 5].mean() * p.accel.g_per_lsb
    assert abs(ax - p.accel.bias_mg[0] / 1e3 - 0.2 / STANDARD_GRAVITY_MPS2) < 2e-3
    assert abs(ay - p.accel.bias_mg[1] / 1e3 - 0.5 * yaw_rate / STANDARD_GRAVITY_MPS2) < 2e-3
    fast = raw_counts(p, lambda t: TruthState(stamp_s=t, x_m=0, y_m=0, yaw_rad=0, yaw_rate_radps=math.radians(3000)), 0.5)
    assert fast[:, 3].max() == 2000 * 14.375
    assert np.all(np.diff(fast[:, 0]) == 10_000)  # board µs at 100 Hz
