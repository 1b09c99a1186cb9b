"""A simulated GPS receiver that prints NMEA 0183 (RMC, VTG, GGA per epoch) from the true pose.

Truth (local ENU metres) → horizontal/vertical noise → WGS84 about the field origin → sentences. Outages are
intervals of simulated time in which the receiver still talks but reports no fix (GGA quality 0, RMC status V),
as a real one does under trees or next to a shed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agritwin.model.geodesy import GeoOrigin, enu_to_geodetic
from .nmea import KMH_TO_MPS, KNOTS_TO_MPS, encode, format_lat, format_lon, format_time
from .samples import TruthState

FULL_CIRCLE_DEG = 360.0
COMPASS_EAST_DEG = 90.0          # course is clockwise from north; yaw is counter-clockwise from east
SECONDS_PER_DAY = 86400.0


@dataclass(frozen=True)
class SimGpsParams:
    rate_hz: float = 5.0
    horizontal_noise_m: float = 0.5            # standard deviation per axis (east, north)
    vertical_noise_m: float = 1.0
    speed_noise_mps: float = 0.05
    fix_quality: int = 1                       # 1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float
    satellites: int = 9
    hdop: float = 0.9
    geoid_separation_m: float = 47.0
    outages_s: tuple[tuple[float, float], ...] = ()
    talker: str = "GP"
    start_utc_s: float = 12 * 3600.0           # simulated time 0 is 12:00:00 UTC
    date_ddmmyy: str = "010626"


@dataclass(frozen=True)
class SimFix:
    lat_deg: float
    lon_deg: float
    alt_m: float  # above the ellipsoid
    speed_mps: float
    course_deg: float  # clockwise from north


class SimGps:
    def __init__(self, params: SimGpsParams, *, origin: GeoOrigin, rng: np.random.Generator) -> None:
        self.params = params
        self.origin = origin
        self.rng = rng
        self._next_epoch = 0

    def in_outage(self, t_s: float) -> bool:
        return any(a <= t_s < b for a, b in self.params.outages_s)

    def feed(self, truth: TruthState) -> bytes:
        out = bytearray()
        period_s = 1.0 / self.params.rate_hz
        while self._next_epoch * period_s <= truth.stamp_s:
            out += self.epoch(truth, t_s=self._next_epoch * period_s)
            self._next_epoch += 1
        return bytes(out)

    def fix(self, truth: TruthState, *, t_s: float) -> SimFix | None:
        """The receiver's solution at epoch t_s (None in an outage): noisy position and velocity."""
        if self.in_outage(t_s):
            return None
        p = self.params
        e = truth.x_m + self.rng.normal(0.0, p.horizontal_noise_m)
        n = truth.y_m + self.rng.normal(0.0, p.horizontal_noise_m)
        u = truth.up_m + self.rng.normal(0.0, p.vertical_noise_m)
        lat, lon, alt = (float(v) for v in enu_to_geodetic(e, n, u, origin=self.origin))
        speed = abs(truth.speed_mps + self.rng.normal(0.0, p.speed_noise_mps))
        heading = truth.yaw_rad if truth.speed_mps >= 0 else truth.yaw_rad + math.pi
        course = (COMPASS_EAST_DEG - math.degrees(heading)) % FULL_CIRCLE_DEG
        return SimFix(lat_deg=lat, lon_deg=lon, alt_m=alt, speed_mps=speed, course_deg=course)

    def epoch(self, truth: TruthState, *, t_s: float) -> bytes:
        p = self.params
        utc = format_time((p.start_utc_s + t_s) % SECONDS_PER_DAY)
        tk = p.talker
        f = self.fix(truth, t_s=t_s)
        if f is None:
            return (encode(f"{tk}RMC,{utc},V,,,,,,,{p.date_ddmmyy},,,N")
                    + encode(f"{tk}VTG,,T,,M,,N,,K,N")
                    + encode(f"{tk}GGA,{utc},,,,,0,00,99.99,,M,,M,,"))
        la, ns = format_lat(f.lat_deg)
        lo, ew = format_lon(f.lon_deg)
        knots = f.speed_mps / KNOTS_TO_MPS
        kmh = f.speed_mps / KMH_TO_MPS
        course = f.course_deg
        return (encode(f"{tk}RMC,{utc},A,{la},{ns},{lo},{ew},{knots:.3f},{course:.2f},{p.date_ddmmyy},,,A")
                + encode(f"{tk}VTG,{course:.2f},T,,M,{knots:.3f},N,{kmh:.3f},K,A")
                + encode(f"{tk}GGA,{utc},{la},{ns},{lo},{ew},{p.fix_quality},{p.satellites:02d},{p.hdop:.1f},"
                         f"{f.alt_m - p.geoid_separation_m:.2f},M,{p.geoid_separation_m:.1f},M,,"))
