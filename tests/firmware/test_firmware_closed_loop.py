"""`transport: firmware`: the gnss-ekf scenario with the robot's board running the real sketch in simavr."""

import pytest

from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

# 12 s of the row (the first 6 m, GPS and gyro fused from the start): 120 control ticks, 40 % cheaper than 20 s.
DURATION_S = 12.0


@pytest.fixture(scope="module")
def both(firmware_built):
    scenario, field = load_scenario("scenarios/gnss-ekf.yaml")
    runs = {}
    for transport in ("direct", "firmware"):
        s = scenario.model_copy(update={"transport": transport})
        runs[transport] = run_scenario(s, field, duration_s=DURATION_S).metrics()["robots"]["r1"]
    return runs


def test_firmware_and_direct_give_cross_track_errors_within_10_percent(both):
    firmware, direct = both["firmware"], both["direct"]
    assert firmware["samples"] > 90 and direct["samples"] > 90
    for key in ("cte_rms_m", "cte_p95_m"):
        assert abs(firmware[key] - direct[key]) <= 0.10 * direct[key], (key, firmware[key], direct[key])
    assert firmware["plants_damaged"] == 0 and firmware["pose_estimate_rms_m"] < 0.3
