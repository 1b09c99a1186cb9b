"""Splitting touching plants: a grass tuft's thin blades off a rosette become their own blob; lone plants stay whole."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np

from agritwin.perception.weeds.regions import SplitParams, split_thin_parts


def _split(mask, exg=None, params=SplitParams()):
    if exg is None:  # the tuft (right of x = 47) is yellower than the rosette, as in the rendered fields
        exg = np.where(mask > 0, 80, 0).astype(np.uint8)
        exg[:, 47:] = np.where(mask[:, 47:] > 0, 50, 0)
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    return n, split_thin_parts(mask, exg, labels, stats, centroids, params=params)


def _tuft(mask, x, y):
    for dx in (-14, -6, 3, 11):
        cv2.line(mask, (x, y), (x + dx, y - 22), 1, 1)


def test_grass_against_a_rosette_is_split_off():
    mask = np.zeros((80, 100), np.uint8)
    cv2.circle(mask, (35, 45), 12, 1, -1)
    _tuft(mask, 52, 48)  # blades start just inside the rosette's rim
    n, (labels, stats, centroids, changed) = _split(mask)
    assert n == 2 and len(stats) == 3
    piece = 2
    assert stats[piece, cv2.CC_STAT_AREA] >= SplitParams().min_thin_px
    assert centroids[piece][0] > 45  # the tuft, right of the rosette
    assert stats[1, cv2.CC_STAT_AREA] + stats[piece, cv2.CC_STAT_AREA] == int(mask.sum())
    assert set(changed.tolist()) == {1, 2}
    assert np.count_nonzero(labels == piece) == stats[piece, cv2.CC_STAT_AREA]


def test_lone_plants_stay_whole():
    for draw in (lambda m: cv2.circle(m, (40, 40), 12, 1, -1), lambda m: _tuft(m, 40, 60)):
        mask = np.zeros((80, 80), np.uint8)
        draw(mask)
        n, (labels, stats, _, changed) = _split(mask)
        assert len(stats) == n and len(changed) == 0


def test_colour_gate_keeps_a_same_coloured_piece_attached():
    mask = np.zeros((80, 100), np.uint8)
    cv2.circle(mask, (35, 45), 12, 1, -1)
    _tuft(mask, 52, 48)
    exg = np.where(mask > 0, 80, 0).astype(np.uint8)
    gated = replace(SplitParams(), min_exg_contrast_grey=10.0)
    assert len(_split(mask, exg, gated)[1][1]) == 2
    exg[:, 47:] = np.where(mask[:, 47:] > 0, 120, 0)  # another plant, another colour
    assert len(_split(mask, exg, gated)[1][1]) == 3


def test_disabled_changes_nothing():
    mask = np.zeros((80, 100), np.uint8)
    cv2.circle(mask, (35, 45), 12, 1, -1)
    _tuft(mask, 52, 48)
    n, (labels, stats, _, changed) = _split(mask, params=replace(SplitParams(), enabled=False))
    assert len(stats) == n and len(changed) == 0
