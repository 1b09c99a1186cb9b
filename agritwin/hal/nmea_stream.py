"""Bytes off a serial line → NMEA sentences → GpsFix, robust to noise, cut-off lines and overlong junk.

A sentence starts at '$' and ends at LF. A '$' inside a sentence means the previous one was cut short (it is
rejected and the new one kept), bytes outside sentences are counted as noise, and a sentence that grows past 82
characters without LF is rejected at once so a stream of junk cannot grow the buffer.

A fix is emitted on each GGA with a position. Speed and course come from the RMC/VTG of the same epoch when they
came first, else from the previous epoch if it is at most `max_velocity_age_s` older; date from the last RMC.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Optional

from agritwin.errors import ProtocolError

from .nmea import MAX_SENTENCE_CHARS, Gga, Ignored, Rmc, Vtg, parse_sentence
from .samples import GpsFix


@dataclass(frozen=True)
class NmeaStreamParams:
    # One epoch at 1 Hz plus slack: older velocity is not attached to a fix.
    max_velocity_age_s: float = 1.5


@dataclass
class NmeaStats:
    good: int = 0               # valid sentences (all types, including no-fix and ignored ones)
    fixes: int = 0              # GpsFix emitted
    no_fix: int = 0             # GGA / RMC saying there is no position
    ignored: int = 0            # proprietary or unused sentence types
    rejected: int = 0
    noise_bytes: int = 0
    reasons: Counter = field(default_factory=Counter)

    def as_dict(self) -> dict:
        return {"good": self.good, "rejected": self.rejected, "fixes": self.fixes, "no_fix": self.no_fix,
                "ignored": self.ignored, "noise_bytes": self.noise_bytes, "reasons": dict(self.reasons)}


class NmeaStream:
    def __init__(self, params: NmeaStreamParams = NmeaStreamParams()) -> None:
        self.params = params
        self.stats = NmeaStats()
        self._buf = bytearray()
        self._in_sentence = False
        self._velocity: Optional[tuple[Optional[float], float, Optional[float]]] = None  # (epoch, speed, course)
        self._epoch_s: Optional[float] = None
        self._date: Optional[str] = None

    def feed(self, data: bytes, *, stamp_s: float) -> list[GpsFix]:
        fixes: list[GpsFix] = []
        for b in data:
            if b == 0x24:  # '$'
                if self._in_sentence:
                    self._reject("truncated")
                self._buf = bytearray(b"$")
                self._in_sentence = True
            elif not self._in_sentence:
                if b not in (0x0D, 0x0A):
                    self.stats.noise_bytes += 1
            elif b == 0x0A:
                line = bytes(self._buf).rstrip(b"\r")
                self._in_sentence = False
                self._buf.clear()
                fix = self._line(line, stamp_s)
                if fix is not None:
                    fixes.append(fix)
            else:
                self._buf.append(b)
                if len(self._buf) > MAX_SENTENCE_CHARS:
                    self._reject("overlong")
                    self._in_sentence = False
                    self._buf.clear()
        return fixes

    def finish(self) -> None:
        """End of input: a sentence still being received was cut short."""
        if self._in_sentence:
            self._reject("truncated")
            self._in_sentence = False
            self._buf.clear()

    def _reject(self, reason: str) -> None:
        self.stats.rejected += 1
        self.stats.reasons[reason] += 1

    def _line(self, raw: bytes, stamp_s: float) -> Optional[GpsFix]:
        try:
            sentence = parse_sentence(raw.decode("ascii"))
        except UnicodeDecodeError:
            self._reject("non-ascii")
            return None
        except ProtocolError as exc:
            self._reject(str(exc))
            return None
        self.stats.good += 1
        if isinstance(sentence, Ignored):
            self.stats.ignored += 1
        elif isinstance(sentence, Rmc):
            self._epoch(sentence.utc_time_s)
            if sentence.utc_date:
                self._date = sentence.utc_date
            if sentence.valid:
                self._velocity = (sentence.utc_time_s, sentence.speed_mps, sentence.course_deg)
            else:
                self.stats.no_fix += 1
        elif isinstance(sentence, Vtg):
            if sentence.speed_mps is not None or sentence.course_deg is not None:
                self._velocity = (self._epoch_s, sentence.speed_mps, sentence.course_deg)
        elif isinstance(sentence, Gga):
            self._epoch(sentence.utc_time_s)
            return self._fix(sentence, stamp_s)
        return None

    def _epoch(self, utc_time_s: Optional[float]) -> None:
        if utc_time_s is not None:
            self._epoch_s = utc_time_s

    def _fix(self, gga: Gga, stamp_s: float) -> Optional[GpsFix]:
        if gga.fix_quality == 0 or gga.lat_deg is None or gga.lon_deg is None or gga.utc_time_s is None:
            self.stats.no_fix += 1
            return None
        speed = course = None
        if self._velocity is not None and self._velocity[0] is not None:
            age = gga.utc_time_s - self._velocity[0]
            if 0.0 <= age <= self.params.max_velocity_age_s:
                _, speed, course = self._velocity
        self.stats.fixes += 1
        return GpsFix(stamp_s=stamp_s, utc_time_s=gga.utc_time_s, lat_deg=gga.lat_deg, lon_deg=gga.lon_deg,
                      altitude_m=gga.altitude_m, fix_quality=gga.fix_quality, satellites=gga.satellites,
                      hdop=gga.hdop, speed_mps=speed, course_deg=course, utc_date=self._date, talker=gga.talker)
