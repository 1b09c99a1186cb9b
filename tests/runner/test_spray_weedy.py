"""Issue 5's spraying acceptance in the closed loop: scenarios/weedy-spray.yaml (12 weeds/m², ~6 % weed cover,
three robots at 0.5 m/s, rendered frames → weed unit → tracker → boom valves, scored against the truth)."""

import pytest

from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

COUNTS = ("weeds_in_band", "weeds_sprayed_right_tank", "weeds_sprayed_wrong_tank", "weeds_missed",
          "crop_plants_passed", "crop_plants_sprayed", "litres_used", "litres_blanket")


@pytest.fixture(scope="module")
def weeds():
    scenario, field = load_scenario("scenarios/weedy-spray.yaml")
    result = run_scenario(scenario, field)
    per_robot = {rid: r["weeds"] for rid, r in result.metrics()["robots"].items()}
    return per_robot, {k: sum(w[k] for w in per_robot.values()) for k in COUNTS}, result


def test_every_robot_drove_its_row_at_half_a_metre_per_second(weeds):
    per_robot, _, result = weeds
    assert result.all_done and len(per_robot) == 3
    assert all(w["band_length_m"] >= 10.0 and w["band_width_m"] == pytest.approx(0.39) for w in per_robot.values())


def test_about_six_percent_weed_cover(weeds):
    per_robot, total, _ = weeds
    area = sum(w["band_length_m"] * w["band_width_m"] for w in per_robot.values())
    cover = sum(w["weed_cover_fraction_in_band"] * w["band_length_m"] * w["band_width_m"] for w in per_robot.values())
    assert 0.05 <= cover / area <= 0.08 and total["weeds_in_band"] >= 80


def test_acceptance_right_tank_crop_and_herbicide(weeds):
    per_robot, total, _ = weeds
    assert total["weeds_sprayed_right_tank"] / total["weeds_in_band"] >= 0.95
    assert total["crop_plants_sprayed"] / total["crop_plants_passed"] <= 0.03
    assert 1.0 - total["litres_used"] / total["litres_blanket"] >= 0.80
    assert total["weeds_in_band"] == total["weeds_sprayed_right_tank"] + total["weeds_sprayed_wrong_tank"] \
        + total["weeds_missed"]
    # No robot sprays the crop or falls far short on its own (20-40 weeds each: one weed is 2.5-5 points).
    assert all(w["crop_sprayed_fraction"] <= 0.03 and w["right_tank_fraction"] >= 0.9 for w in per_robot.values())
