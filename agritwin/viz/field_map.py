"""Top-down map of a field's ground truth: perimeter, row centre-lines, crop plants and weeds by class."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from agritwin.sim.field import KIND_BROAD, KIND_CROP, KIND_NARROW, FieldModel

# BGR, since OpenCV writes the file
COLOURS_BGR = {
    KIND_CROP: (40, 150, 40),
    KIND_BROAD: (40, 40, 220),
    KIND_NARROW: (220, 120, 20),
}


@dataclass(frozen=True)
class MapParams:
    max_size_px: int = 1600
    margin_px: int = 30
    background_bgr: tuple[int, int, int] = (200, 215, 225)
    soil_bgr: tuple[int, int, int] = (70, 100, 130)


@dataclass(frozen=True)
class MapCanvas:
    """An image and the transform from local metres to its pixels (y up on the page)."""

    image: np.ndarray
    scale_px_per_m: float
    origin_m: np.ndarray
    height_px: int
    margin_px: int

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        u = (xy[:, 0] - self.origin_m[0]) * self.scale_px_per_m + self.margin_px
        v = self.height_px - self.margin_px - (xy[:, 1] - self.origin_m[1]) * self.scale_px_per_m
        return np.stack([u, v], axis=1)


def draw_field_map(field: FieldModel, *, params: MapParams = MapParams(), extra_height_px: int = 0) -> MapCanvas:
    per = field.perimeter
    lo, hi = per.min(axis=0), per.max(axis=0)
    span = np.maximum(hi - lo, 1e-3)
    scale = (params.max_size_px - 2 * params.margin_px) / float(span.max())
    w = int(span[0] * scale) + 2 * params.margin_px
    h = int(span[1] * scale) + 2 * params.margin_px
    img = np.full((h + extra_height_px, w, 3), params.background_bgr, dtype=np.uint8)
    canvas = MapCanvas(image=img, scale_px_per_m=scale, origin_m=lo, height_px=h, margin_px=params.margin_px)
    poly = canvas.to_px(per).round().astype(np.int32)
    cv2.fillPoly(img, [poly], params.soil_bgr)
    cv2.polylines(img, [poly], True, (30, 30, 30), 2, cv2.LINE_AA)
    for row in field.rows:
        pts = canvas.to_px(row.centerline).round().astype(np.int32)
        cv2.polylines(img, [pts], False, (90, 130, 90), 1, cv2.LINE_AA)
    pl = field.plants
    px = canvas.to_px(pl.xy).round().astype(np.int32)
    radius = np.maximum(1, (pl.radius_m * scale).round().astype(int))
    for kind, colour in COLOURS_BGR.items():
        for i in np.nonzero(pl.kind == kind)[0]:
            cv2.circle(img, (int(px[i, 0]), int(px[i, 1])), int(radius[i]), colour, -1)
    return canvas


def legend(img: np.ndarray, items: list[tuple[str, tuple[int, int, int]]], *, origin=(10, 20)) -> None:
    x, y = origin
    for text, colour in items:
        cv2.circle(img, (x + 6, y - 5), 6, colour, -1)
        cv2.putText(img, text, (x + 18, y), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (20, 20, 20), 1, cv2.LINE_AA)
        y += 20
