import math

import numpy as np
import pytest

from agritwin.robot.mission import MissionError
from agritwin.robot.turns import TurnParams, plan_turn
from agritwin.types import Pose2D

P = TurnParams()
START = Pose2D(10.0, 0.0, 0.0)


def goal_for(w_m: float, *, dx_m: float = 0.0) -> Pose2D:
    return Pose2D(START.x_m + dx_m, w_m, math.pi)


def _check_ends(plan, start, goal):
    pts = plan.path.points
    assert np.allclose(pts[0], [start.x_m, start.y_m], atol=1e-9)
    assert np.allclose(pts[-1], [goal.x_m, goal.y_m], atol=1e-9)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert seg.max() <= 2 * P.step_m  # dense, continuous
    assert abs(math.remainder(plan.path.headings_rad[-1] - goal.yaw_rad, 2 * math.pi)) < 1e-9


def test_neighbour_row_gets_a_semicircle_of_half_the_spacing():
    goal = goal_for(0.75)
    plan = plan_turn(START, goal, max_forward_m=2.0, params=P)
    assert plan.kind == "U" and plan.radius_m == pytest.approx(0.375)
    assert plan.forward_extent_m == pytest.approx(0.375, abs=1e-6)
    centre = np.array([START.x_m, 0.375])
    assert np.allclose(np.linalg.norm(plan.path.points - centre, axis=1), 0.375, atol=1e-6)
    _check_ends(plan, START, goal)


def test_rows_further_apart_get_quarter_arcs_and_a_straight():
    goal = goal_for(2.25)
    plan = plan_turn(START, goal, max_forward_m=2.0, params=P)
    assert plan.kind == "U" and plan.radius_m == pytest.approx(P.turn_radius_m)
    assert plan.forward_extent_m == pytest.approx(P.turn_radius_m, abs=1e-6)
    _check_ends(plan, START, goal)


def test_turn_to_the_right_mirrors():
    goal = goal_for(-1.5)
    plan = plan_turn(START, goal, max_forward_m=2.0, params=P)
    assert plan.path.points[:, 1].min() == pytest.approx(-1.5)
    assert plan.path.curvatures_1pm.min() < 0 <= plan.path.curvatures_1pm.max() + 1e-12
    _check_ends(plan, START, goal)


def test_narrow_headland_shrinks_the_radius():
    plan = plan_turn(START, goal_for(1.5), max_forward_m=0.5, params=P)
    assert plan.kind == "U" and plan.radius_m == pytest.approx(0.5)
    assert plan.forward_extent_m <= 0.5 + 1e-9


def test_rows_closer_than_the_smallest_radius_allow_get_an_omega_turn():
    params = TurnParams(turn_radius_m=1.0, min_turn_radius_m=0.6, tight_turn_radius_m=0.1)
    goal = goal_for(0.75)
    plan = plan_turn(START, goal, max_forward_m=3.0, params=params)
    assert plan.kind == "omega"
    x2 = math.sqrt(4 * 0.36 - (0.375 + 0.6) ** 2)
    assert plan.forward_extent_m == pytest.approx(x2 + 0.6, abs=1e-3)
    _check_ends(plan, START, goal)
    # Each arc keeps the minimum radius: |curvature| is 1/r everywhere off the straights.
    k = np.abs(plan.path.curvatures_1pm)
    assert np.allclose(k[k > 0], 1 / 0.6)


def test_too_narrow_for_omega_falls_back_to_a_tight_turn():
    params = TurnParams(turn_radius_m=1.0, min_turn_radius_m=0.6, tight_turn_radius_m=0.1)
    plan = plan_turn(START, goal_for(0.75), max_forward_m=0.3, params=params)
    assert plan.kind == "tight" and plan.radius_m == pytest.approx(0.3)


def test_staggered_row_ends_add_straights():
    goal = goal_for(0.75, dx_m=-0.4)
    plan = plan_turn(START, goal, max_forward_m=2.0, params=P)
    _check_ends(plan, START, goal)
    ahead = goal_for(0.75, dx_m=0.4)
    plan = plan_turn(START, ahead, max_forward_m=2.0, params=P)
    assert plan.forward_extent_m == pytest.approx(0.4 + 0.375, abs=1e-6)
    _check_ends(plan, START, ahead)


def test_impossible_turns_raise():
    with pytest.raises(MissionError):
        plan_turn(START, Pose2D(10.0, 0.75, 0.0), max_forward_m=2.0, params=P)  # same direction
    with pytest.raises(MissionError):
        plan_turn(START, goal_for(0.75), max_forward_m=0.05, params=P)  # no room at all
