"""NMEA 0183 sentences: checksum, validation and the three we use (GGA, RMC, VTG), from any talker.

Pure functions, no I/O. `parse_sentence` raises ProtocolError naming why a line is rejected; the stream reader
(agritwin.hal.nmea_stream) counts those reasons instead of stopping.
"""

from __future__ import annotations

import datetime
import math
from dataclasses import dataclass
from typing import Optional, Union

from agritwin.errors import ProtocolError

MAX_SENTENCE_CHARS = 82          # NMEA 0183: '$' through the checksum plus CR LF
CHECKSUM_FIELD_CHARS = 3         # '*hh'
KNOTS_TO_MPS = 1852.0 / 3600.0
KMH_TO_MPS = 1000.0 / 3600.0
TALKERS = ("GP", "GN", "GL", "GA", "GB", "BD", "GQ", "GI")
SECONDS_PER_MINUTE = 60.0
MINUTES_PER_DEGREE = 60.0
RMC_CENTURY_PIVOT_YY = 80
MICRO = 1_000_000           # 6 decimals of arc minutes: 1.9 mm of latitude
MAX_FIX_QUALITY = 8         # GGA: 0 invalid … 8 simulation
# A checksum proves the sentence arrived as sent, not that the receiver is sane: values no receiver on the ground
# can report are rejected ("implausible") rather than passed on as fixes.
ALTITUDE_RANGE_M = (-1_000.0, 100_000.0)
MAX_HDOP = 100.0
MAX_SPEED_MPS = 1_000.0


class _Implausible(ValueError):
    """A well-formed field whose value cannot be (latitude 99°, 61 arc minutes, -5 satellites, 31 February)."""


@dataclass(frozen=True)
class Gga:
    talker: str
    utc_time_s: Optional[float]
    lat_deg: Optional[float]
    lon_deg: Optional[float]
    fix_quality: int
    satellites: Optional[int]
    hdop: Optional[float]
    altitude_m: Optional[float]


@dataclass(frozen=True)
class Rmc:
    talker: str
    utc_time_s: Optional[float]
    valid: bool
    lat_deg: Optional[float]
    lon_deg: Optional[float]
    speed_mps: Optional[float]
    course_deg: Optional[float]
    utc_date: Optional[str]


@dataclass(frozen=True)
class Vtg:
    talker: str
    course_deg: Optional[float]
    speed_mps: Optional[float]


@dataclass(frozen=True)
class Ignored:
    """A valid sentence we do not use: proprietary ($P…) or another type (GSA, GSV, …)."""

    kind: str


Sentence = Union[Gga, Rmc, Vtg, Ignored]


def checksum(body: str) -> int:
    """XOR of the characters between '$' and '*'."""
    c = 0
    for ch in body.encode("ascii"):
        c ^= ch
    return c


def encode(body: str) -> bytes:
    """A full sentence for body (without '$' and '*'), with checksum and CR LF."""
    return f"${body}*{checksum(body):02X}\r\n".encode("ascii")


def parse_sentence(line: str) -> Sentence:
    """Validate one line (CR LF already stripped) and decode it. Raises ProtocolError with the reason."""
    if len(line) + 2 > MAX_SENTENCE_CHARS:
        raise ProtocolError("overlong")
    if not line.startswith("$"):
        raise ProtocolError("no start")
    star = line.rfind("*")
    if star < 0 or len(line) - star != CHECKSUM_FIELD_CHARS:
        raise ProtocolError("truncated")
    body, given = line[1:star], line[star + 1:]
    try:
        want = int(given, 16)
    except ValueError:
        raise ProtocolError("truncated") from None
    if not body.isascii() or not body.isprintable():
        raise ProtocolError("non-ascii")
    if checksum(body) != want:
        raise ProtocolError("checksum")
    fields = body.split(",")
    address = fields[0]
    if address.startswith("P"):
        return Ignored("proprietary")
    if len(address) != 5:
        raise ProtocolError("bad address")
    talker, kind = address[:2], address[2:]
    decoder = _DECODERS.get(kind)
    if decoder is None:
        return Ignored(kind)
    try:
        return decoder(talker, fields[1:])
    except _Implausible:
        raise ProtocolError("implausible") from None
    except (ValueError, IndexError):
        raise ProtocolError("bad field") from None


def _digits(s: str) -> int:
    if not s.isdigit():  # int() would take "-5", " 5" and "٥"
        raise ValueError(s)
    return int(s)


def _number(s: str) -> float:
    x = float(s)
    if not math.isfinite(x):  # float() takes "nan" and "inf"
        raise _Implausible(s)
    return x


def _opt_float(s: str) -> Optional[float]:
    return _number(s) if s else None


