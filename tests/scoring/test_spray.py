"""Scoring sprays against the truth on hand-made plants and a straight 1 m drive at 0.5 m/s."""

from __future__ import annotations

import numpy as np
import pytest

from agritwin.robot.sprayer import NozzleParams, SprayInterval
from agritwin.sim.field import KIND_BROAD, KIND_CROP, KIND_NARROW, Plants
from agritwin.scoring.spray import ScoringParams, Trajectory, resample, score_spraying
from agritwin.types import Pose2D

# The four-section boom these cases were laid out on (the default boom has ten narrower sections).
NOZZLE = NozzleParams(section_lateral_m=(-0.32625, -0.22875, 0.22875, 0.32625), footprint_width_m=0.0975,
                      footprint_length_m=0.05, flow_lpm=0.4)  # sections 0.0975 wide; footprint x 0.255..0.305
SPEED = 0.5


def plants(rows):
    """rows: (x, y, radius, kind)."""
    a = np.array(rows, dtype=float)
    n = len(a)
    return Plants(xy=a[:, :2], radius_m=a[:, 2], height_m=np.full(n, 0.05), yaw_rad=np.zeros(n),
                  kind=a[:, 3].astype(np.int8), variant=np.zeros(n, np.int8),
                  row=np.where(a[:, 3] == KIND_CROP, 0, -1).astype(np.int32))


def straight(duration_s=2.0):
    t = np.arange(0.0, duration_s + 1e-9, 0.01)
    return Trajectory(t, np.stack([SPEED * t, np.zeros_like(t)], axis=1), np.zeros_like(t))


def spray(section, tank, start, end):
    return SprayInterval(section, tank, start, end, (0, 0, 0, 0), Pose2D(0, 0, 0), 0.0)


def window(x, r=0.05):
    """When the footprint (0.255..0.305 ahead of the robot) passes over x ± r at 0.5 m/s."""
    return (x - r - 0.305) / SPEED, (x + r - 0.255) / SPEED


def test_right_wrong_missed_and_out_of_band():
    pl = plants([(0.6, 0.23, 0.04, KIND_BROAD),     # under section 2: sprayed broad (right)
                 (0.8, -0.23, 0.04, KIND_NARROW),   # under section 1: sprayed broad (wrong)
                 (1.0, 0.33, 0.04, KIND_NARROW),    # under section 3: never sprayed (missed)
                 (1.0, 0.05, 0.04, KIND_BROAD),     # in the crop strip: out of the band
                 (1.0, 0.60, 0.04, KIND_BROAD)])    # beyond the boom: out of the band
    a, b = window(0.6)
    c, d = window(0.8)
    m = score_spraying(pl, straight(), [spray(2, "broad", a, b), spray(1, "broad", c, d)], nozzle=NOZZLE,
                       params=ScoringParams())
    assert (m["weeds_in_band"], m["weeds_sprayed_right_tank"], m["weeds_sprayed_wrong_tank"], m["weeds_missed"]) \
        == (3, 1, 1, 1)
    assert m["weeds_in_band_broad"] == 1 and m["weeds_in_band_narrow"] == 2
    assert m["right_tank_fraction"] == pytest.approx(1 / 3, abs=1e-4)
    assert "missed_weed_indices" not in m
    d = score_spraying(pl, straight(), [spray(2, "broad", a, b), spray(1, "broad", c, d)], nozzle=NOZZLE,
                       params=ScoringParams(), detail=True)
    assert d["missed_weed_indices"] == [2] and d["wrong_weed_indices"] == [1]


def test_a_spray_that_ends_early_misses_the_weed():
    pl = plants([(0.6, 0.23, 0.04, KIND_BROAD)])
    a, b = window(0.6)
    short = score_spraying(pl, straight(), [spray(2, "broad", a, a + 0.25 * (b - a))], nozzle=NOZZLE,
                           params=ScoringParams())
    assert short["weeds_missed"] == 1


