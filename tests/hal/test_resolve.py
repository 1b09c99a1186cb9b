import numpy as np
import pytest

from agritwin.errors import DeviceError
from agritwin.hal.config import parse_hal
from agritwin.hal.interfaces import Camera, Drive, Gps, Imu, Sprayer
from agritwin.hal.resolve import OPENERS, open_hal
from agritwin.hal.samples import TruthState
from agritwin.types import Frame

from .ptys import PtyDevice

ORIGIN = {"lat_deg": 47.3977, "lon_deg": 8.5456, "alt_m": 410.0}


def test_every_configurable_driver_has_an_opener():
    from agritwin.hal.config import DRIVER_SPECS

    assert set(OPENERS) == {(k, d) for k, drivers in DRIVER_SPECS.items() for d in drivers}


def test_sim_backends_speak_the_wire_and_commands_reach_the_world():
    drives, sprays = [], []
    frame = Frame(rgb=np.zeros((300, 400, 3), np.uint8), stamp_s=0.0)
    cfg = parse_hal({"origin_wgs84": ORIGIN, "imu": {"driver": "sim"}, "gps": {"driver": "sim"},
                     "drive": {"driver": "sim", "max_wheel_speed_mps": 0.8}, "sprayer": {"driver": "sim"},
                     "camera": {"driver": "sim"}})
    hal = open_hal(cfg, rng=np.random.default_rng(0), clock=lambda: 0.0, on_drive=lambda l, r: drives.append((l, r)),
                   on_spray=lambda m, ms: sprays.append((m, ms)), frame_source=lambda: frame)
    assert isinstance(hal.imu, Imu) and isinstance(hal.gps, Gps) and isinstance(hal.drive, Drive)
    assert isinstance(hal.sprayer, Sprayer) and isinstance(hal.camera, Camera)
    hal.drive.command(0.4, 0.8)
    hal.sprayer.spray(0b01, duration_s=0.1)
    hal.feed(TruthState(stamp_s=1.0, x_m=3.0, y_m=4.0, yaw_rad=0.0))
    assert drives == [(500, 1000)] and sprays == [(1, 100)]
    assert len(hal.imu.read()) == 101 and len(hal.gps.read()) == 6
    assert hal.camera.read() is frame
    assert hal.drive.board is hal.imu.board is hal.sprayer.board   # one simulated board
    hal.close()


def test_devices_on_one_port_share_one_board_and_a_port_cannot_be_both_kinds():
    dev = PtyDevice()
    opened = []

    def open_port(port, baud):
        opened.append((port, baud))
        return dev.opener()

    cfg = parse_hal({"imu": {"driver": "serial", "port": dev.path}, "drive": {"driver": "serial", "port": dev.path},
                     "gps": {"driver": "board", "port": dev.path}})
    hal = open_hal(cfg, rng=np.random.default_rng(0), open_port=open_port)
    assert opened == [(dev.path, 115200)] and hal.imu.board is hal.drive.board is hal.gps.board
    hal.close()
    with pytest.raises(DeviceError, match="use driver: board"):
        open_hal(parse_hal({"imu": {"driver": "serial", "port": dev.path}, "gps": {"driver": "serial", "port": dev.path}}),
                 rng=np.random.default_rng(0), open_port=open_port)
    dev.close()


def test_sim_camera_without_a_world_is_a_clear_error():
    with pytest.raises(DeviceError, match="needs a simulated world"):
        open_hal(parse_hal({"camera": {"driver": "sim"}}), rng=np.random.default_rng(0))


def test_the_simulated_board_stops_the_motors_when_commands_stop():
    drives = []
    hal = open_hal(parse_hal({"imu": {"driver": "sim"}, "drive": {"driver": "sim"}}), rng=np.random.default_rng(0),
                   on_drive=lambda l, r: drives.append((l, r)))
    hal.drive.command(0.5, 0.5)
    for k in range(1, 101):                     # 1 s of world steps, no further commands
        hal.feed(TruthState(stamp_s=k * 0.01, x_m=0.0, y_m=0.0, yaw_rad=0.0))
    hal.imu.read()
    assert drives == [(500, 500), (0, 0)]
    status = hal.imu.board.status
    assert status is not None and status.watchdog_stopped and status.imu_ok and status.left_permille == 0
    hal.close()


def test_an_ip_camera_from_config_streams_400_by_300(tmp_path):
    import time

    from .mjpeg_server import MjpegServer

    server = MjpegServer()
    try:
        hal = open_hal(parse_hal({"camera": {"driver": "ip", "url": server.url}}), rng=np.random.default_rng(0))
        deadline = time.monotonic() + 5.0
        frame = None
        while frame is None and time.monotonic() < deadline:
            frame = hal.camera.read()
            time.sleep(0.01)
        hal.close()
        assert frame is not None and frame.rgb.shape == (300, 400, 3)
    finally:
        server.stop()
