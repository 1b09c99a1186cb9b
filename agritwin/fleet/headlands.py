"""Stage 1, headlands: the field perimeter shrunk by the headland width, minus the obstacles grown by their margin.

The headland is the strip where robots turn between rows, so no crop row may enter it; obstacles (a pond, a
pylon) get the same treatment: rows stop a margin short of them so a robot can turn there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from shapely.geometry import MultiPolygon, Polygon
from shapely.ops import unary_union
from shapely.validation import explain_validity

from agritwin.errors import ScenarioError


@dataclass(frozen=True)
class HeadlandParams:
    width_m: float
    obstacle_margin_m: float
    # Arcs of grown obstacles are drawn with this many segments per quarter circle (shapely's quad_segs).
    arc_segments_per_quarter: int = 8


@dataclass(frozen=True)
class WorkArea:
    """field: the perimeter; obstacles: as given; inner: field minus headland; workable: inner minus grown obstacles
    (where crop rows may lie). Local metres."""

    field: Polygon
    obstacles: tuple[Polygon, ...]
    inner: Polygon | MultiPolygon
    workable: Polygon | MultiPolygon


def _polygon(points: Sequence[Sequence[float]], where: str) -> Polygon:
    poly = Polygon(points)
    if not poly.is_valid:
        raise ScenarioError(f"{where}: not a simple polygon ({explain_validity(poly)})")
    if poly.area <= 0:
        raise ScenarioError(f"{where}: the polygon has no area")
    return poly


def _polygons_of(geom) -> list[Polygon]:
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and g.area > 0]


def as_polygonal(geom) -> Polygon | MultiPolygon:
    """Drop the lines and points a boolean operation may leave; keep the areas."""
    parts = _polygons_of(geom)
    if len(parts) == 1:
        return parts[0]
    return MultiPolygon(parts)


def headlands(perimeter: Sequence[Sequence[float]], obstacles: Sequence[Sequence[Sequence[float]]], *,
              params: HeadlandParams) -> WorkArea:
    """Validate the field's polygons and cut the headland and the obstacle margins out of it.
    Raises ScenarioError (naming the key) for a self-crossing polygon, an obstacle outside the field, or nothing left."""
    field = _polygon(perimeter, "perimeter")
    obs = tuple(_polygon(o, f"obstacles[{i}]") for i, o in enumerate(obstacles))
    for i, o in enumerate(obs):
        if not field.contains(o):
            raise ScenarioError(f"obstacles[{i}]: the obstacle is not inside the field perimeter")
    # Mitre joins keep the inner boundary's corners sharp; at reflex corners they cut deeper than a true offset,
    # which errs on the side of more turning room.
    inner = as_polygonal(field.buffer(-params.width_m, join_style="mitre"))
    if inner.is_empty:
        raise ScenarioError(f"headland_width_m: a {params.width_m} m headland leaves nothing of the field to plant")
    # shapely's arcs are inscribed polygons whose chords come closer than the radius; growing by r / cos(half the
    # chord angle) keeps every point of the chords at least the margin away.
    half_chord_rad = math.pi / (4 * params.arc_segments_per_quarter)
    grow_m = params.obstacle_margin_m / math.cos(half_chord_rad)
    grown = [o.buffer(grow_m, quad_segs=params.arc_segments_per_quarter) for o in obs]
    workable = as_polygonal(inner.difference(unary_union(grown))) if grown else inner
    if workable.is_empty:
        raise ScenarioError("obstacles: the obstacles and their margins cover the whole field")
    return WorkArea(field=field, obstacles=obs, inner=inner, workable=workable)
