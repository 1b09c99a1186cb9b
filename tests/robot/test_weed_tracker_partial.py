"""Boxes cut by the image border and split class votes in the weed tracker (numpy only)."""

import math

import numpy as np
import pytest

from agritwin.camera_model import CameraModel
from agritwin.perception.weeds import WeedDetection
from agritwin.robot.weed_tracker import TrackerParams, WeedTracker, detections_to_ground
from agritwin.types import Pose2D

CAMERA = CameraModel()
WEED = np.array([1.2, 0.25])
RADIUS_M = 0.04


def box_of_disc(robot_x: float, kind: str = "broad", score: float = 0.95) -> WeedDetection:
    """The image box of a flat disc at WEED seen from a robot at (robot_x, 0) heading +x, cut by the image."""
    a = np.linspace(0, 2 * math.pi, 48, endpoint=False)
    rim = WEED - [robot_x, 0.0] + RADIUS_M * np.stack([np.cos(a), np.sin(a)], axis=1)
    uv, _ = CAMERA.ground_to_pixels(rim)
    x0, y0 = np.clip(np.floor(uv.min(axis=0) + 0.5), 0, None)
    x1 = min(np.floor(uv[:, 0].max() + 0.5), CAMERA.width_px - 1)
    y1 = min(np.floor(uv[:, 1].max() + 0.5), CAMERA.height_px - 1)
    return WeedDetection(int(x0), int(y0), int(x1 - x0 + 1), int(y1 - y0 + 1), kind, score, 0)


def whole_and_cut_positions() -> tuple[list[float], list[float]]:
    """Robot positions where the disc is wholly in view and the first three where its near side is below the
    image bottom (cut a little more each time; their ground positions stay inside the gate)."""
    whole, cut = [], []
    for x in np.arange(0.0, 0.9, 0.02):
        d = box_of_disc(float(x))
        (cut if d.y_px + d.height_px >= CAMERA.height_px else whole).append(float(x))
    return whole, cut[:3]


def test_boxes_touching_the_border_are_flagged_partial():
    whole, cut = whole_and_cut_positions()
    assert len(whole) >= 5 and len(cut) >= 2
    dets = [box_of_disc(whole[0]), box_of_disc(cut[-1]), WeedDetection(0, 100, 10, 10, "broad", 0.9, 0),
            WeedDetection(100, 0, 10, 10, "broad", 0.9, 0), WeedDetection(390, 100, 10, 10, "broad", 0.9, 0)]
    g = detections_to_ground(dets, camera=CAMERA, frame_pose=Pose2D(0.0, 0.0, 0.0), border_px=1)
    assert g.partial.tolist() == [False, True, True, True, True]


def run_track(partial_weight: float, *, cut_kind: str = "broad", narrow_every: int = 0):
    """Track the disc over all views: whole views broad (or every narrow_every-th one narrow), cut views cut_kind."""
    whole, cut = whole_and_cut_positions()
    tracker = WeedTracker(CAMERA, TrackerParams(partial_weight=partial_weight, edge_height_m=(0.0, 0.0)))
    for k, x in enumerate(whole + cut):
        kind = cut_kind if x in cut else ("narrow" if narrow_every and k % narrow_every == 0 else "broad")
        tracker.update([box_of_disc(x, kind)], frame_pose=Pose2D(x, 0.0, 0.0), t_s=0.1 * k)
    assert len(tracker.tracks) == 1
    return tracker.tracks[0], len(whole) + len(cut)


def test_cut_views_at_the_image_bottom_do_not_drag_the_track():
    kept, hits = run_track(0.01)
    dragged, _ = run_track(1.0)
    assert kept.hits == hits                      # partial views still keep the track alive
    assert np.linalg.norm(kept.xy - WEED) < 0.01 and kept.radius_m == pytest.approx(RADIUS_M, abs=0.01)
    # The nearest (heaviest) views are the cut ones: weighted fully they pull the track off.
    assert np.linalg.norm(dragged.xy - WEED) > np.linalg.norm(kept.xy - WEED) + 0.003


def test_cut_views_barely_vote_and_a_split_vote_asks_for_both_herbicides():
    track, _ = run_track(0.01, cut_kind="narrow")
    assert track.kind == "broad" and track.kinds == ("broad",)
    assert track.votes["narrow"] < 0.01 * track.votes["broad"]
    # A grass plant inside a rosette: one blob whose class flips in a third of the whole views.
    track, _ = run_track(0.01, narrow_every=3)
    assert track.kind == "broad" and track.kinds == ("broad", "narrow")
    # One view in eight (ten times the classifier's 1.2 % error on whole boxes) is still not a mixed patch.
    track, _ = run_track(0.01, narrow_every=8)
    assert track.kinds == ("broad",)
