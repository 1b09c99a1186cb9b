"""Cross-validated (held-out fold) scores of `detect_rows` on crbd-train (56) ∪ crdld-shared (250).

Usage: .venv/bin/python benchmarks/nav_cv.py [--datasets DIR] [--folds 5] [--fold-seed 14] [--candidates NAME,...]
       [--per-fold]
Every candidate setting (`CANDIDATES`: a name → RowParams) is run once over all 306 photos; then for each of K
folds (split by photo, a fixed seed) the candidate with the best training-fold objective (mean CRBD CRDA + CRDLD
scorer hit share, equal weights) is chosen and scored on the held-out fold, and a logistic confidence model is fitted
on the training fold only and judged on the held-out fold. The figures printed under "held-out" are pooled over the
K held-out folds, so every photo is scored by a setting chosen without it.

Scores reuse the data sets' own scorers, imported by path from ../shared/tools: `crda.crda` (CRBD: three rows
around the centre, σ = 0.1, best of ±3 shifts) and `crdld.truth` (CRDLD: the true centre row in the lower 60 %).
A CRDLD photo is a hit, as in `crdld.py`, when the detected row nearest the true centre row is within 2° and within
a tenth of the row spacing; "own-row hit" asks the same of `det.center` (the row the robot would follow).
The confidence rule: of the photos whose confidence is ≥ 0.5, the share that are own-row hits.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from agritwin.perception.confidence import FEATURE_NAMES, confidence_features, fit_for_precision, fit_logistic  # noqa: E402
from agritwin.perception.rows import RowParams, detect_rows  # noqa: E402

CRBD_ROWS = 3
CONFIDENT = 0.5
CONFIDENT_PRECISION = 0.95
CRDLD_MAX_ANGLE_DEG = 2.0
CRDLD_MAX_OFFSET_FRAC = 0.1
CONDITION_GOOD_FRAC = 0.8
START_FRAC = 0.9  # the diagnostic truth's start height (--truth start0.9)


def datasets_root() -> Path:
    return Path(os.environ.get("AGRITWIN_DATASETS", REPO.parent / "shared" / "datasets"))


def _tool(root: Path, name: str):
    """A scorer from ../shared/tools (next to the data sets), imported by path."""
    path = root.parent / "tools" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"shared_tools_{name}", path)
    if spec is None or not path.is_file():
        raise SystemExit(f"nav_cv: no scorer at {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@dataclass
class Photo:
    name: str
    dataset: str  # "crbd" or "crdld"
    rgb: np.ndarray
    truth: object  # CRBD: the .crp array; CRDLD: crdld.truth's (points, a, b, spacing)
    group: int  # CRDLD condition (photo // 10); −1 for CRBD


def _read_rgb(path: Path) -> np.ndarray:
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise SystemExit(f"nav_cv: cannot read {path}")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def load_photos(root: Path, truth_kind: str = "scorer") -> list[Photo]:
    """truth_kind "scorer": crdld.truth as the shared scorer traces it (the official figures); "start0.9": the
    label's centre run picked at 90 % of the height (a diagnostic: the scorer starts at the lowest labelled row,
    which is sometimes a neighbour row's; docs/navigation.md)."""
    crdld_tool = _tool(root, "crdld")
    photos = []
    crbd = root / "crbd-train"
    for line in (crbd / "split.txt").read_text().splitlines():
        if not line.strip():
            continue
        name = line.split()[0]
        gt = np.loadtxt(crbd / "gt" / (Path(name).stem + ".crp"), ndmin=2)
        photos.append(Photo(name, "crbd", _read_rgb(crbd / "images" / name), gt, -1))
    crdld = root / "crdld-shared"
    for i in sorted(int(f.stem) for f in (crdld / "label").glob("*.jpg")):
        label = cv2.imread(str(crdld / "label" / f"{i}.jpg"), cv2.IMREAD_GRAYSCALE)
        gt = crdld_tool.truth(label)
        if gt is not None and truth_kind == "start0.9":
            cut = label.copy()
            cut[int(START_FRAC * label.shape[0]) + 1:] = 0
            gt = crdld_tool.truth(cut)
        if gt is None:
            continue  # the scorer skips photos whose label it cannot trace
        photos.append(Photo(str(i), "crdld", _read_rgb(crdld / "image" / f"{i}.jpg"), gt, i // 10))
    return photos


def _crdld_hit(row, gt) -> bool:
    pts, ga, _, spacing = gt
    y = pts[:, 0].astype(float)
    xd = np.asarray(row.x_at(y), float)
    da, _ = np.polyfit(y, xd, 1)
    ang = abs(np.degrees(np.arctan(da) - np.arctan(ga)))
    return bool(ang <= CRDLD_MAX_ANGLE_DEG and float(np.mean(np.abs(xd - pts[:, 1]))) <= CRDLD_MAX_OFFSET_FRAC * spacing)


def score_photo(photo: Photo, det, crda_fn) -> dict:
    """{'score': CRDA or scorer hit (0/1), 'own': own-row hit (CRDLD) / CRDA ≥ 0.5 (CRBD), 'conf', features}."""
    if photo.dataset == "crbd":
        cols = det.columns_around_center(np.arange(det.height_px), count=CRBD_ROWS)
        s = float(crda_fn(cols, photo.truth, width=det.width_px, height=det.height_px))
        own = s >= CONFIDENT
    else:
        pts = photo.truth[0]
        rows = list(det.rows)
        s, own = 0.0, False
        if rows:
            best = min(rows, key=lambda r: float(np.mean(np.abs(np.asarray(r.x_at(pts[:, 0].astype(float)))
                                                                 - pts[:, 1]))))
            s = float(_crdld_hit(best, photo.truth))
            own = _crdld_hit(det.center, photo.truth)
    return {"score": s, "own": bool(own), "conf": float(det.confidence), "features": confidence_features(det)}


def candidates() -> dict[str, RowParams]:
    """The settings the cross-validation chooses among (each run once on every photo)."""
    base = RowParams()
    out = {"grid": replace(base, method="grid"), "paper": replace(base, method="paper")}
    pen = replace(base.pencil, index="nexg", threshold="otsu")
    variants = {
        "pencil-nexg": pen,
        "pencil-exg": replace(pen, index="exg"),
        "pencil-exgr": replace(pen, index="exgr"),
        "pencil-nexg-norefine": replace(pen, refine_rounds=0),
        "pencil-nexg-bend": replace(pen, shared_bend=True),
        "pencil-nexg-band0.2": replace(pen, band_frac=0.2),
        "pencil-nexg-band0.4": replace(pen, band_frac=0.4),
        "pencil-exg-band0.2": replace(pen, index="exg", band_frac=0.2),
        "pencil-exg-own0": replace(pen, index="exg", band_frac=0.2, own_degree=0),
        "pencil-exg-own2": replace(pen, index="exg", band_frac=0.2, own_degree=2),
        "pencil-exg-own1-w0.5": replace(pen, index="exg", band_frac=0.2, own_prior_weight=0.5),
        "pencil-exg-own1-w0.02": replace(pen, index="exg", band_frac=0.2, own_prior_weight=0.02),
        "pencil-nexg-own1": replace(pen, band_frac=0.2),
        "pencil-exg-conv1.1": replace(pen, index="exg", band_frac=0.2, converge_max=1.1),
        "pencil-exg-conv1.1-fit0.7": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, fit_region_frac=0.7),
        "pencil-nexg-conv1.1": replace(pen, band_frac=0.2, converge_max=1.1),
        "pencil-exg-ownreg0.6": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_region_frac=0.6),
        "pencil-exg-ownreg0.45": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_region_frac=0.45),
        "pencil-exg-depth0": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_region_frac=1.0,
                                     own_depth_power=0.0),
        "pencil-exg-fit0.95": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_region_frac=1.0,
                                      fit_region_frac=1.0),
        "pencil-exg-depth1": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_depth_power=1.0),
        "pencil-exg-depth2": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_depth_power=2.0),
        "pencil-exg-depth3": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_depth_power=3.0),
        "pencil-exg-depth2-lat1": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_depth_power=2.0,
                                          lattice_depth_power=1.0),
        "pencil-exg-depth2-lat2": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_depth_power=2.0,
                                          lattice_depth_power=2.0),
        "pencil-exg-depth3-lat1": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_depth_power=3.0,
                                          lattice_depth_power=1.0),
        "pencil-exg-depth4-lat1": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_depth_power=4.0,
                                          lattice_depth_power=1.0),
        "pencil-exg-depth3-lat2": replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_depth_power=3.0,
                                          lattice_depth_power=2.0),
        "pencil-nexg-depth2-lat1": replace(pen, band_frac=0.2, converge_max=1.1, own_depth_power=2.0,
                                           lattice_depth_power=1.0),
        "pencil-exg-fit0.6": replace(pen, index="exg", band_frac=0.2, fit_region_frac=0.6),
        "pencil-exg-region0.5": replace(pen, index="exg", band_frac=0.2, region_frac=0.5),
        "pencil-exg-region0.85": replace(pen, index="exg", band_frac=0.2, region_frac=0.85),
        "pencil-exg-w96": replace(pen, index="exg", band_frac=0.2, work_width_px=96),
        "pencil-exg-w160": replace(pen, index="exg", band_frac=0.2, work_width_px=160),
        "pencil-exg-band0.15": replace(pen, index="exg", band_frac=0.15),
    }
    # Round 2 (i14b): variations around the folds' choice (pencil-exg-depth3-lat1).
    chosen = variants["pencil-exg-depth3-lat1"]
    variants.update({
        "f-own2": replace(chosen, own_degree=2),
        "f-ownreg0.7": replace(chosen, own_region_frac=0.7),
        "f-w160": replace(chosen, work_width_px=160),
        "f-band0.15": replace(chosen, band_frac=0.15),
        "f-pw0.3": replace(chosen, own_prior_weight=0.3),
        "f-pw0.03": replace(chosen, own_prior_weight=0.03),
        "f-pw0.01": replace(chosen, own_prior_weight=0.01),
        "f-pw0": replace(chosen, own_prior_weight=0.0),
        "f-region0.85": replace(chosen, region_frac=0.85),
        "f-cov0.4": replace(chosen, min_coverage_frac=0.4),
        "f-slant0.5": replace(chosen, slant_penalty=0.5),
        "f-slant1": replace(chosen, slant_penalty=1.0),
        "f-slant2": replace(chosen, slant_penalty=2.0),
        "f-slant4": replace(chosen, slant_penalty=4.0),
        "f-slant1.5": replace(chosen, slant_penalty=1.5),
        "f-slant1-pw0.03": replace(chosen, slant_penalty=1.0, own_prior_weight=0.03),
        "f-slant1.5-pw0.03": replace(chosen, slant_penalty=1.5, own_prior_weight=0.03),
        "f-slant1-pw0.03-conv1.3": replace(chosen, slant_penalty=1.0, own_prior_weight=0.03, converge_max=1.3),
        "f-slant1-pw0.03-lat2": replace(chosen, slant_penalty=1.0, own_prior_weight=0.03, lattice_depth_power=2.0),
        "f-slant1-pw0.03-nexg": replace(chosen, slant_penalty=1.0, own_prior_weight=0.03, index="nexg"),
    })
    # Round 3 (i14c): the spacing floor, the search's extent and grids, and the own rows' robust weights (Tukey's
    # biweight in the band) around round 2's choice (f-slant1-pw0.03 = FIELD_PARAMS before this round).
    r2 = variants["f-slant1-pw0.03"]
    variants.update({
        "r3-smin0.12": replace(r2, spacing_min_frac=0.12),
        "r3-smin0.16": replace(r2, spacing_min_frac=0.16),
        "r3-smin0.2": replace(r2, spacing_min_frac=0.2),
        "r3-ownreg0.7": replace(r2, own_region_frac=0.7),
        "r3-w160": replace(r2, work_width_px=160),
        "r3-w96": replace(r2, work_width_px=96),
        "r3-cov0.15": replace(r2, min_coverage_frac=0.15),
        "r3-region0.6": replace(r2, region_frac=0.6),
        "r3-grid13x17": replace(r2, n_converge=13, n_slant=17),
        "r3-tk": replace(r2, own_tukey=True),
        "r3-tk-b0.25": replace(r2, own_tukey=True, band_frac=0.25),
        "r3-tk-b0.3": replace(r2, own_tukey=True, band_frac=0.3),
        "r3-tk-b0.35": replace(r2, own_tukey=True, band_frac=0.35),
        "r3-tk-b0.4": replace(r2, own_tukey=True, band_frac=0.4),
        "r3-b0.3": replace(r2, band_frac=0.3),
        "r3-tk-ob0.3": replace(r2, own_tukey=True, own_band_frac=0.3),
        "r3-tk-ob0.4": replace(r2, own_tukey=True, own_band_frac=0.4),
        "r3-tk-ob0.5": replace(r2, own_tukey=True, own_band_frac=0.5),
        "r3-tk-r6": replace(r2, own_tukey=True, refine_rounds=6),
        "r3-tk-b0.3-d2": replace(r2, own_tukey=True, band_frac=0.3, own_depth_power=2.0),
        "r3-tk-b0.3-d4": replace(r2, own_tukey=True, band_frac=0.3, own_depth_power=4.0),
        "r3-tk-b0.3-pw0.1": replace(r2, own_tukey=True, band_frac=0.3, own_prior_weight=0.1),
        "r3-tk-b0.3-s1.5": replace(r2, own_tukey=True, band_frac=0.3, slant_penalty=1.5),
        # The frame shrunk by a box blur and bilinear sampling (faster than OpenCV's area average).
        "r3-bl": replace(r2, shrink="box_linear"),
        "r3-tk-b0.3-bl": replace(r2, own_tukey=True, band_frac=0.3, shrink="box_linear"),
        "r3-tk-b0.35-bl": replace(r2, own_tukey=True, band_frac=0.35, shrink="box_linear"),
    })
    for name, pp in variants.items():
        out[name] = replace(base, method="pencil", pencil=pp)
    # Round 4 (i14e): the detection most of its re-detections agree with (row_fallback.consensus), on r3-tk-b0.3.
    field3 = out["r3-tk-b0.3"]
    for name, names in (("r4-cons-idx", ("nexg", "exgr")), ("r4-cons-4", ("exgr", "band0.15", "nexg", "paper")),
                        ("r4-cons-6", ("exgr", "band0.15", "nexg", "paper", "slant0", "region0.5")),
                        ("r4-cons-3", ("exgr", "band0.15", "nexg"))):
        out[name] = replace(field3, consensus=names)
    # Curved rows (CRBD): a bend shared by the lattice, quadratic own rows pulled to their lattice line.
    pen3 = field3.pencil
    for name, pp in (("r4-bend", replace(pen3, shared_bend=True)),
                     ("r4-d2-pw0.3", replace(pen3, own_degree=2, own_prior_weight=0.3)),
                     ("r4-d2-pw1", replace(pen3, own_degree=2, own_prior_weight=1.0)),
                     ("r4-d2-pw3", replace(pen3, own_degree=2, own_prior_weight=3.0)),
                     ("r4-d2-pw10", replace(pen3, own_degree=2, own_prior_weight=10.0)),
                     ("r4-curved0.01", replace(pen3, bend_min_frac=0.01)),
                     ("r4-curved0.02", replace(pen3, bend_min_frac=0.02)),
                     ("r4-curved0.04", replace(pen3, bend_min_frac=0.04)),
                     ("r4-curved0.06", replace(pen3, bend_min_frac=0.06)),
                     ("r4-curved0.08", replace(pen3, bend_min_frac=0.08)),
                     ("r4-curved0.1", replace(pen3, bend_min_frac=0.1)),
                     ("r4-curved0.2", replace(pen3, bend_min_frac=0.2)),
                     ("r4-curved0.35", replace(pen3, bend_min_frac=0.35)),
                     ("r4-bend-d2-pw0.3", replace(pen3, shared_bend=True, own_degree=2, own_prior_weight=0.3))):
        out[name] = replace(field3, pencil=pp)
    # Round 5 (i14f): the search's fine steps, the vanishing-point margin and the convergence range around
    # r4-curved0.06 (FIELD_PARAMS' pencil).
    pen4 = out["r4-curved0.06"].pencil
    for name, pp in (("r5-fine4", replace(pen4, fine_steps=4)), ("r5-vp0.85", replace(pen4, max_vp_frac=0.85)),
                     ("r5-conv1.0", replace(pen4, converge_max=1.0))):
        out[name] = replace(out["r4-curved0.06"], pencil=pp)
    out["grid-norepair"] = replace(base, grid=replace(base.grid, profile_below_contrast=-1.0))
    field_pencil = replace(pen, index="exg", band_frac=0.2, converge_max=1.1, own_depth_power=2.0,
                           lattice_depth_power=1.0)
    for margin in (-0.2, -0.1, 0.0, 0.1):
        out[f"auto{margin:+.1f}"] = replace(base, method="auto", auto_margin=margin, pencil=field_pencil)
    out["auto-0.1-norepair"] = replace(out["auto-0.1"], grid=out["grid-norepair"].grid)
    return out


