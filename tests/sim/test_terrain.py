"""Terrain geometry (numpy) and the world built on it (PyBullet heightfield, plants on the surface)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from agritwin.sim.field import build_field
from agritwin.sim.field_spec import FieldSpec
from agritwin.sim.terrain import TerrainSpec, resting_attitude

PERIMETER = [(-2.0, -2.0), (10.0, -2.0), (10.0, 5.0), (-2.0, 5.0)]


def _spec(terrain: dict | None, **rows) -> FieldSpec:
    return FieldSpec(name="t", perimeter=PERIMETER, rows={"count": 4, "length_m": 8.0, **rows},
                     terrain=terrain)


def _terrain(terrain: dict, seed: int = 1):
    return build_field(_spec(terrain), rng=np.random.default_rng(seed), seed=seed).terrain


def test_slopes_beyond_ten_degrees_and_unknown_keys_are_refused():
    with pytest.raises(ValidationError):
        TerrainSpec(slope_deg=12)
    with pytest.raises(ValidationError):
        TerrainSpec(side_slope_deg=-10.5)
    with pytest.raises(ValidationError):
        TerrainSpec(ridges={"height_m": 0.1})


def test_roughness_has_the_set_rms_in_its_band_and_follows_the_seed():
    spec = {"roughness": {"rms_m": 0.02, "wavelength_min_m": 0.1, "wavelength_max_m": 1.0}}
    a, b, c = _terrain(spec, 1), _terrain(spec, 1), _terrain(spec, 2)
    assert np.array_equal(a.heights_m, b.heights_m)
    assert not np.array_equal(a.heights_m, c.heights_m)
    assert float(np.sqrt(np.mean(a.heights_m ** 2))) == pytest.approx(0.02, rel=1e-6)
    # Nothing longer than the band: the mean over 2 m squares is small beside the rms.
    h = a.heights_m
    n = int(2.0 / a.resolution_m)
    means = [h[j:j + n, i:i + n].mean() for j in range(0, h.shape[0] - n, n) for i in range(0, h.shape[1] - n, n)]
    assert np.std(means) < 0.2 * 0.02


def _bed_field(formed_on: str, seed: int = 186):
    # Large planter errors, two rows a pass: every pass puts its rows somewhere else.
    spec = FieldSpec(name="t", perimeter=PERIMETER, rows={"count": 4, "length_m": 8.0},
                     sowing={"pass_offset_sd_m": 0.05, "pass_heading_sd_deg": 0.3, "rows_per_pass": 2},
                     terrain={"beds": {"height_m": 0.1, "formed_on": formed_on}})
    return build_field(spec, rng=np.random.default_rng(seed), seed=seed)


def test_beds_crest_where_the_planter_went_and_furrows_between():
    field = _bed_field("planted")
    t = field.terrain
    for row in field.rows:
        # On the planted line the crest (up to the bilinear sag of a 4 cm grid); half a row to either side, furrows.
        np.testing.assert_allclose(t.height_at(row.centerline), 0.1, atol=2.5e-3)
    crop = field.plants.row >= 0
    assert t.height_at(field.plants.xy[crop]).min() > 0.095  # plants (1 cm across-row scatter) on the crest
    # Between the two passes' rows (1 and 2) the surface stays continuous: no step bigger than the cosine's.
    assert t.max_step_m < 0.1 * 2 * np.pi / 0.75 * t.resolution_m * 0.6
    planned = _bed_field("planned").terrain
    np.testing.assert_allclose(planned.height_at(np.array([[4.0, 0.0], [4.0, 0.75], [4.0, 1.5]])), 0.1, atol=2e-3)
    np.testing.assert_allclose(planned.height_at(np.array([[4.0, 0.375], [4.0, 1.125]])), 0.0, atol=2e-3)
    # formed on the plan, the plants stand off the crest by the planter's error (5 cm sd here)
    assert planned.height_at(field.plants.xy[crop]).min() < 0.09


def test_slopes_tracks_and_bumps_shape_the_ground():
    t = _terrain({"slope_deg": 5, "side_slope_deg": -3})
    z = t.height_at(np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 2.0]]))
    assert z[1] - z[0] == pytest.approx(4.0 * math.tan(math.radians(5)), abs=1e-6)
    assert z[2] - z[0] == pytest.approx(2.0 * math.tan(math.radians(-3)), abs=1e-6)
    t = _terrain({"tracks": [{"through": [5.0, 0.0], "direction_deg": 90, "gauge_m": 1.8, "depth_m": 0.06}],
                  "bumps": [{"at": [1.0, 3.0], "radius_m": 0.2, "height_m": 0.05}]})
    z = t.height_at(np.array([[4.1, 1.0], [5.9, 1.0], [5.0, 1.0], [1.0, 3.0]]))
    np.testing.assert_allclose(z, [-0.06, -0.06, 0.0, 0.05], atol=2e-3)


def test_beds_need_straight_rows():
    from agritwin.errors import ScenarioError

    with pytest.raises(ScenarioError, match="beds"):
        build_field(_spec({"beds": {"height_m": 0.1}}, shape="sine"), rng=np.random.default_rng(0))


def test_terrain_leaves_the_plants_of_the_field_as_they_were():
    flat = build_field(_spec(None), rng=np.random.default_rng(3), seed=3)
    rough = build_field(_spec({"roughness": {"rms_m": 0.02}, "beds": {"height_m": 0.1}}),
                        rng=np.random.default_rng(3), seed=3)
    assert flat.terrain is None
    assert np.array_equal(flat.plants.xy, rough.plants.xy)


def test_soil_patches_are_found_and_sink():
    t = _terrain({"soil_patches": [{"polygon": [[2, -1], [4, -1], [4, 1], [2, 1]], "slip": 0.2, "sinkage_m": 0.03}]})
    assert t.soil_at((3.0, 0.0)).slip == 0.2
    assert t.soil_at((6.0, 0.0)).slip == 0.0
    assert float(t.height_at(np.array([3.0, 0.0]))) == pytest.approx(-0.03)


def test_soil_patches_soften_over_their_edge():
    patch = {"polygon": [[2, -1], [4, -1], [4, 1], [2, 1]], "slip": 0.2, "sinkage_m": 0.03}
    t = _terrain({"resolution_m": 0.05, "soil_patches": [{**patch, "edge_m": 0.4}]})
    # 0 at the edge, half at half the ramp (raised cosine), full beyond it; slip the same way
    z = t.height_at(np.array([[2.0, 0.0], [2.2, 0.0], [2.4, 0.0], [3.0, 0.0]]))
    np.testing.assert_allclose(z, [0.0, -0.015, -0.03, -0.03], atol=1e-9)
    assert t.soil_at((2.2, 0.0)).slip == pytest.approx(0.1)
    assert t.soil_at((3.0, 0.0)).slip == pytest.approx(0.2)
    # no step left for a wheel to drop off: the steepest grid step is the ramp's, not the sinkage
    assert t.max_step_m < 0.03 * np.pi / 2 * 0.05 / 0.4 * 1.01
    sharp = _terrain({"resolution_m": 0.05, "soil_patches": [{**patch, "edge_m": 0.0}]})
    assert sharp.max_step_m == pytest.approx(0.03)


def test_resting_attitude_lies_on_a_slope():
    t = _terrain({"side_slope_deg": 6})
    offsets = np.array([[0.25, 0.375], [0.25, -0.375], [-0.25, 0.375], [-0.25, -0.375]])
    base, quat = resting_attitude(t, 3.0, 1.0, 0.0, wheel_offsets_m=offsets, base_height_m=0.5)
    x, y, z, w = quat
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    assert math.degrees(roll) == pytest.approx(6.0, abs=1e-6)  # ground up to the left: left side up, roll > 0
    assert base[2] == pytest.approx(math.tan(math.radians(6)) * 1.0 + 0.5 * math.cos(math.radians(6)), abs=1e-6)


# --- the world -----------------------------------------------------------------------------------------------


def test_the_heightfield_is_where_the_heightmap_says_and_plants_stand_on_it():
    from agritwin.sim._pybullet import p
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.world import World

    field = build_field(_spec({"slope_deg": 4, "beds": {"height_m": 0.08}, "roughness": {"rms_m": 0.015},
                               "resolution_m": 0.05}), rng=np.random.default_rng(4), seed=4)
    with World(field, LightingSpec()) as world:
        rng = np.random.default_rng(0)
        pts = np.column_stack([rng.uniform(0, 8, 30), rng.uniform(0, 2.5, 30)])
        hits = [p.rayTest([x, y, 5.0], [x, y, -5.0], physicsClientId=world.client)[0] for x, y in pts]
        assert all(h[0] == world.ground_body for h in hits)
        # Bullet's triangles against the bilinear heightmap: they differ by the grid cell's curvature only.
        error = np.abs(np.array([h[3][2] for h in hits]) - field.terrain.height_at(pts))
        assert error.max() < 0.01 and error.mean() < 0.003
        shown = np.arange(10)
        world.plants.show(shown)
        for i in shown:
            z = p.getBasePositionAndOrientation(world.plants._assigned[int(i)], physicsClientId=world.client)[0][2]
            assert z == pytest.approx(float(field.terrain.height_at(field.plants.xy[i])))


def test_without_terrain_the_ground_is_the_plane():
    from agritwin.sim._pybullet import p
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.world import World

    field = build_field(_spec(None), rng=np.random.default_rng(4), seed=4)
    with World(field, LightingSpec()) as world:
        assert world.terrain is None
        shape = p.getCollisionShapeData(world.ground_body, -1, physicsClientId=world.client)[0]
        assert shape[2] == p.GEOM_PLANE


def test_the_plane_math_reduces_to_the_flat_ground():
    from agritwin.sim.terrain_view import plane_homography, ray_distance

    rng = np.random.default_rng(2)
    eye = np.array([1.0, 2.0, 1.1])
    rays = rng.normal(size=(50, 3))
    rays[:, 2] = -np.abs(rays[:, 2])
    np.testing.assert_array_equal(ray_distance(eye, rays, (0.0, 0.0, 0.0)), -eye[2] / rays[:, 2])
    # A point on a tilted plane maps where the pinhole puts it.
    k = np.array([[300.0, 0, 200], [0, 300.0, 150], [0, 0, 1]])
    r = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    r = r * np.linalg.det(r)
    plane = (0.1, 0.05, -0.08)
    xy = np.array([1.5, 2.5])
    world = np.array([xy[0], xy[1], plane[0] + plane[1] * xy[0] + plane[2] * xy[1]])
    cam = r.T @ (world - eye)
    uv = (k @ cam)[:2] / cam[2]
    img = plane_homography(k, eye, r, plane) @ np.array([xy[0], xy[1], 1.0])
    np.testing.assert_allclose(img[:2] / img[2], uv, atol=1e-9)


def test_a_robot_starts_resting_on_a_side_slope_and_does_not_slide_while_it_settles():
    import math as _m

    from agritwin.sim._pybullet import p
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.world import World
    from agritwin.types import Pose2D

    field = build_field(_spec({"side_slope_deg": 7, "resolution_m": 0.05}), rng=np.random.default_rng(4), seed=4)
    with World(field, LightingSpec()) as world:
        robot = world.add_robot("r1", Pose2D(3.0, 1.5, 0.0))
        roll = p.getEulerFromQuaternion(robot._base()[1])[0]
        assert _m.degrees(roll) == pytest.approx(7.0, abs=0.1)  # standing on the slope from the start
        before = robot.pose()
        world.step(120)
        after = robot.pose()
        # It settles in place (dropped level, as before, the uphill wheels touched first and the body moved 5 mm
        # downhill here, on a smooth slope; up to 8 cm in side-slope's first metre, benchmarks/terrain_slides.py).
        assert abs(after.y_m - before.y_m) < 0.005 and abs(after.x_m - before.x_m) < 0.005
