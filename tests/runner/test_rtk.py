"""The RTK position reports headland traffic is cleared on: noise, latency carried by odometry, outages."""

import math

import numpy as np
import pytest

from agritwin.errors import ProtocolError
from agritwin.runner.rtk import RtkParams, RtkReporter
from agritwin.types import Pose2D

DT_S = 0.1


def _drive(params, *, seconds=60.0, odometry_bias=0.0, seed=0):
    """A robot driving along x at 0.5 m/s; its estimate drifts sideways by odometry_bias per metre."""
    rtk = RtkReporter(params, rng=np.random.default_rng(seed), duration_s=seconds)
    out = []
    for k in range(int(seconds / DT_S)):
        t = k * DT_S
        truth = Pose2D(0.5 * t, 0.0, 0.0)
        estimate = Pose2D(0.5 * t, odometry_bias * 0.5 * t, 0.0)
        out.append((t, truth, rtk.step(t, truth, estimate)))
    return rtk, out


def test_reports_are_centimetre_close_and_their_bound_covers_them():
    _, out = _drive(RtkParams(outage_interval_s=1e9), odometry_bias=0.05)
    err = np.array([math.hypot(r.x_m - truth.x_m, r.y_m - truth.y_m) for t, truth, r in out if t > 1.0])
    bounds = np.array([r.error_bound_m for t, _, r in out if t > 1.0])
    assert 0.01 < np.sqrt(np.mean(err ** 2)) < 0.05
    assert np.mean(err <= bounds) > 0.98
    # The fix is late by the latency, but the report is carried to now: no lag of 0.05 m (0.5 m/s × 0.1 s) along x.
    along = np.array([r.x_m - truth.x_m for t, truth, r in out if t > 1.0])
    assert abs(along.mean()) < 0.01


def test_an_outage_ages_the_fix_and_widens_the_bound():
    params = RtkParams(outage_interval_s=1e9)
    rtk = RtkReporter(params, rng=np.random.default_rng(0))
    rtk.outages_s = ((10.0, 20.0),)
    reports = {}
    for k in range(300):
        t = k * DT_S
        pose = Pose2D(0.5 * t, 0.0, 0.0)
        reports[round(t, 1)] = rtk.step(t, pose, Pose2D(pose.x_m, 0.01 * pose.x_m, 0.0))
    inside, after = reports[19.5], reports[25.0]
    assert inside.fix_age_s > 9.0 and inside.error_bound_m > params.fix_bound_m + 0.02 * 4.5
    assert after.fix_age_s < 0.25 and after.error_bound_m < params.fix_bound_m + 0.01


def test_same_seed_same_reports_and_outages_drawn_from_it():
    a, ra = _drive(RtkParams(outage_interval_s=5.0), seed=4)
    b, rb = _drive(RtkParams(outage_interval_s=5.0), seed=4)
    assert a.outages_s == b.outages_s and len(a.outages_s) >= 2
    assert [r for _, _, r in ra] == [r for _, _, r in rb]


def test_bad_parameters_are_refused():
    with pytest.raises(ProtocolError, match="rtk"):
        RtkParams(outage_min_s=5.0, outage_max_s=1.0)
