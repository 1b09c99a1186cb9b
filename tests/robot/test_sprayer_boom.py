"""The narrow-section boom, the mixed-patch rule and the row-offset filter of the spot sprayer (numpy only)."""

import numpy as np
import pytest

from agritwin.robot.sprayer import (MAX_VALVES, NozzleParams, RowOffsetFilter, RowOffsetParams, ScheduleParams,
                                    SpotSprayer, symmetric_boom)
from agritwin.types import Pose2D

FOUR_SECTIONS = NozzleParams(section_lateral_m=(-0.32625, -0.22875, 0.22875, 0.32625), footprint_width_m=0.0975,
                             footprint_length_m=0.05, flow_lpm=0.4)
SCHEDULE = ScheduleParams(commit_horizon_s=10.0)


class Track:
    def __init__(self, xy, kinds=("broad",), radius=0.04, id_=0):
        self.id, self.xy, self.kinds, self.radius_m = id_, np.asarray(xy, float), tuple(kinds), radius
        self.kind = self.kinds[0]


def test_symmetric_boom_tiles_the_inter_row_half_on_each_side():
    lateral, width = symmetric_boom(inner_edge_m=0.18, outer_edge_m=0.375, sections_per_side=5)
    assert width == pytest.approx(0.039) and len(lateral) == 10
    assert lateral == pytest.approx(tuple(sorted(lateral)))        # right side first, outermost first
    edges = np.sort(np.concatenate([np.array(lateral) - width / 2, np.array(lateral) + width / 2]))
    assert edges[0] == pytest.approx(-0.375) and edges[-1] == pytest.approx(0.375)
    assert np.abs(lateral).min() - width / 2 == pytest.approx(0.18)
    assert NozzleParams().section_lateral_m == pytest.approx(lateral)
    with pytest.raises(ValueError, match="inner edge"):
        symmetric_boom(inner_edge_m=0.3, outer_edge_m=0.2, sections_per_side=4)


def test_sixteen_sections_of_two_tanks_fill_the_32_bit_mask_and_no_more():
    lateral, width = symmetric_boom(inner_edge_m=0.18, outer_edge_m=0.375, sections_per_side=8)
    n = NozzleParams(section_lateral_m=lateral, footprint_width_m=width)
    assert MAX_VALVES == 32 and max(n.valve(s, t) for s in range(16) for t in n.tanks) == 31
    lateral, width = symmetric_boom(inner_edge_m=0.18, outer_edge_m=0.375, sections_per_side=9)
    with pytest.raises(ValueError, match="32 valves"):
        NozzleParams(section_lateral_m=lateral, footprint_width_m=width)


def sprayed_width_and_litres(nozzle: NozzleParams, weed_y: float) -> tuple[float, float]:
    sp = SpotSprayer(nozzle, SCHEDULE, {"broad": 1.0, "narrow": 1.0})
    cmds = sp.schedule([Track([1.0, weed_y])], t_s=0.0, pose=Pose2D(0.0, 0.0, 0.0), speed_mps=0.5)
    fp = nozzle.footprints()[[c.section for c in cmds]]
    return float(fp[:, 3].max() - fp[:, 2].min()), sum(i.litres for i in sp.log)


def test_narrow_sections_spray_a_weed_with_far_less_herbicide_at_the_same_rate():
    """An 8 cm weed in the middle of a 9.75 cm section's neighbour pair: the four-section boom opens 19.5 cm, the
    default boom three or four 3.9 cm sections; same litres per sprayed square metre."""
    for y in (0.2775, 0.25, 0.31):
        wide_m, wide_l = sprayed_width_and_litres(FOUR_SECTIONS, y)
        narrow_m, narrow_l = sprayed_width_and_litres(NozzleParams(), y)
        assert narrow_m <= 0.08 + 2 * 0.039 + 1e-9 and narrow_m < wide_m
        assert narrow_l < 0.75 * wide_l
    rate = [n.flow_lpm / n.footprint_width_m for n in (FOUR_SECTIONS, NozzleParams())]
    assert rate[0] == pytest.approx(rate[1])


def test_a_mixed_track_gets_both_herbicides_on_the_same_sections():
    sp = SpotSprayer(NozzleParams(), SCHEDULE, {"broad": 1.0, "narrow": 1.0})
    cmds = sp.schedule([Track([1.0, -0.26], kinds=("broad", "narrow"))], t_s=0.0, pose=Pose2D(0.0, 0.0, 0.0),
                       speed_mps=0.5)
    by_tank = {t: sorted(c.section for c in cmds if c.tank == t) for t in ("broad", "narrow")}
    assert by_tank["broad"] == by_tank["narrow"] and by_tank["broad"]
    assert len({c.valve for c in cmds}) == len(cmds)


def test_a_weed_just_outside_the_band_edge_is_still_sprayed_within_the_tolerance():
    # Track 5 mm inside the crop strip (inner edge 0.18 m): sprayed with the tolerance, left alone without.
    for tol, expected in ((0.01, True), (0.0, False)):
        sp = SpotSprayer(NozzleParams(), ScheduleParams(commit_horizon_s=10.0, band_tolerance_m=tol),
                         {"broad": 1.0, "narrow": 1.0})
        cmds = sp.schedule([Track([1.0, 0.175], radius=0.03)], t_s=0.0, pose=Pose2D(0.0, 0.0, 0.0), speed_mps=0.5)
        assert bool(cmds) is expected


def test_row_offset_filter_ignores_frames_locked_on_another_row():
    f = RowOffsetFilter(RowOffsetParams(limit_m=0.1, window=5))
    assert f.update(None) == 0.0
    for off in (0.02, 0.01, -0.79, 0.03, None, 0.62, 0.02):
        est = f.update(off)
    assert est == pytest.approx(0.02)
    # A real sustained shift (the robot drifted 6 cm) is followed within the window.
    for _ in range(3):
        est = f.update(0.06)
    assert est == pytest.approx(0.06)
