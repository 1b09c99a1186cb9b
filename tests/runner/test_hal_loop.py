"""The on-board loop through its HAL: the same run with the real drivers on the wire and with direct values."""

import pytest

from agritwin.errors import ScenarioError
from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

DURATION_S = 20.0


@pytest.fixture(scope="module")
def both():
    scenario, field = load_scenario("scenarios/gnss-ekf.yaml")
    assert scenario.transport == "wire"
    wire = run_scenario(scenario, field, duration_s=DURATION_S).metrics()["robots"]["r1"]
    direct_scenario = scenario.model_copy(update={"transport": "direct"})
    direct = run_scenario(direct_scenario, field, duration_s=DURATION_S).metrics()["robots"]["r1"]
    return wire, direct


def test_wire_and_direct_give_cross_track_errors_within_10_percent(both):
    wire, direct = both
    assert wire["samples"] > 150 and direct["samples"] > 150
    for key in ("cte_rms_m", "cte_p95_m"):
        assert abs(wire[key] - direct[key]) <= 0.10 * direct[key], (key, wire[key], direct[key])


def test_the_loop_steers_on_the_estimator_and_it_stays_close(both):
    for m in both:
        # 5 Hz GPS with 0.5 m noise, fused with gyro and wheel odometry.
        assert m["pose_estimate_rms_m"] is not None and m["pose_estimate_rms_m"] < 0.3
        assert m["cte_rms_m"] < 0.03 and m["plants_damaged"] == 0


@pytest.mark.parametrize("hal, expected", [
    ({"imu": {"driver": "usb"}, "gps": {"driver": "sim"}}, "robots[0]: hal.imu.driver: unknown driver 'usb'"),
    ({"gps": {"driver": "sim"}}, "robots[0]: hal.imu: a simulated robot needs {driver: sim}"),
    ({"imu": {"driver": "sim"}, "gps": {"driver": "sim", "rate_hz": -1}}, "robots[0]: hal.gps.rate_hz"),
    ({"imu": {"driver": "sim"}, "gps": {"driver": "sim"}, "drive": {"driver": "sim"}}, "hal.drive: the simulation"),
])
def test_bad_robot_hal_is_one_line_naming_the_key(tmp_path, hal, expected):
    import yaml

    data = yaml.safe_load(open("scenarios/gnss-ekf.yaml"))
    data["robots"][0]["hal"] = hal
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert expected in str(info.value) and str(path) in str(info.value) and "\n" not in str(info.value)


def test_without_gps_the_estimator_dead_reckons_on_gyro_and_wheels(tmp_path):
    """A robot with an IMU and no GPS: the estimator runs on gyro + wheel distance alone, in a field without a WGS84
    origin too, and the loop still follows its row on vision."""
    import yaml

    data = yaml.safe_load(open("scenarios/gnss-ekf.yaml"))
    data["robots"][0]["hal"] = {"imu": {"driver": "sim"}}
    data["transport"] = "direct"
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    scenario, field = load_scenario(path)
    field = field.model_copy(update={"origin_wgs84": None})
    m = run_scenario(scenario, field, duration_s=10.0).metrics()["robots"]["r1"]
    assert m["samples"] > 80 and m["cte_rms_m"] < 0.03 and m["plants_damaged"] == 0
    # Dead reckoning drifts (the gyro's bias is learnt only while the robot stands still): decimetres over 5 m.
    assert m["pose_estimate_rms_m"] is not None and m["pose_estimate_rms_m"] < 0.3