def run_candidates(photos: list[Photo], names: list[str], crda_fn) -> dict[str, list[dict]]:
    cands = candidates()
    results = {}
    for name in names:
        if name not in cands:
            raise SystemExit(f"nav_cv: no candidate {name!r} (have: {', '.join(cands)})")
        results[name] = [score_photo(ph, detect_rows(ph.rgb, cands[name]), crda_fn) for ph in photos]
    return results


def folds(n: int, *, k: int, seed: int) -> np.ndarray:
    """Fold index of each of n photos: a seeded permutation dealt round-robin."""
    out = np.empty(n, np.int64)
    out[np.random.default_rng(seed).permutation(n)] = np.arange(n) % k
    return out


def objective(res: list[dict], photos: list[Photo], idx: np.ndarray) -> float:
    crbd = [res[i]["score"] for i in idx if photos[i].dataset == "crbd"]
    crdld = [res[i]["score"] for i in idx if photos[i].dataset == "crdld"]
    return float(np.mean(crbd) if crbd else 0.0) + float(np.mean(crdld) if crdld else 0.0)


def summary(rows: list[tuple[Photo, dict, float]]) -> dict[str, float]:
    """Figures over (photo, result, calibrated confidence) triples."""
    crbd = [r["score"] for p, r, _ in rows if p.dataset == "crbd"]
    dl = [(p, r, c) for p, r, c in rows if p.dataset == "crdld"]
    by_cond: dict[int, list[float]] = {}
    for p, r, _ in dl:
        by_cond.setdefault(p.group, []).append(r["score"])
    confident = [r["own"] for _, r, c in dl if c >= CONFIDENT]
    confident_raw = [r["own"] for _, r, _ in dl if r["conf"] >= CONFIDENT]
    return {
        "crbd_crda": float(np.mean(crbd)) if crbd else float("nan"),
        "crdld_hit": float(np.mean([r["score"] for _, r, _ in dl])) if dl else float("nan"),
        "crdld_own_hit": float(np.mean([r["own"] for _, r, _ in dl])) if dl else float("nan"),
        "crdld_conditions": float(np.mean([np.mean(v) >= CONDITION_GOOD_FRAC for v in by_cond.values()]))
        if by_cond else float("nan"),
        "conf_rule": float(np.mean(confident)) if confident else float("nan"),
        "conf_share": len(confident) / max(1, len(dl)),
        "conf_rule_raw": float(np.mean(confident_raw)) if confident_raw else float("nan"),
        "conf_share_raw": len(confident_raw) / max(1, len(dl)),
    }


