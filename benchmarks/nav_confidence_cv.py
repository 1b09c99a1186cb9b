"""Nested cross-validation (by photo) of the row detection's confidence on crdld-shared, and of method "auto".

Usage: .venv/bin/python benchmarks/nav_confidence_cv.py [--datasets DIR] [--folds 5] [--fold-seed 14]
       [--max-perturbations 4] [--truth scorer|start0.9] [--write-weights [PATH]] [--ship probability|precision]
       [--cache FILE.npz] [--speed] [--stumps ROUNDS ...] [--drop-features NAME ...]
For every CRDLD photo the field detector (`FIELD_PARAMS`, its confidence switched off) runs once, the grid
detector once, and once more on each perturbation of `row_fallback.PERTURBATIONS`; a perturbation "votes" when
its re-detection has a row on the centre row. The label is the own-row hit of `nav_cv.py` (the detected centre row
within 2° and a tenth of the spacing of the true one, `crdld.truth` from ../shared/tools).
Outer folds (by photo, seeded): on the training photos only, the perturbations are chosen greedily (up to
--max-perturbations, each step the one that most raises the inner-fold AUC of the logistic model; a step is kept
only when it raises it), then the logistic model is fitted, (a) as a probability and (b) with its bias moved so
that 0.5 is where the share of hits among the highest inner out-of-fold scores first falls below 95 %
(`confidence.fit_for_precision`); the grid's own model likewise (no perturbations). The held-out photos of all folds are pooled: AUC, the share of hits among photos at ≥ 0.5, the
share of photos at ≥ 0.5 (coverage), a reliability table, and method "auto" (the more confident detector) against
each detector alone. --write-weights runs the same procedure on all photos and writes the JSON the module loads
(`agritwin/perception/confidence_field.json` by default). --truth start0.9 scores against the label's centre row
picked at 90 % of the height instead of its lowest labelled row (a diagnostic, see docs/navigation.md).
The shipped file: `--truth start0.9 --ship precision --write-weights` (docs/navigation.md, "Round 5": against
the scorer's truth no confidence can reach the rule). --drop-features leaves features out, to compare.
--cache keeps the detections' features and votes in a file (reused when it exists: delete it after changing the
detector); --speed times the stored perturbations' extra cost per frame.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import nav_cv  # noqa: E402
from agritwin.perception.confidence import (FEATURE_NAMES, FIELD_WEIGHTS_PATH, ConfidenceParams,  # noqa: E402
                                            confidence_dict, confidence_features, fit_for_precision, fit_logistic)
from agritwin.perception.row_fallback import PERTURBATIONS, StabilityParams, agrees  # noqa: E402
from agritwin.perception.rows import FIELD_PARAMS, detect_rows  # noqa: E402

CONFIDENT = 0.5
PRECISION = 0.95
INNER_FOLDS = 4
INNER_SEED = 114  # the precision cut's inner folds (by photo)
RELIABILITY_EDGES = (0.0, 0.2, 0.4, 0.5, 0.6, 0.8, 1.0001)
SPEED_PHOTOS = 20
START_FRAC = 0.9


def _truth_from(label: np.ndarray, crdld_truth, kind: str):
    if kind == "scorer":
        return crdld_truth(label)
    cut = label.copy()
    cut[int(START_FRAC * label.shape[0]) + 1:] = 0  # the centre run is picked at 90 % of the height
    return crdld_truth(cut)


def harvest(root: Path, truth_kind: str) -> dict:
    """Per CRDLD photo: the pencil's and the grid's features and own-row hits, and the perturbations' votes."""
    crdld_truth = nav_cv._tool(root, "crdld").truth
    folder = root / "crdld-shared"
    base = replace(FIELD_PARAMS, confidence=ConfidenceParams())
    grid_p = replace(base, method="grid")
    names = list(PERTURBATIONS)
    sp = StabilityParams()
    out = {"names": names, "feat": [], "own": [], "grid_feat": [], "grid_own": [], "votes": [], "own_scorer": [],
           "offset_frac": []}
    for i in sorted(int(f.stem) for f in (folder / "label").glob("*.jpg")):
        label = cv2.imread(str(folder / "label" / f"{i}.jpg"), cv2.IMREAD_GRAYSCALE)
        gt, gt_scorer = _truth_from(label, crdld_truth, truth_kind), crdld_truth(label)
        if gt is None or gt_scorer is None:
            continue  # the scorer skips photos whose label it cannot trace
        rgb = nav_cv._read_rgb(folder / "image" / f"{i}.jpg")
        det, grid = detect_rows(rgb, base), detect_rows(rgb, grid_p)
        h = det.height_px
        y = np.linspace(h - 1.0, (1.0 - sp.region_frac) * (h - 1.0), sp.n_samples)
        votes = []
        for name in names:
            # As row_fallback.stability: the re-detections without the consensus.
            rgb2, p2, xmap, ymap = PERTURBATIONS[name](rgb, replace(base, consensus=()), sp)
            votes.append(agrees(det, detect_rows(rgb2, p2), y=y, xmap=xmap, ymap=ymap, params=sp))
        out["feat"].append(confidence_features(det))
        out["own"].append(det.center is not None and nav_cv._crdld_hit(det.center, gt))
        out["grid_feat"].append(confidence_features(grid))
        out["grid_own"].append(grid.center is not None and nav_cv._crdld_hit(grid.center, gt))
        out["votes"].append(votes)
        out["own_scorer"].append(det.center is not None and nav_cv._crdld_hit(det.center, gt_scorer))
        out["offset_frac"].append(_offset_frac(det, gt))
    return {k: (np.array(v, float) if k != "names" else v) for k, v in out.items()}


