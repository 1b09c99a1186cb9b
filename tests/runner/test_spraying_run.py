"""Spot spraying in the closed loop: rendered frames → weed unit → tracker → boom valves, scored against the truth."""

import pytest

from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario


@pytest.fixture(scope="module")
def weeds():
    scenario, field = load_scenario("scenarios/spot-spray.yaml")
    result = run_scenario(scenario, field, duration_s=26.0)
    return result.metrics()["robots"]["r1"]["weeds"], result


def test_weeds_get_their_own_herbicide_and_the_crop_stays_dry(weeds):
    w, _ = weeds
    assert w["weeds_in_band"] >= 8
    assert w["right_tank_fraction"] >= 0.85
    assert w["crop_sprayed_fraction"] <= 0.03


def test_spot_spraying_uses_far_less_than_blanket_and_draws_the_tanks(weeds):
    w, result = weeds
    assert w["herbicide_saving_fraction"] >= 0.8
    used = sum(10.0 - level for level in w["tanks_left_l"].values())
    # The tanks give what the valves were commanded to spray; the score counts the open time inside the recorded
    # trajectory only (a spray still running at the last sample is cut there).
    assert used == pytest.approx(w["litres_used"], rel=0.05) and used > 0