def cross_validate(photos: list[Photo], results: dict[str, list[dict]], *, k: int, seed: int,
                   confidence_fit: str = "probability"):
    """Held-out rows (photo, result of the fold's chosen setting, fold-calibrated confidence) and per-fold picks."""
    fold = folds(len(photos), k=k, seed=seed)
    held, picks = [], []
    for f in range(k):
        train, test = np.nonzero(fold != f)[0], np.nonzero(fold == f)[0]
        name = max(results, key=lambda n: objective(results[n], photos, train))
        res = results[name]
        # The confidence is calibrated on the training fold's CRDLD photos (the robot's kind of camera).
        cal = [i for i in train if photos[i].dataset == "crdld"]
        feats = np.array([res[i]["features"] for i in cal])
        labels = np.array([res[i]["own"] for i in cal], float)
        weights = (fit_logistic(feats, labels) if confidence_fit == "probability"
                   else fit_for_precision(feats, labels, precision=CONFIDENT_PRECISION))
        for i in test:
            z = float(weights[0] + np.dot(weights[1:], res[i]["features"]))
            held.append((photos[i], res[i], 1.0 / (1.0 + np.exp(-z))))
        picks.append((name, weights))
    return held, picks


def _fmt(s: dict[str, float]) -> str:
    return (f"CRBD CRDA {s['crbd_crda']:.3f} | CRDLD hit {s['crdld_hit']:.3f} (own row {s['crdld_own_hit']:.3f}), "
            f"conditions ≥4/5 {s['crdld_conditions']:.2f} | conf≥0.5: detector {s['conf_rule_raw']:.3f} of "
            f"{s['conf_share_raw']:.2f}, calibrated {s['conf_rule']:.3f} of {s['conf_share']:.2f}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--datasets", type=Path, default=None, help="data sets root (default: AGRITWIN_DATASETS)")
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument("--fold-seed", type=int, default=14)
    parser.add_argument("--candidates", default=None, help="comma-separated candidate names (default: all)")
    parser.add_argument("--per-fold", action="store_true", help="print each fold's choice and weights")
    parser.add_argument("--confidence-fit", choices=("probability", "precision"), default="probability",
                        help="the fold's confidence: a logistic probability of an own-row hit, or its bias lowered "
                             "until 95 %% of the training detections at ≥ 0.5 are hits")
    parser.add_argument("--fit-confidence", action="store_true",
                        help="also fit the confidence weights of each candidate on all CRDLD photos (the constants "
                             "stored with FIELD_PARAMS come from this)")
    parser.add_argument("--truth", choices=("scorer", "start0.9"), default="scorer",
                        help="CRDLD truth: the shared scorer's (official) or the diagnostic centre run at 90 %% height")
    args = parser.parse_args()
    root = args.datasets or datasets_root()
    if not (root / "crbd-train" / "split.txt").is_file() or not (root / "crdld-shared" / "label").is_dir():
        print(f"nav_cv: no crbd-train / crdld-shared under {root}", file=sys.stderr)
        return 2
    cv2.setNumThreads(1)
    crda_fn = _tool(root, "crda").crda
    photos = load_photos(root, args.truth)
    names = args.candidates.split(",") if args.candidates else list(candidates())
    results = run_candidates(photos, names, crda_fn)
    print(f"CRDLD truth: {args.truth}" + (" (diagnostic, not the scorer's)" if args.truth != "scorer" else ""))
    print(f"{len(photos)} photos ({sum(p.dataset == 'crbd' for p in photos)} CRBD, "
          f"{sum(p.dataset == 'crdld' for p in photos)} CRDLD); {args.folds} folds by photo, seed {args.fold_seed}")
    print("each candidate on all photos (not held out; the detector's own confidence):")
    for name, res in results.items():
        print(f"  {name:22s} {_fmt(summary([(p, r, r['conf']) for p, r in zip(photos, res)]))}")
    held, picks = cross_validate(photos, results, k=args.folds, seed=args.fold_seed,
                                 confidence_fit=args.confidence_fit)
    if args.per_fold:
        for f, (name, w) in enumerate(picks):
            print(f"  fold {f}: {name}; logistic weights (bias, {', '.join(FEATURE_NAMES)}) "
                  f"{np.array2string(w, precision=3)}")
    print(f"held-out ({args.folds} folds): chosen {', '.join(n for n, _ in picks)}")
    print(f"  {_fmt(summary(held))}")
    if args.fit_confidence:
        cal = [i for i, p in enumerate(photos) if p.dataset == "crdld"]
        for name, res in results.items():
            feats = np.array([res[i]["features"] for i in cal])
            labels = np.array([res[i]["own"] for i in cal], float)
            for kind, w in (("probability", fit_logistic(feats, labels)),
                            (f"{CONFIDENT_PRECISION:.0%} precision at 0.5",
                             fit_for_precision(feats, labels, precision=CONFIDENT_PRECISION))):
                print(f"  {name} ({kind}): ConfidenceParams(bias={w[0]:.4f}, "
                      f"weights=({', '.join(f'{v:.4f}' for v in w[1:])}))")
    return 0


if __name__ == "__main__":
    sys.exit(main())
