"""An IP camera read with OpenCV (FFmpeg): an HTTP/MJPEG or RTSP URL, frames resized to the navigation size.

A grabber thread reads the stream continuously and keeps only the newest frame: OpenCV buffers frames, and a
control loop slower than the camera would otherwise see ever older images. read() hands the newest frame over
once (None when nothing new came). A stream that stops (camera rebooted, Wi-Fi gone) is released and reopened
with back-off inside the thread. The capture factory is injectable so tests (and odd cameras) can supply their own.
"""

from __future__ import annotations

import threading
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
    """Implements hal.interfaces.Camera. The first open happens in the constructor: a dead URL fails at start."""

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
        self._latest: Optional[Frame] = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        cap = self._open()
        if cap is None:
            raise DeviceError(f"camera {url}: cannot open the stream")
        self._thread = threading.Thread(target=self._grab, args=(cap,), name=f"ip-camera {url}", daemon=True)
        self._thread.start()

    def _open(self):
        cap = self._factory(self.url, self.params)
        if cap is not None and cap.isOpened():
            return cap
        if cap is not None:
            cap.release()
        return None

    def _grab(self, cap) -> None:
        retry_s = self.params.first_retry_s
        while not self._stop.is_set():
            if cap is None:
                if self._stop.wait(retry_s):
                    break
                cap = self._open()
                if cap is None:
                    retry_s = min(retry_s * self.params.backoff_factor, self.params.max_retry_s)
                    continue
                self.reconnects += 1
                retry_s = self.params.first_retry_s
            ok, bgr = cap.read()
            if not ok or bgr is None:
                self.failures += 1
                cap.release()
                cap = None
                continue
            frame = Frame(rgb=self.to_rgb(bgr), stamp_s=self._clock(), camera_id=self.camera_id)
            with self._lock:
                self._latest = frame
                self.frames += 1
        if cap is not None:
            cap.release()

    def read(self) -> Optional[Frame]:
        with self._lock:
            frame, self._latest = self._latest, None
        return frame

    def to_rgb(self, bgr: np.ndarray) -> np.ndarray:
        size = (self.params.width_px, self.params.height_px)
        if bgr.shape[1::-1] != size:
            bgr = cv2.resize(bgr, size, interpolation=cv2.INTER_AREA)
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)

    @property
    def streaming(self) -> bool:
        return self._thread.is_alive()

    def close(self) -> None:
        self._stop.set()
        # A read in progress ends within read_timeout_s; the thread is a daemon if FFmpeg overstays.
        self._thread.join(self.params.read_timeout_s + self.params.open_timeout_s)
