"""A byte port that survives the device going away: reads and writes fail soft, reopening backs off.

The opener is injected (a callable returning an object with read(n), write(b), close() and in_waiting, such as
serial.Serial), so tests swap pseudo-terminals under it and the simulation hands in an in-memory loopback.
The first open happens in the constructor and raises DeviceError: a wrong port fails at start, in one line.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Optional, Protocol

from agritwin.errors import DeviceError


SERIAL_READ_TIMEOUT_S = 0.01   # a poll waits at most this long on a quiet line


class ByteDevice(Protocol):
    in_waiting: int

    def read(self, size: int) -> bytes: ...

    def write(self, data: bytes) -> Optional[int]: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class ReconnectParams:
    first_retry_s: float = 0.05
    max_retry_s: float = 2.0
    backoff_factor: float = 2.0
    read_chunk_bytes: int = 4096


class ReconnectingPort:
    def __init__(self, opener: Callable[[], ByteDevice], *, name: str,
                 params: ReconnectParams = ReconnectParams(), clock: Callable[[], float] = time.monotonic) -> None:
        self.name = name
        self.params = params
        self._opener = opener
        self._clock = clock
        self._dev: Optional[ByteDevice] = None
        self._retry_s = params.first_retry_s
        self._next_try_s = 0.0
        self.reconnects = 0
        self.disconnects = 0
        self.last_error: Optional[str] = None
        try:
            self._dev = opener()
        except (OSError, ValueError) as exc:  # serial.SerialException is an OSError
            raise DeviceError(f"{name}: cannot open ({_reason(exc)})") from None

    @property
    def connected(self) -> bool:
        return self._dev is not None

    def read(self) -> bytes:
        """Whatever is waiting (up to one chunk); if nothing is, the first byte to come within the device's read
        timeout. b"" when nothing came or the device is down."""
        dev = self._ensure()
        if dev is None:
            return b""
        try:
            waiting = dev.in_waiting
            return dev.read(min(max(waiting, 1), self.params.read_chunk_bytes))
        except (OSError, ValueError) as exc:
            self._lost(exc)
            return b""

    def write(self, data: bytes) -> bool:
        dev = self._ensure()
        if dev is None:
            return False
        try:
            dev.write(data)
            return True
        except (OSError, ValueError) as exc:
            self._lost(exc)
            return False

    def close(self) -> None:
        if self._dev is not None:
            try:
                self._dev.close()
            finally:
                self._dev = None

    def _ensure(self) -> Optional[ByteDevice]:
        if self._dev is not None:
            return self._dev
        now = self._clock()
        if now < self._next_try_s:
            return None
        try:
            self._dev = self._opener()
        except (OSError, ValueError) as exc:
            self.last_error = _reason(exc)
            self._next_try_s = now + self._retry_s
            self._retry_s = min(self._retry_s * self.params.backoff_factor, self.params.max_retry_s)
            return None
        self.reconnects += 1
        self._retry_s = self.params.first_retry_s
        return self._dev

    def _lost(self, exc: Exception) -> None:
        self.last_error = _reason(exc)
        self.disconnects += 1
        dev, self._dev = self._dev, None
        try:
            if dev is not None:
                dev.close()
        except (OSError, ValueError):
            pass
        self._next_try_s = self._clock() + self._retry_s


def _reason(exc: Exception) -> str:
    text = getattr(exc, "strerror", None) or str(exc)
    return text.splitlines()[0] if text else type(exc).__name__


def serial_opener(port: str, baud: int, *, read_timeout_s: float) -> Callable[[], ByteDevice]:
    """An opener for a real serial port (pyserial), raw 8N1."""

    def open_port() -> ByteDevice:
        import serial

        return serial.Serial(port, baudrate=baud, timeout=read_timeout_s)

    return open_port
