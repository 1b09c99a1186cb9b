"""Top-down picture of a coverage plan: field, headland line, obstacles, cells, rows coloured by robot."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from shapely.geometry import Polygon

from agritwin.fleet.plan import CoveragePlan
from agritwin.viz.field_map import MapCanvas, MapParams, legend

# BGR (OpenCV writes the file); robots beyond the palette reuse it in order.
ROBOT_COLOURS_BGR = (
    (40, 40, 220), (220, 120, 20), (40, 170, 40), (200, 40, 200), (20, 190, 230), (160, 160, 20),
    (120, 60, 200), (30, 110, 160),
)


@dataclass(frozen=True)
class PlanMapParams:
    map: MapParams = MapParams()
    headland_bgr: tuple[int, int, int] = (120, 150, 175)
    obstacle_bgr: tuple[int, int, int] = (170, 110, 40)
    cell_bgr: tuple[int, int, int] = (235, 235, 235)
    row_thickness_px: int = 2
    legend_row_px: int = 20


def _poly_px(canvas: MapCanvas, poly: Polygon) -> np.ndarray:
    return canvas.to_px(np.asarray(poly.exterior.coords)).round().astype(np.int32)


def _parts(geom) -> list[Polygon]:
    return list(getattr(geom, "geoms", [geom]))


def draw_plan(plan: CoveragePlan, *, params: PlanMapParams = PlanMapParams()) -> np.ndarray:
    mp = params.map
    lo, hi = np.asarray(plan.area.field.bounds[:2]), np.asarray(plan.area.field.bounds[2:])
    span = np.maximum(hi - lo, 1e-3)
    scale = (mp.max_size_px - 2 * mp.margin_px) / float(span.max())
    w = int(span[0] * scale) + 2 * mp.margin_px
    h = int(span[1] * scale) + 2 * mp.margin_px
    extra = params.legend_row_px * (len(plan.routes) + 1)
    img = np.full((h + extra, w, 3), mp.background_bgr, dtype=np.uint8)
    canvas = MapCanvas(image=img, scale_px_per_m=scale, origin_m=lo, height_px=h, margin_px=mp.margin_px)
    cv2.fillPoly(img, [_poly_px(canvas, plan.area.field)], mp.soil_bgr)
    cv2.polylines(img, [_poly_px(canvas, plan.area.field)], True, (30, 30, 30), 2, cv2.LINE_AA)
    for part in _parts(plan.area.inner):
        cv2.polylines(img, [_poly_px(canvas, part)], True, params.headland_bgr, 1, cv2.LINE_AA)
    for obstacle in plan.area.obstacles:
        cv2.fillPoly(img, [_poly_px(canvas, obstacle)], params.obstacle_bgr)
    for i, cell in enumerate(plan.cells):
        for part in _parts(cell):
            cv2.polylines(img, [_poly_px(canvas, part)], True, params.cell_bgr, 1, cv2.LINE_AA)
        c = canvas.to_px(np.asarray(cell.representative_point().coords))[0].round().astype(int)
        cv2.putText(img, f"c{i}", (int(c[0]), int(c[1])), cv2.FONT_HERSHEY_SIMPLEX, 0.45, params.cell_bgr, 1, cv2.LINE_AA)
    items = []
    for k, route in enumerate(plan.routes):
        colour = ROBOT_COLOURS_BGR[k % len(ROBOT_COLOURS_BGR)]
        points = []
        for p in route.passes:
            start, end = plan.piece_xy(p.piece)
            points += [start, end] if p.forward else [end, start]
        if points:
            px = canvas.to_px(np.asarray(points)).round().astype(np.int32)
            for j in range(0, len(px), 2):  # rows thick, headland joins thin
                cv2.line(img, tuple(map(int, px[j])), tuple(map(int, px[j + 1])), colour, params.row_thickness_px, cv2.LINE_AA)
            for j in range(1, len(px) - 1, 2):
                cv2.line(img, tuple(map(int, px[j])), tuple(map(int, px[j + 1])), colour, 1, cv2.LINE_AA)
        items.append((f"r{k + 1}: {len(route.passes)} rows, {route.path_length_m:.1f} m", colour))
    legend(img, items, origin=(10, h + params.legend_row_px))
    cv2.putText(img, f"{plan.spec.name}: makespan {plan.makespan_m:.1f} m, total {plan.total_m:.1f} m",
                (10, h + params.legend_row_px * (len(plan.routes) + 1) - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                (20, 20, 20), 1, cv2.LINE_AA)
    return img
