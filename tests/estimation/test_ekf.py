import math

import numpy as np
import pytest

from agritwin.estimation.ekf import (EkfParams, ekf_predict, ekf_update_position, ekf_update_stationary,
                                     initial_state)

from .trajectory import drive

WARM_UP_S = 5.0


@pytest.mark.parametrize("seed", [0, 1])
def test_position_error_below_0_3_m_rms_with_5_hz_gps_of_0_5_m_noise(seed):
    run = drive(duration_s=60.0, seed=seed)
    err = np.linalg.norm(run.truth_xy - run.est_xy, axis=1)
    rms = float(np.sqrt(np.mean(err[run.t_s >= WARM_UP_S] ** 2)))
    assert rms < 0.3, rms
    # Raw GPS alone would be 0.5·√2 ≈ 0.71 m RMS: the filter does better than its best input.
    assert rms < 0.5 * math.sqrt(2) / 2


@pytest.mark.parametrize("seed, outage", [(0, (40.0, 50.0)), (1, (40.0, 50.0)), (2, (24.0, 34.0))])
def test_a_10_s_gps_outage_at_0_5_mps_drifts_less_than_0_5_m(seed, outage):
    # (24, 34) covers the 0.3 rad/s turn: heading errors hurt most there.
    duration_s = outage[1] + 5.0
    run = drive(duration_s=duration_s, outages_s=(outage,), seed=seed)
    err = np.linalg.norm(run.truth_xy - run.est_xy, axis=1)
    inside = (run.t_s >= outage[0]) & (run.t_s < outage[1])
    start_err = err[np.searchsorted(run.t_s, outage[0])]
    assert err[inside].max() < 0.5 and err[inside].max() - start_err < 0.5, (err[inside].max(), start_err)
    # The outage is real: no fix was accepted while it lasted (5 Hz · 10 s of fixes missing).
    assert run.estimator.gps_accepted <= 5 * (duration_s - 10) + 1
    bias_deg = math.degrees(run.estimator.state.gyro_bias_radps)
    assert abs(bias_deg - 0.8) < 0.1   # the simulated ITG-3200's z bias


def test_noise_free_prediction_follows_an_arc_exactly():
    p = EkfParams()
    s = initial_state(0, 0, 0, position_sigma_m=0.1, yaw_sigma_rad=0.1, bias_sigma_radps=0.01)
    steps, v, dt = 1000, 0.5, 0.01
    rate = math.pi / (steps * dt)                # half a circle in `steps`
    for _ in range(steps):
        s = ekf_predict(s, distance_m=v * dt, yaw_rate_radps=rate, dt_s=dt, params=p)
    radius = v / rate
    assert abs(s.x_m) < 1e-3 and abs(s.y_m - 2 * radius) < 1e-3 and abs(abs(s.yaw_rad) - math.pi) < 1e-9
    assert np.all(np.linalg.eigvalsh(s.cov) > 0)


def test_an_outlier_fix_is_gated_and_standstill_teaches_the_bias():
    p = EkfParams()
    s = initial_state(0, 0, 0, position_sigma_m=0.2, yaw_sigma_rad=0.05, bias_sigma_radps=math.radians(2))
    jumped, ok = ekf_update_position(s, east_m=15.0, north_m=0.0, params=p)
    assert not ok and jumped is s
    near, ok = ekf_update_position(s, east_m=0.3, north_m=0.0, params=p)
    assert ok and 0.0 < near.x_m < 0.3
    for _ in range(50):
        s = ekf_update_stationary(s, yaw_rate_radps=math.radians(0.8), params=p)
    assert abs(math.degrees(s.gyro_bias_radps) - 0.8) < 0.02 and s.x_m == 0.0
