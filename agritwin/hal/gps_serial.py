"""A GPS receiver that speaks NMEA 0183 on its own serial port (a USB GPS, or a UART adapter)."""

from __future__ import annotations

from typing import Callable

from .nmea_stream import NmeaStream, NmeaStreamParams
from .port import ReconnectingPort
from .samples import GpsFix


class NmeaGps:
    """Implements hal.interfaces.Gps over any ReconnectingPort."""

    def __init__(self, port: ReconnectingPort, *, clock: Callable[[], float],
                 params: NmeaStreamParams = NmeaStreamParams()) -> None:
        self.port = port
        self.stream = NmeaStream(params)
        self._clock = clock

    @property
    def stats(self):
        return self.stream.stats

    def read(self) -> list[GpsFix]:
        fixes: list[GpsFix] = []
        # Drain what is waiting; stop at the first empty read so read() never blocks longer than one port timeout.
        while True:
            data = self.port.read()
            if not data:
                return fixes
            fixes += self.stream.feed(data, stamp_s=self._clock())

    def close(self) -> None:
        self.port.close()