def test_a_weed_across_two_sections_needs_both():
    pl = plants([(0.6, 0.2775, 0.04, KIND_NARROW)])  # on the boundary of sections 2 and 3
    a, b = window(0.6)
    one = score_spraying(pl, straight(), [spray(2, "narrow", a, b)], nozzle=NOZZLE, params=ScoringParams())
    both = score_spraying(pl, straight(), [spray(2, "narrow", a, b), spray(3, "narrow", a, b)], nozzle=NOZZLE,
                          params=ScoringParams())
    assert one["weeds_missed"] == 1 and both["weeds_sprayed_right_tank"] == 1


def test_crop_sprayed_when_a_footprint_touches_its_canopy():
    pl = plants([(0.6, 0.0, 0.13, KIND_CROP), (0.9, 0.10, 0.13, KIND_CROP), (1.5, 1.5, 0.13, KIND_CROP)])
    a, b = window(0.9)
    m = score_spraying(pl, straight(), [spray(2, "broad", a, b)], nozzle=NOZZLE, params=ScoringParams())
    # Plant 2 reaches y = 0.23 > 0.18 (section 2's inner edge): sprayed. Plant 3 is not under the boom at all.
    assert m["crop_plants_passed"] == 2 and m["crop_plants_sprayed"] == 1 and m["crop_sprayed_fraction"] == 0.5


def test_litres_against_blanket_spraying_of_the_band():
    pl = plants([(0.6, 0.23, 0.04, KIND_BROAD)])
    m = score_spraying(pl, straight(2.0), [spray(2, "broad", 0.5, 1.0), spray(0, "narrow", 1.5, 3.0)],
                       nozzle=NOZZLE, params=ScoringParams())
    lps = NOZZLE.flow_lpm / 60
    # The second spray is clipped at the trajectory's end (2 s).
    assert m["litres_by_tank"] == {"broad": pytest.approx(0.5 * lps, abs=1e-5),
                                   "narrow": pytest.approx(0.5 * lps, abs=1e-5)}
    assert m["litres_blanket"] == pytest.approx(4 * 2.0 * lps, abs=1e-5)
    assert m["herbicide_saving_fraction"] == pytest.approx(1 - 1.0 / 8.0, abs=1e-3)
    assert m["band_length_m"] == pytest.approx(1.0) and m["band_width_m"] == pytest.approx(0.39)


def test_a_turned_robot_sprays_where_it_truly_is():
    """The same spray on a robot heading +y: the footprint is rotated with it."""
    t = np.arange(0.0, 2.0 + 1e-9, 0.01)
    traj = Trajectory(t, np.stack([np.zeros_like(t), SPEED * t], axis=1), np.full_like(t, np.pi / 2))
    # Robot frame y = +0.23 (left) is field x = -0.23 when heading +y.
    pl = plants([(-0.23, 0.6, 0.04, KIND_BROAD), (0.23, 0.6, 0.04, KIND_BROAD)])
    a, b = window(0.6)
    m = score_spraying(pl, traj, [spray(2, "broad", a, b)], nozzle=NOZZLE, params=ScoringParams())
    assert m["weeds_in_band"] == 2 and m["weeds_sprayed_right_tank"] == 1 and m["weeds_missed"] == 1


def test_bad_input_is_a_clear_value_error():
    pl = plants([(0.6, 0.23, 0.04, KIND_BROAD)])
    with pytest.raises(ValueError, match="section 7"):
        score_spraying(pl, straight(), [spray(7, "broad", 0, 1)], nozzle=NOZZLE, params=ScoringParams())
    with pytest.raises(ValueError, match="two poses"):
        resample(Trajectory(np.array([0.0]), np.zeros((1, 2)), np.zeros(1)), step_m=0.01)
    r = resample(straight(1.0), step_m=0.01)
    assert len(r.t_s) == 51 and r.t_s[-1] == pytest.approx(1.0)
