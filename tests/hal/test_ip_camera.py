import time

import pytest

from agritwin.errors import DeviceError
from agritwin.hal.ip_camera import IpCamera, IpCameraParams

from .mjpeg_server import MjpegServer, free_port

PARAMS = IpCameraParams(open_timeout_s=1.0, read_timeout_s=0.5, first_retry_s=0.05, max_retry_s=0.2)
DEADLINE_S = 8.0


def read_frame(cam, timeout_s=DEADLINE_S):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        f = cam.read()
        if f is not None:
            return f
        time.sleep(0.01)
    return None


def test_mjpeg_frames_are_resized_rgb_and_the_stream_comes_back_after_a_restart():
    port = free_port()
    server = MjpegServer(port)
    cam = IpCamera(server.url, params=PARAMS)
    try:
        frame = read_frame(cam)
        assert frame is not None and frame.rgb.shape == (300, 400, 3)
        left, right = frame.rgb[150, 50], frame.rgb[150, 350]
        assert left[0] > 200 and left[1] < 60 and right[1] > 200 and right[0] < 60  # red left, green right (RGB)
        server.stop()
        deadline = time.monotonic() + DEADLINE_S
        while cam.failures == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert cam.failures >= 1
        cam.read()                                   # drop a frame grabbed before the stop
        server = MjpegServer(port)
        again = read_frame(cam)
        assert again is not None and cam.reconnects >= 1
        newer = cam.read()
        assert newer is None or newer.stamp_s > again.stamp_s   # each frame is handed over once
    finally:
        cam.close()
        server.stop()
    assert not cam.streaming


def test_a_dead_url_fails_at_start_in_one_line():
    with pytest.raises(DeviceError, match="cannot open"):
        IpCamera(f"http://127.0.0.1:{free_port()}/none.mjpg", params=PARAMS)
