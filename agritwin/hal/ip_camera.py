"""An IP camera read with OpenCV (FFmpeg): an HTTP/MJPEG or RTSP URL, frames resized to the navigation size.

A stream that stops (camera rebooted, Wi-Fi gone) is released and reopened with back-off; read() returns None
meanwhile. The capture factory is injectable so tests (and odd cameras) can supply their own.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Optional

import cv2
import numpy as np

from agritwin.errors import DeviceError
from agritwin.types import Frame


@dataclass(frozen=True)
class IpCameraParams:
    width_px: int = 400
    height_px: int = 300
    open_timeout_s: float = 3.0
    read_timeout_s: float = 2.0
    first_retry_s: float = 0.2
    max_retry_s: float = 5.0
    backoff_factor: float = 2.0


MS_PER_S = 1000.0


def ffmpeg_capture(url: str, params: IpCameraParams):
    # Bounded open/read times: FFmpeg's own defaults wait for tens of seconds on a dead camera.
    return cv2.VideoCapture(url, cv2.CAP_FFMPEG, [cv2.CAP_PROP_OPEN_TIMEOUT_MSEC, int(params.open_timeout_s * MS_PER_S),
                                                  cv2.CAP_PROP_READ_TIMEOUT_MSEC, int(params.read_timeout_s * MS_PER_S)])


class IpCamera:
    """Implements hal.interfaces.Camera."""

    def __init__(self, url: str, *, params: IpCameraParams = IpCameraParams(), camera_id: str = "front",
                 clock: Callable[[], float] = time.monotonic, capture_factory=ffmpeg_capture) -> None:
        self.url = url
        self.params = params
        self.camera_id = camera_id
        self.frames = 0
        self.failures = 0
        self.reconnects = 0
        self._clock = clock
        self._factory = capture_factory
        self._retry_s = params.first_retry_s
        self._next_try_s = 0.0
        self._cap = self._open()
        if self._cap is None:
            raise DeviceError(f"camera {url}: cannot open the stream")

    def _open(self):
        cap = self._factory(self.url, self.params)
        if cap is not None and cap.isOpened():
            return cap
        if cap is not None:
            cap.release()
        return None

    def read(self) -> Optional[Frame]:
        if self._cap is None:
            now = self._clock()
            if now < self._next_try_s:
                return None
            self._cap = self._open()
            if self._cap is None:
                self._next_try_s = now + self._retry_s
                self._retry_s = min(self._retry_s * self.params.backoff_factor, self.params.max_retry_s)
                return None
            self.reconnects += 1
            self._retry_s = self.params.first_retry_s
        ok, bgr = self._cap.read()
        if not ok or bgr is None:
            self.failures += 1
            self._cap.release()
            self._cap = None
            self._next_try_s = self._clock() + self._retry_s
            return None
        self.frames += 1
        return Frame(rgb=self.to_rgb(bgr), stamp_s=self._clock(), camera_id=self.camera_id)

    def to_rgb(self, bgr: np.ndarray) -> np.ndarray:
        size = (self.params.width_px, self.params.height_px)
        if bgr.shape[1::-1] != size:
            bgr = cv2.resize(bgr, size, interpolation=cv2.INTER_AREA)
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None
