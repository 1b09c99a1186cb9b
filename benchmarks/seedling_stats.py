"""Statistics of plant photos that the procedural seedlings (`agritwin.sim.weed_models`) are matched to: per
species (photos) or per kind (rendered), medians of the plant's share of the picture, its extent, its leaf width,
the number of parts, the leaf and soil colour (OpenCV HSV), excess green, the soil's texture and the sharpness.

    .venv/bin/python benchmarks/seedling_stats.py [--datasets DIR] [--half tuning|held_out|all] [--rendered N]
        [--features NAME,NAME,...]

--features prints, instead of the table above, the medians of the patch classifier's own features (names as in
`agritwin.perception.weeds.features.feature_names`, e.g. width_over_sqrt_area, skeleton_len_over_sqrt_area,
ellipse_axis_ratio_largest, tip_count_log, turn_mean_abs, exg_norm_std): the figures that say which rendered
form still sits on the wrong side for the rendered-only model.

Only figures like these (never the photos themselves) were used to design the generator, and only of the tuning
half (`--half tuning`: even positions per species in file-name order, see benchmarks/sim_to_real.py).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

from agritwin.perception.weeds.photo_training import datasets_dir, load_seedlings
from agritwin.perception.weeds.plant_features import skeleton
from agritwin.perception.weeds.regions import RegionParams, vegetation_mask
from agritwin.perception.greenness import excess_green

COLUMNS = ("share", "extent", "width", "parts", "leaf_h", "leaf_s", "leaf_v", "exg", "soil_h", "soil_s", "soil_v",
           "soil_tex", "sharp")


def image_stats(rgb: np.ndarray) -> np.ndarray:
    """One row of COLUMNS for an RGB photo: share = plant pixels / all; extent = the mask's box's longer side /
    the picture's; width = leaf width in pixels of a 150-px picture (area / skeleton length); parts = connected
    pieces ≥ 10 px; colours: medians in HSV; soil_tex = spread of the soil's grey level; sharp = spread of the
    Laplacian of the grey picture."""
    scale = 150.0 / max(rgb.shape[:2])
    if scale != 1.0:
        rgb = cv2.resize(rgb, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    mask = vegetation_mask(rgb, params=RegionParams()) > 0
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV).reshape(-1, 3).astype(float)
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    m = mask.reshape(-1)
    share = float(mask.mean())
    if mask.sum() < 10:
        return np.full(len(COLUMNS), np.nan)
    ys, xs = np.nonzero(mask)
    extent = max(np.ptp(ys) + 1, np.ptp(xs) + 1) / max(mask.shape)
    sk = skeleton(mask.astype(np.uint8)).sum()
    n, _, st, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    parts = int((st[1:, cv2.CC_STAT_AREA] >= 10).sum())
    leaf = np.median(hsv[m], axis=0)
    soil = np.median(hsv[~m], axis=0) if (~m).any() else np.full(3, np.nan)
    soil_tex = float(grey.reshape(-1)[~m].std()) if (~m).any() else np.nan
    sharp = float(cv2.Laplacian(grey, cv2.CV_32F).std())
    return np.array([share, extent, mask.sum() / max(sk, 1), parts, *leaf, float(np.median(excess_green(rgb)[mask])),
                     *soil, soil_tex, sharp])


def table(groups: dict[str, list[np.ndarray]]) -> str:
    lines = [f"{'group':26s} " + " ".join(f"{c:>8s}" for c in COLUMNS)]
    for g, ims in groups.items():
        rows = np.array([image_stats(im) for im in ims])
        med = np.nanmedian(rows, axis=0)
        lines.append(f"{g:26s} " + " ".join(f"{v:8.3g}" for v in med))
    return "\n".join(lines)


def feature_table(groups: dict[str, list[np.ndarray]], names: list[str]) -> str:
    """Medians per group of the named patch-classifier features, each photo masked as classify_patch masks it."""
    from agritwin.perception.weeds.features import feature_names
    from agritwin.perception.weeds.photo_training import patch_matrix
    from agritwin.perception.weeds.unit import WeedParams

    weed = WeedParams()
    known = feature_names(weed.features)
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"unknown feature(s) {', '.join(unknown)}; known: {', '.join(known)}")
    idx = [known.index(n) for n in names]
    lines = [f"{'group':26s} " + " ".join(f"{n[-11:]:>11s}" for n in names)]
    for g, ims in groups.items():
        med = np.median(patch_matrix(ims, params=weed)[:, idx], axis=0)
        lines.append(f"{g:26s} " + " ".join(f"{v:11.3g}" for v in med))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--datasets", type=Path, default=datasets_dir())
    ap.add_argument("--half", choices=("tuning", "held_out", "all"), default="tuning")
    ap.add_argument("--rendered", type=int, default=0, help="also N procedural patches per form (seeds 0…N−1)")
    ap.add_argument("--features", default=None, help="comma-separated patch-classifier features to print instead")
    args = ap.parse_args(argv)
    groups: dict[str, list[np.ndarray]] = {}
    root = args.datasets / "seedlings-train"
    if root.is_dir():
        images, _, species = load_seedlings(root)
        pos: dict = {}
        for im, s in zip(images, species):
            k = pos.get(s, 0)
            pos[s] = k + 1
            if args.half == "all" or (k % 2) == (0 if args.half == "tuning" else 1):
                groups.setdefault(s, []).append(im)
    elif not args.rendered:
        print(f"no seedlings data set at {root} (set AGRITWIN_DATASETS)", file=sys.stderr)
        return 2
    if args.rendered:
        from agritwin.sim.weed_models import BROAD_FORMS, NARROW_FORMS, weed_patch

        for form in NARROW_FORMS + BROAD_FORMS:
            kind = "narrow" if form in NARROW_FORMS else "broad"
            groups["~" + form] = [weed_patch(kind, rng=np.random.default_rng(s), form=form)
                                  for s in range(args.rendered)]
    if args.features:
        try:
            print(feature_table(groups, [n.strip() for n in args.features.split(",") if n.strip()]))
        except ValueError as exc:
            print(exc, file=sys.stderr)
            return 2
        return 0
    print(table(groups))
    return 0


if __name__ == "__main__":
    sys.exit(main())
