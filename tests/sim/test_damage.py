"""Geometric crop damage: which plants a wheel's footprint covers."""

import numpy as np
import pytest

from agritwin.sim.damage import DamageParams, count_new_damage

WHEELS = np.array([[0.25, 0.375], [0.25, -0.375], [-0.25, 0.375], [-0.25, -0.375]])


def _damage(plants, radii, damaged=None, **kw):
    plants = np.asarray(plants, dtype=float)
    damaged = np.zeros(len(plants), bool) if damaged is None else np.asarray(damaged)
    return count_new_damage(WHEELS, plants, np.asarray(radii, dtype=float), damaged, params=DamageParams(), **kw)


def test_plant_under_a_wheel_is_damaged_and_plant_in_the_row_between_the_wheels_is_not():
    hits = _damage([[0.25, 0.38], [0.25, 0.0], [-0.25, 0.0]], [0.1, 0.1, 0.1])
    assert hits.tolist() == [0]


def test_reach_is_half_the_tyre_plus_a_fraction_of_the_plant_radius():
    # reach = 0.04 + 0.5 * 0.1 = 0.09 m from the wheel centre
    hits = _damage([[0.25, 0.375 - 0.089], [0.25, 0.375 - 0.091], [-0.25, -0.375 + 0.041]], [0.1, 0.1, 0.0])
    assert hits.tolist() == [0]


def test_already_damaged_plants_are_not_counted_again():
    hits = _damage([[0.25, 0.375], [-0.25, -0.375]], [0.05, 0.05], damaged=[True, False])
    assert hits.tolist() == [1]


def test_swept_footprint_catches_a_plant_passed_between_two_calls():
    plant = [[0.40, 0.375]]
    assert _damage(plant, [0.02]).size == 0
    moved = WHEELS + np.array([0.30, 0.0])
    hits = count_new_damage(moved, np.array(plant), np.array([0.02]), np.zeros(1, bool),
                            params=DamageParams(), previous_wheel_xy=WHEELS)
    assert hits.tolist() == [0]


def test_empty_inputs_give_no_damage():
    assert _damage(np.zeros((0, 2)), []).size == 0
    assert _damage([[0.25, 0.375]], [0.1], damaged=[True]).size == 0


def test_mismatched_plant_arrays_are_rejected():
    with pytest.raises(ValueError):
        count_new_damage(WHEELS, np.zeros((3, 2)), np.zeros(2), np.zeros(3, bool), params=DamageParams())


def test_params_are_validated():
    with pytest.raises(ValueError):
        DamageParams(plant_radius_fraction=1.5)
    with pytest.raises(ValueError):
        DamageParams(wheel_width_m=0.0)


def test_many_plants_vectorised():
    rng = np.random.default_rng(3)
    plants = rng.uniform(-1.0, 1.0, size=(5000, 2))
    radii = np.full(5000, 0.05)
    hits = _damage(plants, radii)
    dist = np.linalg.norm(plants[:, None, :] - WHEELS[None], axis=2).min(axis=1)
    assert set(hits.tolist()) == set(np.flatnonzero(dist <= 0.04 + 0.025).tolist())