def _offset_frac(det, gt) -> float:
    """Mean |x| offset of the centre row from the true one along the traced part, in the truth's row spacings."""
    if det.center is None:
        return float("inf")
    pts, _, _, spacing = gt
    return float(np.mean(np.abs(np.asarray(det.center.x_at(pts[:, 0].astype(float))) - pts[:, 1]))) / spacing


def auc(score, y) -> float:
    s, y = np.asarray(score, float), np.asarray(y, bool)
    pos, neg = s[y], s[~y]
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    return float(np.mean((pos[:, None] > neg[None, :]) + 0.5 * (pos[:, None] == neg[None, :])))


def folds(n: int, *, k: int, seed: int) -> np.ndarray:
    out = np.empty(n, np.int64)
    out[np.random.default_rng(seed).permutation(n)] = np.arange(n) % k
    return out


def with_stability(feat: np.ndarray, votes: np.ndarray, chosen: list[int]) -> np.ndarray:
    x = feat.copy()
    x[:, -1] = votes[:, chosen].mean(axis=1) if chosen else 0.0
    return x


def cv_auc(x: np.ndarray, y: np.ndarray, *, k: int, seed: int) -> float:
    f = folds(len(y), k=k, seed=seed)
    s = np.zeros(len(y))
    for j in range(k):
        w = fit_logistic(x[f != j], y[f != j])
        s[f == j] = w[0] + x[f == j] @ w[1:]
    return auc(s, y)


def choose_perturbations(feat, votes, y, *, max_n: int, seed: int) -> list[int]:
    """Greedy forward choice by inner-fold AUC; a step is taken only when it raises the AUC."""
    chosen: list[int] = []
    best = cv_auc(with_stability(feat, votes, chosen), y, k=INNER_FOLDS, seed=seed)
    while len(chosen) < max_n:
        trials = {j: cv_auc(with_stability(feat, votes, chosen + [j]), y, k=INNER_FOLDS, seed=seed)
                  for j in range(votes.shape[1]) if j not in chosen}
        j = max(trials, key=trials.get)
        if trials[j] <= best:
            break
        chosen.append(j)
        best = trials[j]
    return chosen


def fit(x, y, kind: str) -> np.ndarray:
    return fit_logistic(x, y) if kind == "probability" else fit_for_precision(x, y, precision=PRECISION, seed=INNER_SEED)


def prob(w: np.ndarray, x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-(w[0] + x @ w[1:])))


