"""The feature vector of one plant region: CE values per filter scale and angle, optionally blob shape.

A region is an RGB patch plus its vegetation mask. The patch is resized so that the plant's longer side is
target_size_px, which makes the fixed-size kernels see a rendered 30-pixel weed and a 150-pixel photo alike.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np

from agritwin.perception.weeds.continuity import ANGLES_DEG, ContinuityParams, continuity_features
from agritwin.perception.weeds.filters import SCALES, FilterParams, edge_image
from agritwin.perception.weeds.plant_features import (PlantFeatureParams, normalise_patch, plant_feature_names,
                                                     plant_features)

SHAPE_FEATURES = ("solidity", "fill", "thickness", "elongation")


@dataclass(frozen=True)
class FeatureParams:
    """source: "grey" is the paper's greyscale input; "masked_grey" sets everything but vegetation to black first
    (soil, stones and straw then make no edges; the leaf outlines make the strongest ones).
    scales: the filter scales whose CE values enter the vector; shape: add the mask's shape features.
    target_size_px: the plant's longer side after resizing (0 keeps the patch as it is).
    plant: colour, Hu moments, convexity defects, skeleton width, texture and leaf-edge features
    (plant_features.py; None leaves them out)."""

    source: Literal["grey", "masked_grey"] = "masked_grey"
    scales: tuple[str, ...] = SCALES
    shape: bool = True
    target_size_px: int = 96
    opening_radii_fraction: tuple[float, ...] = (0.02, 0.04, 0.06, 0.08, 0.10, 0.13, 0.16, 0.20)
    # The high-pass drops the slow shading across a leaf, so the kernels respond to its outline and veins.
    filters: FilterParams = field(default_factory=lambda: FilterParams(frequency="highpass"))
    continuity: ContinuityParams = field(default_factory=ContinuityParams)
    plant: PlantFeatureParams | None = field(default_factory=PlantFeatureParams)


def feature_names(params: FeatureParams) -> tuple[str, ...]:
    names = tuple(f"ce_{s}_{a}" for s in params.scales for a in ANGLES_DEG)
    if params.shape:
        names += SHAPE_FEATURES + tuple(f"open_{r:g}" for r in params.opening_radii_fraction)
    if params.plant is not None:
        names += plant_feature_names()
    return names


def granulometry(mask: np.ndarray, *, radii_fraction: tuple[float, ...]) -> np.ndarray:
    """Share of the vegetation that survives a morphological opening with a disc of each radius (a fraction of the
    mask's longer side): broad leaves survive wide discs, thin blades vanish at the first ones."""
    m = (mask > 0).astype(np.uint8)
    area = float(m.sum())
    if area == 0:
        return np.zeros(len(radii_fraction))
    side = max(m.shape)
    out = []
    for f in radii_fraction:
        r = max(1, round(f * side))
        disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        out.append(float(cv2.morphologyEx(m, cv2.MORPH_OPEN, disc).sum()) / area)
    return np.array(out)


def shape_features(mask: np.ndarray) -> np.ndarray:
    """solidity (area / convex-hull area), fill (area / box area), thickness (mean distance to the background
    over the square root of the area: thin blades score low) and elongation (minor / major axis of the moments)."""
    m = (mask > 0).astype(np.uint8)
    area = float(m.sum())
    if area == 0:
        return np.zeros(len(SHAPE_FEATURES))
    pts = cv2.findNonZero(m)
    hull_area = max(cv2.contourArea(cv2.convexHull(pts)), 1.0)
    x, y, w, h = cv2.boundingRect(pts)
    dist = cv2.distanceTransform(np.pad(m, 1), cv2.DIST_L2, 3)
    mom = cv2.moments(m, binaryImage=True)
    cov = np.array([[mom["mu20"], mom["mu11"]], [mom["mu11"], mom["mu02"]]]) / area
    ev = np.linalg.eigvalsh(cov)
    elong = float(np.sqrt(max(ev[0], 0.0) / ev[1])) if ev[1] > 0 else 1.0
    return np.array([min(area / hull_area, 1.0), area / (w * h), float(dist.sum()) / area / np.sqrt(area), elong])


def region_features(rgb: np.ndarray, mask: np.ndarray, *, params: FeatureParams) -> np.ndarray:
    """Feature vector (in feature_names order) of one plant: an RGB uint8 patch and its uint8 vegetation mask."""
    extra = [] if params.plant is None else [plant_features(rgb, mask, params=params.plant)]
    rgb, mask = normalise_patch(rgb, mask, target_size_px=params.target_size_px)
    grey = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)
    if params.source == "masked_grey":
        grey = grey * mask
    # The patch's own border is not an edge of the plant: keep the edges that touch vegetation.
    near_plant = cv2.dilate(mask, np.ones((3, 3), np.uint8)) > 0
    parts = []
    for scale in params.scales:
        edges = edge_image(grey, scale=scale, params=params.filters) & near_plant
        parts.append(continuity_features(edges, params=params.continuity))
    if params.shape:
        parts.append(shape_features(mask))
        parts.append(granulometry(mask, radii_fraction=params.opening_radii_fraction))
    parts += extra
    return np.concatenate(parts) if parts else np.zeros(0)
