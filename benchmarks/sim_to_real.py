"""Sim-to-real: a patch model trained on procedural seedlings only (`agritwin.sim.weed_models`, no photo) scored
on the real seedling photos, split into a fixed tuning half and a held-out half.

    .venv/bin/python benchmarks/sim_to_real.py [--datasets DIR] [--seeds 0 39] [--cache FILE] [--tuning-only]
        [--set FIELD=VALUE ...] [--reverse]

The halves: per species, the photos sorted by file name, even positions (0, 2, 4, …) are the **tuning** half (the
generator's settings were chosen looking only at figures and statistics of these), odd positions the **held-out**
half (never looked at while the generator was designed). Prints balanced accuracy and per-species accuracy of
both halves and of all 480. The L2 penalty is chosen by CV with folds by rendered seed (no photo involved).
--cache keeps the photos' features in an .npz (they do not depend on the generator) between runs.
--set overrides a field of the generator's WeedModelParams (e.g. --set "chroma_gain_range=(0.1, 0.3)"): how the
neighbouring settings of a version were scored. --reverse also prints the other direction: a model trained on all
photos (L2 3) scored on procedural seedlings of seeds 1000–1029 (4 a seed, classes alternating).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from agritwin.perception.weeds.classifier import balanced_accuracy
from agritwin.perception.weeds.features import feature_names
from agritwin.perception.weeds.photo_training import (LabelledSet, PhotoTrainParams, choose_l2_rendered,
                                                      datasets_dir, fit, patch_matrix, per_species, photo_set)
from agritwin.perception.weeds.unit import WeedParams

REVERSE_SEEDS = range(1000, 1030)
REVERSE_L2 = 3.0


def half_index(group: np.ndarray) -> np.ndarray:
    """0 for the tuning half (even position within its species, in load order = file-name order), 1 held-out."""
    pos = np.zeros(len(group), dtype=int)
    seen: dict = {}
    for i, g in enumerate(group.tolist()):
        pos[i] = seen.get(g, 0)
        seen[g] = pos[i] + 1
    return pos % 2


def photos(root: Path, weed: WeedParams, cache: Path | None) -> LabelledSet:
    names = feature_names(weed.features)
    if cache is not None and cache.is_file():
        z = np.load(cache, allow_pickle=False)
        if tuple(z["names"].tolist()) == names:
            return LabelledSet(z["x"], z["y"], z["group"])
    data = photo_set(root, params=weed)
    if cache is not None:
        np.savez(cache, x=data.x, y=data.y, group=data.group, names=np.array(names))
    return data


def evaluate(root: Path, *, seeds, cache: Path | None = None, params: PhotoTrainParams = PhotoTrainParams(),
             generator=None, reverse: bool = False) -> dict:
    weed = WeedParams()
    names = feature_names(weed.features)
    real = photos(root, weed, cache)
    l2, rendered = choose_l2_rendered(seeds, params=params, weed_params=weed, names=names, generator=generator)
    pred = fit(rendered, l2=l2, names=names, params=params).predict(real.x)
    half = half_index(real.group)
    out = {"l2": l2, "rendered_patches": int(len(rendered.y))}
    for name, sel in (("tuning", half == 0), ("held_out", half == 1), ("all", np.ones(len(half), bool))):
        sub = LabelledSet(real.x[sel], real.y[sel], real.group[sel])
        out[name] = {"photos": int(sel.sum()), "balanced_accuracy": balanced_accuracy(sub.y, pred[sel]),
                     "per_species": per_species(sub, pred[sel])}
    if reverse:
        from agritwin.sim.weed_models import WeedModelParams, weed_patch

        gen = WeedModelParams() if generator is None else generator
        ims, y = [], []
        for s in REVERSE_SEEDS:
            rng = np.random.default_rng(s)
            for i in range(4):
                ims.append(weed_patch("narrow" if i % 2 else "broad", rng=rng, params=gen))
                y.append(i % 2)
        y = np.array(y)
        p = fit(real, l2=REVERSE_L2, names=names, params=params).predict(patch_matrix(ims, params=weed))
        out["reverse"] = {"seedlings": int(len(y)), "balanced_accuracy": balanced_accuracy(y, p),
                          "broad_right": float(np.mean(p[y == 0] == 0)), "narrow_right": float(np.mean(p[y == 1] == 1))}
    return out


def generator_params(assignments: list[str]):
    """WeedModelParams with FIELD=VALUE overrides (values as Python literals); ValueError naming a bad one."""
    import ast
    import dataclasses

    from agritwin.sim.weed_models import WeedModelParams

    fields = {f.name for f in dataclasses.fields(WeedModelParams)}
    over = {}
    for a in assignments:
        key, sep, value = a.partition("=")
        if not sep or key not in fields:
            raise ValueError(f"--set {a!r}: expected FIELD=VALUE with FIELD one of {', '.join(sorted(fields))}")
        try:
            over[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            raise ValueError(f"--set {a!r}: the value is not a Python literal") from None
    return dataclasses.replace(WeedModelParams(), **over)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--datasets", type=Path, default=datasets_dir())
    ap.add_argument("--seeds", type=int, nargs=2, default=[0, 39], metavar=("FIRST", "LAST"),
                    help="rendered training seeds, inclusive")
    ap.add_argument("--cache", type=Path, default=None)
    ap.add_argument("--tuning-only", action="store_true", help="print the tuning half only (while designing)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="override a WeedModelParams field of the generator (repeatable)")
    ap.add_argument("--reverse", action="store_true", help="also score a photo-trained model on the seedlings")
    args = ap.parse_args(argv)
    try:
        generator = generator_params(args.set)
    except ValueError as exc:
        print(exc, file=sys.stderr)
        return 2
    root = args.datasets / "seedlings-train"
    if not root.is_dir():
        print(f"no seedlings data set at {root} (set AGRITWIN_DATASETS)", file=sys.stderr)
        return 2
    if args.seeds[1] < args.seeds[0]:
        print("--seeds: LAST must not be below FIRST", file=sys.stderr)
        return 2
    r = evaluate(root, seeds=range(args.seeds[0], args.seeds[1] + 1), cache=args.cache, generator=generator,
                 reverse=args.reverse)
    if args.reverse:
        v = r["reverse"]
        print(f"photo-trained model on {v['seedlings']} seedlings: balanced accuracy {v['balanced_accuracy']:.3f} "
              f"(broad right {v['broad_right']:.3f}, narrow right {v['narrow_right']:.3f})")
    print(f"rendered-only model: {r['rendered_patches']} procedural patches, L2 {r['l2']:g} (folds by seed)")
    if args.tuning_only:
        for s, a in r["tuning"]["per_species"].items():
            print(f"  {s:26s} {a:7.3f}")
        print(f"  {'balanced accuracy (tuning)':26s} {r['tuning']['balanced_accuracy']:7.3f}")
        return 0
    print(f"{'species':28s} {'tuning':>7s} {'held-out':>9s} {'all':>6s}")
    for s in r["all"]["per_species"]:
        print(f"  {s:26s} {r['tuning']['per_species'][s]:7.3f} {r['held_out']['per_species'][s]:9.3f} "
              f"{r['all']['per_species'][s]:6.3f}")
    print(f"  {'balanced accuracy':26s} {r['tuning']['balanced_accuracy']:7.3f} "
          f"{r['held_out']['balanced_accuracy']:9.3f} {r['all']['balanced_accuracy']:6.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
