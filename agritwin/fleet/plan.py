"""The coverage plan of a field for N robots: headlands → cells → row pieces → allocation → routes.

Offline and deterministic: the same field and parameters give the same plan, and `plan_json` the same bytes
(sorted keys, fixed rounding).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from shapely.geometry import Polygon

from agritwin.errors import ScenarioError
from agritwin.fleet.allocation import AllocationParams, allocate
from agritwin.fleet.cells import CellParams, boustrophedon_cells
from agritwin.fleet.headlands import HeadlandParams, WorkArea, headlands
from agritwin.fleet.route import RobotRoute, lawnmower
from agritwin.fleet.rowframe import RowFrame
from agritwin.fleet.swaths import RowPiece, SwathParams, crop_rows, row_pieces
from agritwin.model.geodesy import GeoOrigin, enu_to_geodetic
from agritwin.robot.turns import TurnParams
from agritwin.sim.field_spec import FieldSpec


@dataclass(frozen=True)
class PlanParams:
    # Rows stop this far short of an obstacle; None: as far as the field's headland width (room to turn).
    obstacle_margin_m: Optional[float] = None
    cells: CellParams = field(default_factory=CellParams)
    swaths: SwathParams = field(default_factory=SwathParams)
    turn: TurnParams = field(default_factory=TurnParams)
    allocation: AllocationParams = field(default_factory=AllocationParams)
    # JSON rounding: 1 mm in local metres, 1e-8 degree (about 1 mm) in WGS84.
    decimals_m: int = 3
    decimals_deg: int = 8


@dataclass(frozen=True)
class CoveragePlan:
    spec: FieldSpec
    robots: int
    frame: RowFrame
    area: WorkArea
    cells: tuple[Polygon, ...]  # local metres
    pieces: tuple[RowPiece, ...]  # row frame
    routes: tuple[RobotRoute, ...]  # one per robot; a robot without work has an empty route
    dropped_pieces: int

    @property
    def makespan_m(self) -> float:
        return max((r.path_length_m for r in self.routes), default=0.0)

    @property
    def total_m(self) -> float:
        return sum(r.path_length_m for r in self.routes)

    def piece_xy(self, piece: RowPiece) -> np.ndarray:
        """2×2 local metres: the piece's start and end (along the row direction)."""
        return self.frame.points_to_local([[piece.u_start_m, piece.v_m], [piece.u_end_m, piece.v_m]])


def plan_field(spec: FieldSpec, *, robots: int, params: PlanParams = PlanParams()) -> CoveragePlan:
    """Plan the coverage of the field's crop rows by `robots` robots. Raises ScenarioError for fields it cannot plan."""
    if robots < 1:
        raise ScenarioError(f"robots: at least one robot is needed, got {robots}")
    if spec.rows.shape != "straight":
        raise ScenarioError(f"rows.shape: the planner covers straight rows only, not '{spec.rows.shape}'")
    margin = spec.headland_width_m if params.obstacle_margin_m is None else params.obstacle_margin_m
    area = headlands(spec.perimeter, spec.obstacles,
                     params=HeadlandParams(width_m=spec.headland_width_m, obstacle_margin_m=margin))
    frame = RowFrame(origin_xy_m=tuple(spec.rows.start), direction_deg=spec.rows.direction_deg)
    region = frame.to_row(area.workable)
    cells_uv = boustrophedon_cells(region, params=params.cells)
    _, v_lo, _, v_hi = region.bounds
    pieces, dropped = row_pieces(cells_uv, crop_rows(spec.rows, v_range_m=(v_lo, v_hi)), params=params.swaths)
    if not pieces:
        raise ScenarioError("rows: no crop row lies in the field once the headlands and obstacles are cut out")
    blocks = allocate(pieces, robots=robots, turn=params.turn, params=params.allocation)
    routes = []
    for a, b in blocks.bounds:
        block = pieces[a:b + 1]
        options = [lawnmower(block, first_forward=f, params=params.turn) for f in (True, False)]
        routes.append(min(options, key=lambda r: r.turn_length_m))  # ties: forward first (min keeps the first)
    routes += [RobotRoute(passes=(), turn_lengths_m=())] * (robots - len(routes))
    return CoveragePlan(spec=spec, robots=robots, frame=frame, area=area,
                        cells=tuple(frame.to_local(c) for c in cells_uv), pieces=tuple(pieces), routes=tuple(routes),
                        dropped_pieces=dropped)


def _r(x: float, decimals: int) -> float:
    return round(float(x), decimals) + 0.0  # + 0.0 turns -0.0 into 0.0, so the bytes do not depend on the sign


def plan_dict(plan: CoveragePlan, *, params: PlanParams = PlanParams()) -> dict:
    """The plan as JSON-able data: local metres, and WGS84 [lat, lon] when the field has an origin."""
    origin = plan.spec.origin_wgs84
    dm, dd = params.decimals_m, params.decimals_deg
    geo = GeoOrigin(origin.lat_deg, origin.lon_deg, origin.alt_m) if origin is not None else None

    def xy(p) -> list[float]:
        return [_r(p[0], dm), _r(p[1], dm)]

    def wgs(p) -> list[float]:
        lat, lon, _ = enu_to_geodetic(p[0], p[1], 0.0, origin=geo)
        return [_r(lat, dd), _r(lon, dd)]

    rows = []
    ends = {}
    for piece in plan.pieces:
        start, end = plan.piece_xy(piece)
        ends[piece.id] = (start, end)
        row = {"id": piece.id, "crop_row": piece.crop_row, "cell": piece.cell, "start": xy(start), "end": xy(end),
               "length_m": _r(piece.length_m, dm)}
        if origin is not None:
            row["start_wgs84"], row["end_wgs84"] = wgs(start), wgs(end)
        rows.append(row)
    robots_plan = []
    for k, route in enumerate(plan.routes):
        waypoints = []
        for p in route.passes:
            start, end = ends[p.piece.id]
            for kind, point in (("entry", start if p.forward else end), ("exit", end if p.forward else start)):
                wp = {"row": p.piece.id, "kind": kind, "xy": xy(point)}
                if origin is not None:
                    wp["wgs84"] = wgs(point)
                waypoints.append(wp)
        robots_plan.append({
            "robot": f"r{k + 1}", "rows": [p.piece.id for p in route.passes],
            "forward": [p.forward for p in route.passes], "waypoints": waypoints,
            "row_length_m": _r(route.row_length_m, dm), "turn_length_m": _r(route.turn_length_m, dm),
            "path_length_m": _r(route.path_length_m, dm),
        })
    spec = plan.spec
    return {
        "field": spec.name, "robots": plan.robots, "row_direction_deg": spec.rows.direction_deg,
        "row_spacing_m": spec.rows.spacing_m, "headland_width_m": spec.headland_width_m, "fill": spec.rows.fill,
        "cells": [{"id": i, "polygon": [xy(p) for p in np.asarray(c.exterior.coords)[:-1]]} for i, c in enumerate(plan.cells)],
        "rows": rows, "robots_plan": robots_plan, "dropped_short_pieces": plan.dropped_pieces,
        "makespan_m": _r(plan.makespan_m, dm), "total_m": _r(plan.total_m, dm),
    }


def plan_json(plan: CoveragePlan, *, params: PlanParams = PlanParams()) -> str:
    return json.dumps(plan_dict(plan, params=params), sort_keys=True, indent=1) + "\n"