def _in_range(x: Optional[float], lo: float, hi: float) -> Optional[float]:
    if x is not None and not lo <= x <= hi:
        raise _Implausible(str(x))
    return x


def _opt_int(s: str) -> Optional[int]:
    if s.startswith("-") and s[1:].isdigit():
        raise _Implausible(s)  # a count below zero (-5 satellites)
    return _digits(s) if s else None


def _time(s: str) -> Optional[float]:
    if not s:
        return None
    h, m, sec = _digits(s[0:2]), _digits(s[2:4]), _number(s[4:])
    if h > 23 or m > 59 or not 0 <= sec < 61:
        raise _Implausible(s)
    return h * 3600.0 + m * SECONDS_PER_MINUTE + sec


def _angle(value: str, hemi: str, degree_digits: int, negative: str) -> Optional[float]:
    if not value or not hemi:
        return None
    if hemi not in ("NS" if degree_digits == 2 else "EW"):
        raise ValueError(hemi)
    minutes = _number(value[degree_digits:])
    if not 0 <= minutes < MINUTES_PER_DEGREE:
        raise _Implausible(value)
    deg = _digits(value[:degree_digits]) + minutes / MINUTES_PER_DEGREE
    if deg > (90.0 if degree_digits == 2 else 180.0):
        raise _Implausible(value)
    return -deg if hemi == negative else deg


def _gga(talker: str, f: list[str]) -> Gga:
    quality = _digits(f[5]) if f[5] else 0
    if quality > MAX_FIX_QUALITY:
        raise _Implausible(f[5])
    return Gga(talker=talker, utc_time_s=_time(f[0]), lat_deg=_angle(f[1], f[2], 2, "S"),
               lon_deg=_angle(f[3], f[4], 3, "W"), fix_quality=quality, satellites=_opt_int(f[6]),
               hdop=_in_range(_opt_float(f[7]), 0.0, MAX_HDOP),
               altitude_m=_in_range(_opt_float(f[8]), *ALTITUDE_RANGE_M))


def _rmc(talker: str, f: list[str]) -> Rmc:
    knots = _in_range(_opt_float(f[6]), 0.0, MAX_SPEED_MPS / KNOTS_TO_MPS)
    date = f[8]
    iso = None
    if len(date) == 6 and date.isdigit():
        yy = int(date[4:6])
        # RMC has two-digit years; NMEA 0183 appeared in 1983, so 80-99 are the 1900s.
        century = 1900 if yy >= RMC_CENTURY_PIVOT_YY else 2000
        try:
            iso = datetime.date(century + yy, int(date[2:4]), int(date[0:2])).isoformat()
        except ValueError:  # 31 February, month 13
            raise _Implausible(date) from None
    return Rmc(talker=talker, utc_time_s=_time(f[0]), valid=f[1] == "A", lat_deg=_angle(f[2], f[3], 2, "S"),
               lon_deg=_angle(f[4], f[5], 3, "W"), speed_mps=None if knots is None else knots * KNOTS_TO_MPS,
               course_deg=_in_range(_opt_float(f[7]), 0.0, 360.0), utc_date=iso)


def _vtg(talker: str, f: list[str]) -> Vtg:
    kmh = _opt_float(f[6]) if len(f) > 6 else None
    knots = _opt_float(f[4])
    speed = kmh * KMH_TO_MPS if kmh is not None else (None if knots is None else knots * KNOTS_TO_MPS)
    return Vtg(talker=talker, course_deg=_in_range(_opt_float(f[0]), 0.0, 360.0),
               speed_mps=_in_range(speed, 0.0, MAX_SPEED_MPS))


_DECODERS = {"GGA": _gga, "RMC": _rmc, "VTG": _vtg}


def format_time(utc_time_s: float) -> str:
    """hhmmss.ss for a time of day in seconds."""
    centi = int(round(utc_time_s * 100)) % (86400 * 100)
    h, rem = divmod(centi, 3600 * 100)
    m, rem = divmod(rem, 60 * 100)
    return f"{h:02d}{m:02d}{rem // 100:02d}.{rem % 100:02d}"


def _degrees_minutes(a: float, degree_digits: int) -> str:
    # Round once in micro-minutes so 59.9999996' becomes the next degree, never "60.000000".
    micro = int(round(abs(a) * MINUTES_PER_DEGREE * MICRO))
    d, m = divmod(micro, int(MINUTES_PER_DEGREE * MICRO))
    return f"{d:0{degree_digits}d}{m // MICRO:02d}.{m % MICRO:06d}"


def format_lat(lat_deg: float) -> tuple[str, str]:
    return _degrees_minutes(lat_deg, 2), "N" if lat_deg >= 0 else "S"


def format_lon(lon_deg: float) -> tuple[str, str]:
    return _degrees_minutes(lon_deg, 3), "E" if lon_deg >= 0 else "W"
