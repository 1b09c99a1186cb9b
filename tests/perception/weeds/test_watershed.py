"""The watershed alternative of blob splitting: touching plants of different colour become two blobs; a lone plant
and two touching plants of one colour stay whole; bad method names are refused."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import pytest

from agritwin.perception.weeds.regions import SplitParams
from agritwin.perception.weeds.watershed import split_watershed

WATERSHED = SplitParams(method="watershed")


def _split(mask, exg, params=WATERSHED):
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    return n, split_watershed(mask, exg, labels, stats, centroids, params=params)


def _pair(right_exg: int):
    mask = np.zeros((80, 110), np.uint8)
    cv2.circle(mask, (35, 40), 14, 1, -1)
    cv2.circle(mask, (58, 40), 12, 1, -1)  # overlapping the first one by a few pixels
    exg = np.where(mask > 0, 80, 0).astype(np.uint8)
    exg[:, 48:] = np.where(mask[:, 48:] > 0, right_exg, 0)
    return mask, exg


def test_touching_plants_of_two_colours_split_at_the_neck():
    mask, exg = _pair(40)
    n, (labels, stats, centroids, changed) = _split(mask, exg)
    assert n == 2 and len(stats) == 3
    assert centroids[2][0] > 52 and centroids[1][0] < 40  # the right plant is the new blob
    assert stats[1, cv2.CC_STAT_AREA] + stats[2, cv2.CC_STAT_AREA] <= int(mask.sum())
    assert stats[2, cv2.CC_STAT_AREA] > 300
    assert set(changed.tolist()) == {1, 2}
    assert np.count_nonzero(labels == 2) == stats[2, cv2.CC_STAT_AREA]


def test_one_colour_or_one_plant_stays_whole():
    mask, exg = _pair(80)
    n, (_, stats, _, changed) = _split(mask, exg)
    assert len(stats) == n and len(changed) == 0
    lone = np.zeros((80, 80), np.uint8)
    cv2.circle(lone, (40, 40), 15, 1, -1)
    n, (_, stats, _, changed) = _split(lone, np.where(lone > 0, 90, 0).astype(np.uint8))
    assert len(stats) == n and len(changed) == 0


def test_only_the_listed_blobs_are_split_and_disabled_splits_nothing():
    mask, exg = _pair(40)
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    assert len(split_watershed(mask, exg, labels, stats, centroids, params=WATERSHED, only=np.array([], int))[3]) == 0
    assert len(_split(mask, exg, replace(WATERSHED, enabled=False))[1][3]) == 0


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="method"):
        SplitParams(method="magic")
