"""The farm's map is not the field: missions carry the planned rows, metrics say how far those were from the planted
ones. No PyBullet."""

import numpy as np
import pytest

from agritwin.config import SCENARIOS_DIR
from agritwin.fleet.mirror.field_layout import run_field
from agritwin.runner.simrun import build_missions, map_error_rms
from agritwin.scenario import load_scenario
from agritwin.sim.field import build_field


@pytest.fixture(scope="module")
def straight():
    scenario, spec = load_scenario(SCENARIOS_DIR / "straight.yaml")
    return scenario, build_field(spec, rng=np.random.default_rng(3), seed=3)


def test_missions_carry_the_planned_rows_not_the_planted_ones(straight):
    scenario, fm = straight
    legs = build_missions(scenario, fm)["r1"].legs
    for k, leg in enumerate(legs):
        planned = fm.planned_rows[leg.row_id].centerline
        assert np.array_equal(leg.centerline, planned if k % 2 == 0 else planned[::-1])
        assert not np.allclose(leg.centerline, fm.rows[leg.row_id].centerline[:: 1 if k % 2 == 0 else -1], atol=1e-3)


def _samples(fm, row, xy):
    # (time, robot, x, y, yaw, ..., mode, row_id, cte, heading): the fields map_error_rms reads.
    return [(0.0, "r1", x, y, 0.0, None, None, None, 0.5, 0.0, "row", row, 0.0, 0.0) for x, y in xy]


def test_map_error_is_the_planned_to_planted_distance_where_the_robot_drove(straight):
    _, fm = straight
    planted = fm.rows[2].centerline
    along = planted[20:-20:10]
    expected = np.sqrt(np.mean(np.square(along[:, 1] - np.interp(along[:, 0], *fm.planned_rows[2].centerline.T))))
    # A robot 5 cm beside the planted row sees the same map error as one on it.
    got = map_error_rms(fm, _samples(fm, 2, along + [0.0, 0.05]))
    assert got == pytest.approx(expected, abs=2e-4) and got > 0.003
    assert map_error_rms(fm, []) is None


@pytest.mark.parametrize("path", sorted(SCENARIOS_DIR.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_scenario_has_its_map_off_its_field(path):
    scenario, spec = load_scenario(path)
    fm = run_field(spec, scenario.seed)  # the field the scenario's run works in
    rows = {row for r in scenario.robots for row in (r.rows or [r.start_row])}
    for row in rows:
        on_row = [(0.0, "r1", x, y) + (None,) * 7 + (row, 0.0, 0.0) for x, y in fm.rows[row].centerline[5:-5]]
        assert 0.002 < map_error_rms(fm, on_row) < 0.15, (path.stem, row)


def test_on_board_start_pose_is_the_planned_row_start_not_the_planted_one(straight):
    from agritwin.sim.field import row_pose
    from agritwin.sim.setup import believed_start_pose

    scenario, fm = straight
    spec = scenario.robots[0]
    believed = believed_start_pose(fm, spec)
    on_map = row_pose(fm.planned_rows[spec.start_row], spec.start_along_m, offset_m=spec.start_offset_m,
                      heading_offset_rad=np.radians(spec.start_heading_deg))
    truth = row_pose(fm.rows[spec.start_row], spec.start_along_m, offset_m=spec.start_offset_m,
                     heading_offset_rad=np.radians(spec.start_heading_deg))
    assert believed == on_map
    # The sowing error separates what the robot believes from where the world places it.
    assert np.hypot(believed.x_m - truth.x_m, believed.y_m - truth.y_m) > 1e-3
