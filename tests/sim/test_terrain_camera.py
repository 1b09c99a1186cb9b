"""The robot rides the terrain and its camera tilts with it: markers on the ground ahead appear where the body's
attitude (from the physics) puts them, and the rows' vanishing point moves by what that attitude says."""

from __future__ import annotations

import functools
import json
import math

import cv2
import numpy as np
import pytest

from agritwin.camera_model import CameraModel
from agritwin.sim.field import build_field
from agritwin.sim.field_spec import FieldSpec
from agritwin.types import Pose2D

MARKER_X_M = (0.7, 1.0, 1.3)
MARKER_Y_M = (0.15, 0.45)


def _world(terrain: dict):
    from agritwin.sim.lighting import LightingSpec
    from agritwin.sim.world import World

    spec = FieldSpec(name="t", perimeter=[(-1, -1), (3.5, -1), (3.5, 1.5), (-1, 1.5)],
                     rows={"count": 1, "length_m": 0.6, "start": [2.5, 1.2]}, weeds={"density_per_m2": 0},
                     terrain={"resolution_m": 0.03, "margin_m": 0.5, **terrain})
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    return World(field, LightingSpec(sun_elevation_deg=70))


def _markers(img: np.ndarray) -> np.ndarray:
    r, g, b = (img[..., k].astype(int) for k in range(3))
    mask = ((r > 120) & (g < 90) & (b < 90)).astype(np.uint8)
    n, _, stats, centroids = cv2.connectedComponentsWithStats(mask)
    keep = [k for k in range(1, n) if stats[k, cv2.CC_STAT_AREA] >= 4]
    return centroids[keep]


def _project(model: CameraModel, t_world_robot: np.ndarray, points: np.ndarray) -> np.ndarray:
    eye = t_world_robot[:3, :3] @ model.position_robot + t_world_robot[:3, 3]
    r_wc = t_world_robot[:3, :3] @ model.rotation_cam_to_robot
    cam = (points - eye) @ r_wc
    return np.stack([model.fx * cam[:, 0] / cam[:, 2] + model.cx, model.fy * cam[:, 1] / cam[:, 2] + model.cy], 1)


def _vanishing_v(model: CameraModel, t_world_robot: np.ndarray) -> float:
    """Image row of the vanishing point of the world's +x direction (the rows)."""
    d = (t_world_robot[:3, :3] @ model.rotation_cam_to_robot).T @ np.array([1.0, 0.0, 0.0])
    return model.fy * d[1] / d[2] + model.cy


@functools.lru_cache(maxsize=None)
def _frame_on_cached(terrain_json: str):
    return _frame_on(json.loads(terrain_json))


def _frame_on(terrain: dict):
    from agritwin.sim._pybullet import p
    from agritwin.sim.camera import CameraParams, SimCamera
    from agritwin.sim.world import robot_ground_transform

    model = CameraModel()
    with _world(terrain) as world:
        robot = world.add_robot("r1", Pose2D(0.0, 0.0, 0.0))
        world.step(240)  # settle on the ground
        pts = np.array([[x, y] for x in MARKER_X_M for y in MARKER_Y_M])
        for xy in pts:
            world.add_marker(tuple(xy), radius_m=0.02)
        t = robot_ground_transform(world, robot)
        img = SimCamera(world, model, params=CameraParams(noise_std=0.0, auto_exposure=False)).render(t)
        _, orn = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=world.client)
        roll, pitch, _ = p.getEulerFromQuaternion(orn)
        ground = np.column_stack([pts, world.terrain.height_at(pts) + 0.002])
    return model, t, img, ground, math.degrees(roll), math.degrees(pitch)


def _matched(found: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    """Distance from every predicted marker to the nearest found one (px)."""
    return np.linalg.norm(predicted[:, None, :] - found[None, :, :], axis=2).min(axis=1)


# One rut under the right wheels (the other of its pair far off): the body rolls right side down over flat
# ground ahead, the markers' ground.
RUT = {"tracks": [{"through": [0.0, 1.125], "direction_deg": 0, "gauge_m": 3.0,
                                          "width_m": 0.4, "depth_m": 0.06}]}


def test_a_rolled_body_sees_the_ground_where_its_attitude_says():
    model, t, img, ground, roll_deg, _ = _frame_on_cached(json.dumps(RUT))
    assert roll_deg > 3.0  # right side down in the rut: left side up, roll > 0
    found = _markers(img)
    assert len(found) == len(ground)
    tilted = _project(model, t, ground)
    # The same camera position with the body's attitude ignored (level, heading kept).
    eye = t[:3, :3] @ model.position_robot + t[:3, 3]
    level = t.copy()
    level[:3, :3] = _yaw_only(t[:3, :3])
    level[:3, 3] = eye - level[:3, :3] @ model.position_robot
    assert _matched(found, tilted).max() < 3.0
    # Ignoring the attitude puts them tens of pixels off: the test sees the tilt.
    assert _matched(found, _project(model, level, ground)).min() > 15.0


# A rut across under the front wheels (its pair's other rut beyond the markers): the body pitches nose down.
CROSS_RUT = {"tracks": [{"through": [1.75, 0.0], "direction_deg": 90, "gauge_m": 3.0,
                                                "width_m": 0.4, "depth_m": 0.06}]}


def _vanishing_v_in(img: np.ndarray) -> float:
    """Image row where the two marker lines (parallel to the rows) meet."""
    found = _markers(img)
    by_u = found[np.argsort(found[:, 0])]
    lines = [np.polyfit(side[:, 1], side[:, 0], 1) for side in (by_u[:3], by_u[3:])]  # u = a·v + b per line
    (a1, b1), (a2, b2) = lines
    return (b2 - b1) / (a1 - a2)


def test_the_row_vanishing_point_moves_as_the_pitch_says():
    model, t_rut, img_rut, _, _, pitch_deg = _frame_on_cached(json.dumps(CROSS_RUT))
    _, t_flat, img_flat, _, _, pitch_flat = _frame_on({})
    assert abs(pitch_deg) > 3.0 and abs(pitch_flat) < 0.2
    predicted = _vanishing_v(model, t_rut) - _vanishing_v(model, t_flat)
    measured = _vanishing_v_in(img_rut) - _vanishing_v_in(img_flat)
    assert abs(predicted) > 20.0
    assert measured == pytest.approx(predicted, rel=0.15)


def _yaw_only(rot: np.ndarray) -> np.ndarray:
    yaw = math.atan2(rot[1, 0], rot[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
