"""The twin: a PyBullet copy of the run's field with the reported robots placed in it, seen from any robot's camera."""

import asyncio

import cv2
import numpy as np
import pytest
from websockets.asyncio.client import connect

from agritwin.fleet.messages import Hello
from agritwin.fleet.mirror.field_layout import layout_of, run_field
from agritwin.fleet.mirror.protocol import encode
from agritwin.fleet.mirror.server import MirrorServer, ServerParams
from agritwin.fleet.mirror.state import MirrorState
from agritwin.fleet.mirror.twin import TwinCamera
from agritwin.perception.rows import detect_rows
from agritwin.scenario import load_scenario
from agritwin.sim.camera import CameraParams
from agritwin.sim.field import row_pose
from agritwin.sim.setup import build_sim
from agritwin.sim.twin_world import TwinWorld

from .conftest import TOKEN, get, run
from .test_protocol_state import telemetry
from .test_run_to_mirror import write_scenario

STILL = CameraParams(noise_std=0.0, auto_exposure=False)


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    return load_scenario(write_scenario(tmp_path_factory.mktemp("twin")))


def test_the_twin_field_is_the_runs_field_plant_for_plant(scenario):
    sc, spec = scenario
    setup = build_sim(sc, spec)
    try:
        ran = setup.field
    finally:
        setup.close()
    twin = run_field(spec, sc.seed)
    assert np.array_equal(twin.plants.xy, ran.plants.xy) and np.array_equal(twin.plants.kind, ran.plants.kind)


def test_a_placed_robot_sees_its_row_and_the_robot_ahead_of_it(scenario):
    sc, spec = scenario
    # Planted as planned: with this seed's sowing error the grid detector takes the neighbour row on this sparse
    # frame (three crop plants and straw in view; a navigation-unit limit, issue 14), and this test is the twin's.
    spec = spec.model_copy(update={"sowing": spec.sowing.model_copy(update={
        "pass_offset_sd_m": 0.0, "pass_heading_sd_deg": 0.0, "wobble_amplitude_m": 0.0})})
    field = run_field(spec, sc.seed)
    world = TwinWorld(field, sc.lighting, sc.camera.model(), camera_params=STILL)
    try:
        here = row_pose(field.rows[2], 1.0)
        world.place("r1", here)
        world.place("r2", row_pose(field.rows[2], 30.0))  # far away, out of view
        alone = world.render("r1")
        world.place("r2", row_pose(field.rows[2], 2.2))  # 1.2 m ahead on the same row
        behind = world.render("r1")
        world.place("r2", row_pose(field.rows[2], 30.0))
        again = world.render("r1")
    finally:
        world.close()
    assert alone.shape == (sc.camera.height_px, sc.camera.width_px, 3)
    det = detect_rows(alone)
    assert det.center is not None  # the crop row under the robot is found in the twin's frame
    centre_x = det.center.x_at(np.array([sc.camera.height_px - 1.0]))[0]
    assert abs(centre_x - (sc.camera.width_px - 1) / 2) < sc.camera.width_px * 0.15
    changed = np.abs(behind.astype(int) - alone.astype(int)).max(axis=2) > 30
    assert changed.mean() > 0.05  # the other robot fills part of the view
    assert np.array_equal(again, alone)  # placing is all there is: the same poses give the same frame


def test_the_server_renders_the_twin_view_of_a_reported_robot(scenario):
    sc, spec = scenario
    field = run_field(spec, sc.seed)
    twin = TwinCamera(field, sc.lighting, sc.camera.model())
    srv = MirrorServer(MirrorState(layout_of(field)), token=TOKEN, params=ServerParams(port=0), twin=twin).start()
    pose = row_pose(field.rows[0], 1.0)

    async def report():
        async with connect(f"ws://127.0.0.1:{srv.port}/robot?token={TOKEN}") as ws:
            await ws.send(encode(Hello("real-1", 0, 0.0, -1)))
            await ws.send(encode(telemetry("real-1", seq=1, x=pose.x_m, y=pose.y_m, row=0)))
            await asyncio.sleep(0.2)

    try:
        run(report())
        status, body = get(srv.url + f"api/camera/real-1.jpg?token={TOKEN}")
        assert get(srv.url + f"api/camera/nobody.jpg?token={TOKEN}")[0] == 404
        assert get(srv.url + "api/camera/real-1.jpg")[0] == 401
    finally:
        srv.close()
    assert status == 200
    img = cv2.imdecode(np.frombuffer(body, np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (sc.camera.height_px, sc.camera.width_px, 3)
    assert twin.rendered == 1