def nested(data: dict, *, k: int, seed: int, max_n: int) -> dict:
    """Held-out confidences (pencil and grid, each fit kind) and each fold's chosen perturbations."""
    y, gy = data["own"].astype(bool), data["grid_own"].astype(bool)
    f = folds(len(y), k=k, seed=seed)
    held = {key: np.zeros(len(y)) for key in ("pencil-probability", "pencil-precision", "grid-probability",
                                               "grid-precision", "pencil-base-probability")}
    picks = []
    for j in range(k):
        tr, te = f != j, f == j
        chosen = choose_perturbations(data["feat"][tr], data["votes"][tr], y[tr], max_n=max_n, seed=seed + 1 + j)
        picks.append([data["names"][c] for c in chosen])
        x = with_stability(data["feat"], data["votes"], chosen)
        for kind in ("probability", "precision"):
            held[f"pencil-{kind}"][te] = prob(fit(x[tr], y[tr], kind), x[te])
            held[f"grid-{kind}"][te] = prob(fit(data["grid_feat"][tr], gy[tr], kind), data["grid_feat"][te])
        held["pencil-base-probability"][te] = prob(fit(data["feat"][tr], y[tr], "probability"), data["feat"][te])
    return {"held": held, "picks": picks}


STUMP_QUANTILES = np.linspace(0.05, 0.95, 15)
STUMP_SHRINKAGE = 0.1


def fit_stumps(x: np.ndarray, y: np.ndarray, *, rounds: int) -> tuple[float, list]:
    """Gradient-boosted stumps (logistic loss, Newton steps, candidate cuts at feature quantiles): a small
    non-linear rival to the logistic model, tried and not kept (docs/navigation.md)."""
    rate = float(np.clip(y.mean(), 1e-3, 1 - 1e-3))
    f0 = float(np.log(rate / (1 - rate)))
    score = np.full(len(y), f0)
    cuts = [np.unique(np.quantile(x[:, j], STUMP_QUANTILES)) for j in range(x.shape[1])]
    stumps = []
    for _ in range(rounds):
        p = 1.0 / (1.0 + np.exp(-score))
        g, h = y - p, p * (1 - p)
        best = None
        for j in range(x.shape[1]):
            for t in cuts[j]:
                left = x[:, j] <= t
                gl, hl, gr, hr = g[left].sum(), h[left].sum() + 1.0, g[~left].sum(), h[~left].sum() + 1.0
                gain = gl * gl / hl + gr * gr / hr
                if best is None or gain > best[0]:
                    best = (gain, j, t, STUMP_SHRINKAGE * gl / hl, STUMP_SHRINKAGE * gr / hr)
        _, j, t, vl, vr = best
        score += np.where(x[:, j] <= t, vl, vr)
        stumps.append((j, t, vl, vr))
    return f0, stumps


def stumps_prob(model, x: np.ndarray) -> np.ndarray:
    f0, stumps = model
    score = np.full(len(x), f0)
    for j, t, vl, vr in stumps:
        score += np.where(x[:, j] <= t, vl, vr)
    return 1.0 / (1.0 + np.exp(-score))


def report(conf: np.ndarray, y: np.ndarray, name: str) -> str:
    sure = conf >= CONFIDENT
    prec = float(np.mean(y[sure])) if sure.any() else float("nan")
    return (f"{name:26s} AUC {auc(conf, y):.3f} | conf ≥ 0.5: {prec:.3f} hits, coverage {sure.mean():.2f} "
            f"({int(sure.sum())} photos) | mean conf {conf.mean():.3f} vs hit rate {y.mean():.3f}")


def reliability(conf: np.ndarray, y: np.ndarray) -> list[str]:
    lines = ["  | confidence | photos | hit rate |", "  |---|---|---|"]
    for lo, hi in zip(RELIABILITY_EDGES[:-1], RELIABILITY_EDGES[1:]):
        m = (conf >= lo) & (conf < hi)
        rate = f"{y[m].mean():.3f}" if m.any() else "–"
        lines.append(f"  | {lo:.1f}–{min(hi, 1.0):.1f} | {int(m.sum())} | {rate} |")
    return lines


