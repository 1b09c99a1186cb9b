"""A camera frame as the farmer sees it: the detected crop rows drawn on it, as a JPEG."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from agritwin.errors import ProtocolError
from agritwin.perception.overlay import draw_overlay
from agritwin.perception.rows import detect_rows


@dataclass(frozen=True)
class FrameParams:
    jpeg_quality: int = 80


def rows_jpeg(rgb: np.ndarray, *, params: FrameParams = FrameParams(), rows=None) -> bytes:
    """RGB frame → JPEG bytes of the frame with the navigation unit's row detection drawn on it (rows: the
    detection the robot already made of this frame; None: detected here)."""
    drawn = draw_overlay(rgb, detect_rows(rgb) if rows is None else rows)
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(drawn, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, params.jpeg_quality])
    if not ok:
        raise ProtocolError("frame: JPEG encoding failed")
    return buf.tobytes()
