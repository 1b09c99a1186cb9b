"""Draw a row detection on its photo, like the paper's Fig. 7: strip borders, localization points, fitted rows."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from agritwin.perception.rows import RowDetection


@dataclass(frozen=True)
class OverlayStyle:
    """Colours are RGB; sizes in pixels."""

    strip_rgb: tuple[int, int, int] = (255, 255, 255)
    point_rgb: tuple[int, int, int] = (255, 0, 0)
    fill_rgb: tuple[int, int, int] = (255, 160, 0)
    row_rgb: tuple[int, int, int] = (0, 255, 255)
    center_rgb: tuple[int, int, int] = (255, 0, 255)
    line_px: int = 1
    point_radius_px: int = 2
    row_samples: int = 64


def draw_overlay(rgb: np.ndarray, detection: RowDetection, *, style: OverlayStyle | None = None) -> np.ndarray:
    """A copy of the RGB photo with the detection drawn on it."""
    s = style or OverlayStyle()
    out = np.ascontiguousarray(rgb).copy()
    width = out.shape[1]
    for y in detection.strip_bounds_px[1:-1]:
        cv2.line(out, (0, int(y)), (width - 1, int(y)), s.strip_rgb, s.line_px)
    ys = np.linspace(0, detection.height_px - 1, s.row_samples)
    for row in detection.rows:
        colour = s.center_rgb if row is detection.center else s.row_rgb
        pts = np.stack([row.x_at(ys), ys], axis=1).round().astype(np.int32)
        cv2.polylines(out, [pts.reshape(-1, 1, 2)], False, colour, s.line_px, cv2.LINE_AA)
        for x, y in row.filled_xy:
            cv2.circle(out, (int(round(x)), int(round(y))), s.point_radius_px, s.fill_rgb, -1)
    for x, y in zip(detection.points.x_px, detection.points.y_px):
        cv2.circle(out, (int(round(x)), int(round(y))), s.point_radius_px, s.point_rgb, -1)
    return out
