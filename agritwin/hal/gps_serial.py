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
        # Take what is waiting; read again only after a full chunk (more may be queued). A device that keeps
        # talking cannot hold read() longer than one port timeout plus the drain.
        while True:
            data = self.port.read()
            fixes += self.stream.feed(data, stamp_s=self._clock())
            if len(data) < self.port.params.read_chunk_bytes:
                return fixes

    def close(self) -> None:
        self.port.close()