def speed(root: Path, perturbations: tuple[str, ...]) -> str:
    """ms per frame of FIELD_PARAMS' detect_rows without and with the stability re-detections, back to back."""
    folder = root / "crdld-shared" / "image"
    frames = [nav_cv._read_rgb(p) for p in sorted(folder.glob("*.jpg"))[:SPEED_PHOTOS]]
    frames = [cv2.resize(f, (400, 300), interpolation=cv2.INTER_AREA) for f in frames]
    plain = replace(FIELD_PARAMS, confidence=replace(FIELD_PARAMS.confidence, perturbations=()))
    full = replace(FIELD_PARAMS, confidence=replace(FIELD_PARAMS.confidence, perturbations=perturbations))
    times = {}
    for _ in range(2):  # the second round counts (the first compiles and warms the caches)
        for name, p in (("plain", plain), ("stability", full)):
            t = time.perf_counter()
            for fr in frames:
                detect_rows(fr, p)
            times[name] = (time.perf_counter() - t) / len(frames) * 1e3
    return (f"400×300 frames: {times['plain']:.2f} ms without, {times['stability']:.2f} ms with "
            f"{len(perturbations)} re-detections ({times['stability'] / times['plain']:.1f}×; machine shared)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--datasets", type=Path, default=None, help="data sets root (default: AGRITWIN_DATASETS)")
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument("--fold-seed", type=int, default=14)
    parser.add_argument("--max-perturbations", type=int, default=4, help="most re-detections per frame (cost)")
    parser.add_argument("--truth", choices=("scorer", "start0.9"), default="scorer")
    parser.add_argument("--write-weights", nargs="?", type=Path, const=FIELD_WEIGHTS_PATH, default=None)
    parser.add_argument("--cache", type=Path, default=None, help="npz of the harvest (read if present, else written)")
    parser.add_argument("--ship", choices=("probability", "precision"), default="probability",
                        help="which fit --write-weights stores")
    parser.add_argument("--speed", action="store_true", help="also time the stability re-detections")
    parser.add_argument("--stumps", type=int, nargs="*", default=[],
                        help="also score boosted stumps on all votes with these round counts (outer folds only)")
    parser.add_argument("--drop-features", nargs="*", default=[], metavar="NAME",
                        help="leave these features (FEATURE_NAMES) out of the models, to compare")
    args = parser.parse_args()
    root = args.datasets or nav_cv.datasets_root()
    if not (root / "crdld-shared" / "label").is_dir():
        print(f"nav_confidence_cv: no crdld-shared under {root}", file=sys.stderr)
        return 2
    if args.folds < 2 or args.max_perturbations < 0:
        print("nav_confidence_cv: --folds must be ≥ 2 and --max-perturbations ≥ 0", file=sys.stderr)
        return 2
    cv2.setNumThreads(1)
    if args.cache is not None and args.cache.is_file():
        try:
            with np.load(args.cache) as z:
                data = {k: z[k] for k in z.files}
            data["names"] = [str(n) for n in data["names"]]
            cached_truth = str(data.pop("truth"))
        except (OSError, ValueError, KeyError) as exc:
            print(f"nav_confidence_cv: cannot read cache {args.cache}: {exc}", file=sys.stderr)
            return 2
        if data["names"] != list(PERTURBATIONS):
            print(f"nav_confidence_cv: {args.cache} holds other perturbations; delete it", file=sys.stderr)
            return 2
        if cached_truth != args.truth:
            print(f"nav_confidence_cv: {args.cache} holds another --truth", file=sys.stderr)
            return 2
        if data["feat"].shape[1] != len(FEATURE_NAMES):
            print(f"nav_confidence_cv: {args.cache} holds {data['feat'].shape[1]} features, not "
                  f"{len(FEATURE_NAMES)}; delete it", file=sys.stderr)
            return 2
    else:
        data = harvest(root, args.truth)
        if args.cache is not None:
            np.savez(args.cache, truth=args.truth, **data)
    if args.drop_features:
        if args.write_weights is not None:
            print("nav_confidence_cv: --drop-features is for comparison only, not with --write-weights",
                  file=sys.stderr)
            return 2
        unknown = [n for n in args.drop_features if n not in FEATURE_NAMES[:-1]]
        if unknown:
            print(f"nav_confidence_cv: --drop-features: unknown {', '.join(unknown)} (stability cannot be dropped: "
                  f"--max-perturbations 0)", file=sys.stderr)
            return 2
        keep = [j for j, n in enumerate(FEATURE_NAMES) if n not in args.drop_features]
        data["feat"], data["grid_feat"] = data["feat"][:, keep], data["grid_feat"][:, keep]
        print(f"features dropped (comparison only): {', '.join(args.drop_features)}")
    y, gy = data["own"].astype(bool), data["grid_own"].astype(bool)
    print(f"{len(y)} CRDLD photos (truth: {args.truth}); own-row hits: pencil {y.mean():.3f}, grid {gy.mean():.3f}, "
          f"either {np.mean(y | gy):.3f}; {args.folds} outer folds by photo, seed {args.fold_seed}")
    miss = ~y
    print(f"  misses a whole row off (centre row more than half a spacing from the true one): "
          f"{int(np.sum(miss & (data['offset_frac'] > 0.5)))} of {int(miss.sum())}")
    if args.truth != "scorer":
        ys = data["own_scorer"].astype(bool)
        print(f"  against the scorer's truth: own-row hits {ys.mean():.3f}; scorer misses that are hits here "
              f"{int(np.sum(~ys & y))}, scorer hits that are misses here {int(np.sum(ys & ~y))}")
        # An oracle confidence (1 exactly on the hits here) scored against the scorer's truth: the ceiling of
        # the rule as the scorer counts, whatever the features.
        print(f"  oracle bound: of the photos whose centre row is a hit here, {ys[y].mean():.3f} are scorer hits")
    for j, name in enumerate(data["names"]):
        v = data["votes"][:, j].astype(bool)
        print(f"  vote {name:10s} share {v.mean():.2f}, hits when it agrees {y[v].mean() if v.any() else 0:.3f}, "
              f"when not {y[~v].mean() if (~v).any() else 0:.3f} (all photos, not held out)")
    res = nested(data, k=args.folds, seed=args.fold_seed, max_n=args.max_perturbations)
    print("held out: perturbations chosen per fold: " + "; ".join(",".join(p) or "none" for p in res["picks"]))
    held = res["held"]
    print(report(held["pencil-base-probability"], y, "pencil, 8 features (before)"))
    for kind in ("probability", "precision"):
        print(report(held[f"pencil-{kind}"], y, f"pencil + stability, {kind}"))
        if args.truth != "scorer":
            sure = held[f"pencil-{kind}"] >= CONFIDENT
            print(f"  the same confidences against the scorer's truth: {data['own_scorer'][sure].mean():.3f} hits "
                  f"at ≥ 0.5 ({int(sure.sum())} photos)")
        print("\n".join(reliability(held[f"pencil-{kind}"], y)))
        print(report(held[f"grid-{kind}"], gy, f"grid, {kind}"))
        pick_grid = held[f"grid-{kind}"] > held[f"pencil-{kind}"]
        auto_hit = np.where(pick_grid, gy, y)
        auto_conf = np.maximum(held[f"grid-{kind}"], held[f"pencil-{kind}"])
        print(f"  auto ({kind} models): own-row hit {auto_hit.mean():.3f} (pencil alone {y.mean():.3f}, grid alone "
              f"{gy.mean():.3f}), grid chosen on {pick_grid.mean():.2f} of photos")
        print("  " + report(auto_conf, auto_hit.astype(bool), f"auto ({kind})"))
    for rounds in args.stumps:
        x = np.column_stack([data["feat"], data["votes"], data["votes"].mean(axis=1)])
        f = folds(len(y), k=args.folds, seed=args.fold_seed)
        conf = np.zeros(len(y))
        for j in range(args.folds):
            conf[f == j] = stumps_prob(fit_stumps(x[f != j], y[f != j], rounds=rounds), x[f == j])
        print(report(conf, y, f"stumps, {rounds} rounds, all votes"))
    if args.write_weights is not None:
        chosen = choose_perturbations(data["feat"], data["votes"], y, max_n=args.max_perturbations,
                                      seed=args.fold_seed)
        x = with_stability(data["feat"], data["votes"], chosen)
        w, gw = fit(x, y, args.ship), fit(data["grid_feat"], gy, args.ship)
        grid_params = ConfidenceParams(bias=float(gw[0]), weights=tuple(float(v) for v in gw[1:]))
        params = ConfidenceParams(bias=float(w[0]), weights=tuple(float(v) for v in w[1:]),
                                  perturbations=tuple(data["names"][c] for c in chosen), grid=grid_params)
        try:
            args.write_weights.write_text(json.dumps(confidence_dict(params), indent=1) + "\n")
        except OSError as exc:
            print(f"nav_confidence_cv: cannot write {args.write_weights}: {exc}", file=sys.stderr)
            return 2
        print(f"wrote {args.write_weights} ({args.ship} fit on all {len(y)} photos; perturbations "
              f"{', '.join(params.perturbations) or 'none'})")
    if args.speed:
        shipped = params.perturbations if args.write_weights is not None else FIELD_PARAMS.confidence.perturbations
        print(speed(root, shipped))
    return 0


if __name__ == "__main__":
    sys.exit(main())
