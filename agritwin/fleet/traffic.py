"""Where another robot may be, judged on what the central unit has heard of it (issue 17): pure geometry (shapely),
no clock, no simulation.

A robot moves only along paths it was granted. So after its newest report reached the central unit it is on the
path it was driving then (within reach of the reported point), or on a path granted to it since; each such path
starts where the robot stood when it was granted (its own report then), and by now it cannot have driven further
along it than (now - granted) x top speed. The region is a set of pieces, each a geometry the robot's centre is
within bound_m of (the report's error bound, or the bound of the position the grant started from); the caller
keeps its clearance (the robots' footprints) plus its own bound from every piece.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring

# shapely's buffer is a polygon inscribed in the circle (16 segments a quarter): widened by this factor its edges
# touch the circle from outside, so the polygon holds the whole disk.
_CIRCUMSCRIBE = 1.0 / math.cos(math.pi / 64)


@dataclass(frozen=True)
class HeardReport:
    """Another robot as traffic knows it: the newest position report the central unit received from it (or, before
    any, where the plan put it at the start), its error bound, when it was stamped, and whether it stood still
    then (it reported waiting or done: it had finished every path granted before)."""

    point: Point
    bound_m: float
    stamp_s: float
    parked: bool


@dataclass(frozen=True)
class Grant:
    """A path granted to a robot at granted_s, starting where it stood then (its own report, off by start_bound_m)."""

    granted_s: float
    path: LineString
    start_bound_m: float


@dataclass(frozen=True)
class Swept:
    """A piece of where a robot may be: its centre within bound_m of geometry."""

    geometry: BaseGeometry
    bound_m: float


def grants_since(log: Sequence[Grant], stamp_s: float) -> tuple[Grant, ...]:
    """What of a grant log still matters once a report stamped stamp_s is in: the grant the robot was driving then
    (the newest one before it) and every one since; the log keeps these, older ones can go."""
    before = [k for k, g in enumerate(log) if g.granted_s < stamp_s]
    return tuple(log[before[-1]:] if before else log)


def could_be(heard: HeardReport, log: Sequence[Grant], now_s: float, *, max_speed_mps: float) -> tuple[Swept, ...]:
    """Where the robot may be by now_s (see the module): the reported point; if it was moving then, the path it
    was driving within reach (age x top speed, plus the report's bound) of that point; and every path granted since
    the report, as far along as it can have driven since its grant."""
    pieces = [Swept(heard.point, heard.bound_m)]
    reach_m = max(0.0, now_s - heard.stamp_s) * max_speed_mps
    for grant in grants_since(log, heard.stamp_s):
        if grant.granted_s < heard.stamp_s:
            if heard.parked:
                continue  # it had finished that path when it reported waiting
            # On that path, though the report may be off it by its bound: the path within reach + bound of the point.
            disk = heard.point.buffer((reach_m + heard.bound_m) * _CIRCUMSCRIBE + 1e-9)
            near = grant.path.intersection(disk)
            if not near.is_empty:
                pieces.append(Swept(near, heard.bound_m))
            continue
        driven_m = min(grant.path.length, max(0.0, now_s - grant.granted_s) * max_speed_mps)
        start = Point(grant.path.coords[0])
        if driven_m <= 0.0:
            pieces.append(Swept(start, grant.start_bound_m))
        else:
            pieces.append(Swept(substring(grant.path, 0.0, driven_m), grant.start_bound_m))
    return tuple(pieces)


def margin_m(pieces: Sequence[Swept], geometry: BaseGeometry) -> float:
    """How far geometry keeps from the nearest place the robot's centre may be (negative: it may be on it)."""
    return min(geometry.distance(p.geometry) - p.bound_m for p in pieces)
