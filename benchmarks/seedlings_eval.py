"""Balanced accuracy of the weed unit on real plant photos (Aarhus plant seedlings, broad- vs narrow-leaf species),
by stratified k-fold cross-validation of the linear discriminant on the unit's features.

    .venv/bin/python benchmarks/seedlings_eval.py [--datasets DIR] [--folds 5] [--seed 0] [--per-species N]

The data set lives outside the repository (env AGRITWIN_DATASETS, default ../shared/datasets); it is read, never
copied. Also prints the shipped (rendered-trained) classifier's balanced accuracy on the photos, as transfer.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from agritwin.perception.weeds.classifier import LdaParams, balanced_accuracy, cross_validate
from agritwin.perception.weeds.features import FeatureParams, feature_names, region_features
from agritwin.perception.weeds.regions import RegionParams, vegetation_mask
from agritwin.perception.weeds.unit import default_classifier

NARROW_SPECIES = ("Black-grass", "Loose_Silky-bent", "Common_wheat", "Maize")
BROAD_SPECIES = ("Charlock", "Cleavers", "Common_Chickweed", "Fat_Hen", "Scentless_Mayweed", "Shepherds_Purse",
                 "Small-flowered_Cranesbill", "Sugar_beet")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


def datasets_dir() -> Path:
    default = Path(__file__).resolve().parents[1].parent / "shared" / "datasets"
    return Path(os.environ.get("AGRITWIN_DATASETS", default))


def load_seedlings(root: Path, *, per_species: int | None = None) -> tuple[list[np.ndarray], np.ndarray, list[str]]:
    """RGB photos, labels (0 broad, 1 narrow) and species of seedlings-train/ (missing species are skipped)."""
    images, labels, species = [], [], []
    for label, names in ((0, BROAD_SPECIES), (1, NARROW_SPECIES)):
        for name in names:
            files = sorted(f for f in (root / name).glob("*") if f.suffix.lower() in IMAGE_SUFFIXES)
            for f in files[:per_species]:
                bgr = cv2.imread(str(f), cv2.IMREAD_COLOR)
                if bgr is None:
                    continue
                images.append(np.ascontiguousarray(bgr[..., ::-1]))
                labels.append(label)
                species.append(name)
    return images, np.array(labels, dtype=int), species


def features(images, *, features_params: FeatureParams, region_params: RegionParams) -> np.ndarray:
    rows = []
    for rgb in images:
        mask = vegetation_mask(rgb, params=region_params)
        rows.append(region_features(rgb, mask, params=features_params))
    return np.array(rows)


def evaluate(root: Path, *, folds: int, seed: int, per_species: int | None = None) -> dict:
    """Cross-validated balanced accuracy of the CE-only and the full (CE + shape) features, and the transfer of the
    shipped classifier."""
    images, y, species = load_seedlings(root, per_species=per_species)
    if len(images) == 0:
        raise FileNotFoundError(f"{root}: no seedling photos")
    regions = RegionParams()
    full = FeatureParams()
    x = features(images, features_params=full, region_params=regions)
    names = feature_names(full)
    n_ce = len(feature_names(replace(full, shape=False)))
    result = {"photos": len(y), "narrow": int(y.sum()), "broad": int((y == 0).sum())}
    lda = LdaParams()
    result["ce_only"], _ = cross_validate(x[:, :n_ce], y, feature_names=names[:n_ce], k=folds,
                                          rng=np.random.default_rng(seed), params=lda)
    result["ce_shape"], pred = cross_validate(x, y, feature_names=names, k=folds, rng=np.random.default_rng(seed),
                                              params=lda)
    sp = np.array(species)
    result["per_species"] = {s: float(np.mean(pred[sp == s] == y[sp == s])) for s in dict.fromkeys(species)}
    result["shipped_transfer"] = balanced_accuracy(y, default_classifier().predict(x))
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--datasets", type=Path, default=datasets_dir())
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-species", type=int, default=None)
    args = ap.parse_args(argv)
    root = args.datasets / "seedlings-train"
    if not root.is_dir():
        print(f"no seedlings data set at {root} (set AGRITWIN_DATASETS)", file=sys.stderr)
        return 2
    r = evaluate(root, folds=args.folds, seed=args.seed, per_species=args.per_species)
    print(f"seedlings-train: {r['photos']} photos ({r['broad']} broad, {r['narrow']} narrow), "
          f"{args.folds}-fold stratified CV, seed {args.seed}")
    print(f"balanced accuracy, CE features only (5 scales x 4 angles): {r['ce_only']:.3f}")
    print(f"balanced accuracy, CE + mask shape features:              {r['ce_shape']:.3f}")
    print(f"shipped classifier (trained on rendered weeds), no refit:  {r['shipped_transfer']:.3f}")
    print("per-species accuracy (CE + shape, out of fold):")
    for s, a in r["per_species"].items():
        print(f"  {s:28s} {a:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
