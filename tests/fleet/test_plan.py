"""The issue's acceptance on whole fields: every crop row assigned once, rows parallel to the row direction, no
waypoint outside the field or in an obstacle, balanced robots, byte-identical JSON."""

import json
import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point

from agritwin.errors import ScenarioError
from agritwin.fleet.plan import plan_dict, plan_field, plan_json
from agritwin.scenario import load_field_spec

POND = "assets/fields/pond-field.yaml"
FIELDS = {
    "pond": (POND, None),
    "pond-fill": (POND, {"rows": {"fill": True}}),
    # The simulator's band (count × length_m from start) must still lie in the field; the planner fills it all.
    "pond-fill-30deg": (POND, {"rows": {"fill": True, "direction_deg": 30.0, "start": [3.0, -2.0], "count": 2,
                                        "length_m": 10.0}}),
    "demo": ("assets/fields/demo-6rows.yaml", None),
    "hectare": ("assets/fields/hectare.yaml", None),
}


def spec_of(name):
    path, overrides = FIELDS[name]
    return load_field_spec(path, overrides)


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("robots", [1, 3, 5])
def test_acceptance(name, robots):
    spec = spec_of(name)
    plan = plan_field(spec, robots=robots)
    d = plan_dict(plan)
    # Every row piece assigned exactly once.
    assigned = [i for r in d["robots_plan"] for i in r["rows"]]
    assert sorted(assigned) == [r["id"] for r in d["rows"]]
    # Explicit rows: every crop row of the field is in the plan; its pieces never overlap.
    if not spec.rows.fill:
        assert {r["crop_row"] for r in d["rows"]} == set(range(spec.rows.count))
    # Rows parallel to the row direction.
    a = math.radians(spec.rows.direction_deg)
    for r in d["rows"]:
        dx, dy = np.subtract(r["end"], r["start"])
        assert abs(-math.sin(a) * dx + math.cos(a) * dy) < 2e-3 and math.cos(a) * dx + math.sin(a) * dy > 0
        assert math.hypot(dx, dy) == pytest.approx(r["length_m"], abs=2e-3)
    # No waypoint outside the field, in the headland, or in an obstacle (or its margin).
    inner = plan.area.inner.buffer(2e-3)
    for r in d["robots_plan"]:
        for wp in r["waypoints"]:
            p = Point(wp["xy"])
            assert inner.contains(p) and plan.area.field.contains(p)
            assert all(o.distance(p) >= spec.headland_width_m - 2e-3 for o in plan.area.obstacles)
    # No row passes through an obstacle.
    for r in d["rows"]:
        assert all(not LineString([r["start"], r["end"]]).intersects(o) for o in plan.area.obstacles)
    # Balance: the longest robot within 10 % of total/N, or of the longest single row, when there are enough rows
    # to share (6 rows for 5 robots cannot be: one robot does two; see test_few_rows_for_many_robots).
    longest_row = max(r["length_m"] for r in d["rows"])
    if len(d["rows"]) >= 4 * robots:
        assert d["makespan_m"] <= 1.10 * max(d["total_m"] / robots, longest_row) + 1e-6
    assert d["makespan_m"] == max(r["path_length_m"] for r in d["robots_plan"])
    assert len(d["robots_plan"]) == robots


def test_lawnmower_order_alternates_within_each_robot():
    d = plan_dict(plan_field(spec_of("pond"), robots=3))
    for r in d["robots_plan"]:
        assert all(a != b for a, b in zip(r["forward"], r["forward"][1:]))
        kinds = [w["kind"] for w in r["waypoints"]]
        assert kinds == ["entry", "exit"] * len(r["rows"])


def test_one_robot_per_row_when_there_are_as_many_robots_as_rows():
    spec = spec_of("demo")
    d = plan_dict(plan_field(spec, robots=spec.rows.count))
    assert [len(r["rows"]) for r in d["robots_plan"]] == [1] * spec.rows.count
    assert d["makespan_m"] == pytest.approx(spec.rows.length_m)


@pytest.mark.parametrize("robots", [4, 5])
def test_few_rows_for_many_robots_the_best_is_two_rows_and_a_turn(robots):
    d = plan_dict(plan_field(spec_of("demo"), robots=robots))
    assert d["makespan_m"] == pytest.approx(2 * 20.0 + math.pi * 0.375, abs=2e-3)
    assert sorted(len(r["rows"]) for r in d["robots_plan"]) == sorted([2] * (6 - robots) + [1] * (2 * robots - 6))


def test_the_pond_and_the_notch_cut_rows_into_pieces_per_cell():
    d = plan_dict(plan_field(spec_of("pond"), robots=2))
    pieces_per_row = np.bincount([r["crop_row"] for r in d["rows"]])
    assert pieces_per_row.max() >= 3 and pieces_per_row.min() == 1  # past both obstacles: 3 pieces; clear rows: 1
    assert len(d["cells"]) >= 5
    plan = plan_field(spec_of("pond"), robots=2)
    for piece in plan.pieces:
        mid = plan.piece_xy(piece).mean(axis=0)
        assert plan.cells[piece.cell].buffer(1e-6).contains(Point(mid))


def test_wgs84_waypoints_follow_the_origin():
    d = plan_dict(plan_field(spec_of("pond"), robots=2))
    r = d["rows"][0]
    lat0, lon0 = 47.3990, 8.5470
    # Local metres → degrees near 47.4° N: 1 m north ≈ 1/111 190 deg, 1 m east ≈ 1/75 300 deg.
    assert r["start_wgs84"][0] == pytest.approx(lat0 + r["start"][1] / 111190.0, abs=2e-7)
    assert r["start_wgs84"][1] == pytest.approx(lon0 + r["start"][0] / 75300.0, abs=2e-7)
    no_origin = spec_of("pond").model_copy(update={"origin_wgs84": None})
    assert "start_wgs84" not in plan_dict(plan_field(no_origin, robots=2))["rows"][0]


def test_same_input_gives_byte_identical_json():
    a = plan_json(plan_field(spec_of("pond-fill-30deg"), robots=4))
    b = plan_json(plan_field(spec_of("pond-fill-30deg"), robots=4))
    assert a == b and json.loads(a)["robots"] == 4
    assert a != plan_json(plan_field(spec_of("pond-fill-30deg"), robots=3))


def test_fields_the_planner_cannot_cover_are_rejected():
    with pytest.raises(ScenarioError, match="rows.shape"):
        plan_field(load_field_spec("assets/fields/demo-6rows.yaml", {"rows": {"shape": "sine"}}), robots=2)
    with pytest.raises(ScenarioError, match="robots"):
        plan_field(spec_of("demo"), robots=0)
