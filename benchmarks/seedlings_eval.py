"""Held-out balanced accuracy of the weed unit's patch classifier on real plant photos (Aarhus plant seedlings,
broad- vs narrow-leaf species): nested cross-validation with the L2 penalty chosen inside each outer training fold.

    .venv/bin/python benchmarks/seedlings_eval.py [--datasets DIR] [--folds 5] [--seeds 0 1] [--per-species N]
                                                  [--source real|both] [--model FILE]

--source both also renders weeds (PyBullet, seeds 0–39) and adds them to every training side. --model scores a
model file (e.g. a `--source rendered` one) on every photo without refitting: the sim-to-real figure. The data set
lives outside the repository (env AGRITWIN_DATASETS, default ../shared/datasets); it is read, never copied.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from agritwin.perception.weeds.classifier import balanced_accuracy
from agritwin.perception.weeds.features import feature_names
from agritwin.perception.weeds.model import WeedModelError, load_model
from agritwin.perception.weeds.photo_training import (PhotoTrainParams, datasets_dir, load_seedlings, nested_cv,
                                                      per_species, photo_set, rendered_set)
from agritwin.perception.weeds.unit import WeedParams, patch_classifier

__all__ = ["datasets_dir", "evaluate", "load_seedlings"]


def evaluate(root: Path, *, folds: int = 5, seeds=(0,), per_species_n: int | None = None, source: str = "real",
             model: Path | None = None, params: PhotoTrainParams = PhotoTrainParams()) -> dict:
    """Nested-CV held-out figures per CV seed (and their mean), or a model file's score on every photo."""
    weed = WeedParams()
    photos = photo_set(root, params=weed, per_species=per_species_n)
    out = {"photos": int(len(photos.y)), "narrow": int(photos.y.sum()), "broad": int((photos.y == 0).sum())}
    if model is not None:
        clf = patch_classifier(load_model(model), weed)
        pred = clf.predict(photos.x)
        out["model"] = {"balanced_accuracy": balanced_accuracy(photos.y, pred), "per_species": per_species(photos, pred)}
        return out
    names = feature_names(weed.features)
    always = rendered_set(params.train_seeds, params=weed) if source == "both" else None
    runs = []
    for seed in seeds:
        r = nested_cv(photos, names=names, params=replace(params, folds=folds, seed=seed), always=always)
        r.pop("predictions")
        runs.append({"seed": seed, **r})
    out["runs"] = runs
    out["balanced_accuracy_mean"] = float(np.mean([r["balanced_accuracy"] for r in runs]))
    out["per_species_min"] = {s: float(min(r["per_species"][s] for r in runs)) for s in runs[0]["per_species"]}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--datasets", type=Path, default=datasets_dir())
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--per-species", type=int, default=None)
    ap.add_argument("--source", choices=("real", "both"), default="real")
    ap.add_argument("--model", type=Path, default=None, help="score this model file on every photo, no refit")
    args = ap.parse_args(argv)
    root = args.datasets / "seedlings-train"
    if not root.is_dir():
        print(f"no seedlings data set at {root} (set AGRITWIN_DATASETS)", file=sys.stderr)
        return 2
    if args.folds < 2:
        print("--folds must be at least 2", file=sys.stderr)
        return 2
    try:
        r = evaluate(root, folds=args.folds, seeds=args.seeds, per_species_n=args.per_species, source=args.source,
                     model=args.model)
    except WeedModelError as exc:
        print(exc, file=sys.stderr)
        return 2
    print(f"seedlings-train: {r['photos']} photos ({r['broad']} broad, {r['narrow']} narrow)")
    if "model" in r:
        print(f"{args.model} on every photo (no refit): balanced accuracy {r['model']['balanced_accuracy']:.3f}")
        for s, a in r["model"]["per_species"].items():
            print(f"  {s:28s} {a:.3f}")
        return 0
    print(f"nested {args.folds}-fold CV (L2 penalty chosen inside each training fold), training data: {args.source}")
    for run in r["runs"]:
        print(f"  CV seed {run['seed']}: balanced accuracy {run['balanced_accuracy']:.3f}, "
              f"L2 per fold {run['l2_per_fold']}")
    print(f"mean balanced accuracy: {r['balanced_accuracy_mean']:.3f}")
    print("per-species accuracy, out of fold (worst over the CV seeds):")
    for s, a in r["per_species_min"].items():
        print(f"  {s:28s} {a:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
