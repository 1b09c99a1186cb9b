"""Training the patch model on real photos, rendered weeds or both, with settings chosen by nested cross-validation.

Real photos: the seedlings data set (one plant per photo, the folder is the species). Every species gets the same
total weight in the fit, and each class half of it, so the hard, rare-looking species (maize among the grasses,
sugar beet's narrow seed leaves among the rosettes) are not outvoted by easy ones. The L2 penalty is chosen inside
each outer training fold by an inner stratified CV; the outer folds' predictions are the held-out figures.
Rendered weeds are the procedural seedlings of `agritwin.sim.weed_models` (species-like shapes on soil, numpy and
OpenCV only), PATCHES_PER_SEED per seed, half of each class, grouped by seed; with `both` they always stay on the
training side, so held-out figures on photos are photos the model never saw.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from agritwin.perception.weeds.classifier import (LinearClassifier, LogisticParams, balanced_accuracy,
                                                  fit_logistic, stratified_folds)
from agritwin.perception.weeds.features import feature_names, region_features
from agritwin.perception.weeds.regions import vegetation_mask

NARROW_SPECIES = ("Black-grass", "Loose_Silky-bent", "Common_wheat", "Maize")
BROAD_SPECIES = ("Charlock", "Cleavers", "Common_Chickweed", "Fat_Hen", "Scentless_Mayweed", "Shepherds_Purse",
                 "Small-flowered_Cranesbill", "Sugar_beet")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
SOURCES = ("rendered", "real", "both")
# The group name rendered weeds of each class get in the species weighting.
RENDERED_GROUPS = ("rendered_broad", "rendered_narrow")
PATCHES_PER_SEED = 10


@dataclass(frozen=True)
class PhotoTrainParams:
    """folds / inner_folds: outer (held-out) and inner (settings) CV; l2_grid: the penalties the inner CV picks
    from; rendered_share: the total weight of the rendered weeds relative to one real species' (with `both`);
    train_seeds / test_seeds: rendered field seeds for training and for the rendered held-out test."""

    folds: int = 5
    inner_folds: int = 4
    seed: int = 0
    l2_grid: tuple[float, ...] = (0.3, 1.0, 3.0, 10.0)
    rendered_share: float = 1.0
    train_seeds: tuple[int, ...] = tuple(range(0, 40))
    test_seeds: tuple[int, ...] = tuple(range(1000, 1020))
    logistic: LogisticParams = field(default_factory=LogisticParams)


@dataclass(frozen=True)
class LabelledSet:
    x: np.ndarray  # N×F features
    y: np.ndarray  # 0 broad, 1 narrow
    group: np.ndarray  # species (photos) or rendered_broad / rendered_narrow


def datasets_dir() -> Path:
    """AGRITWIN_DATASETS, or ../shared/datasets beside the project."""
    default = Path(__file__).resolve().parents[3].parent / "shared" / "datasets"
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


def patch_matrix(images, *, params) -> np.ndarray:
    """Features (N×F) of plant patches, each masked as classify_patch masks it (params: WeedParams)."""
    names = feature_names(params.features)
    rows = [region_features(im, vegetation_mask(im, params=params.regions), params=params.features) for im in images]
    return np.array(rows, dtype=float).reshape(len(rows), len(names))


def photo_set(root: Path, *, params, per_species: int | None = None) -> LabelledSet:
    images, y, species = load_seedlings(root, per_species=per_species)
    if not images:
        raise FileNotFoundError(f"{root}: no seedling photos")
    return LabelledSet(patch_matrix(images, params=params), y, np.array(species))


def rendered_patches(seeds, *, generator=None) -> tuple[list[np.ndarray], np.ndarray]:
    """Procedural weed patches (agritwin.sim.weed_models), PATCHES_PER_SEED per seed, classes alternating;
    deterministic in the seeds. generator: WeedModelParams (None: the generator's defaults)."""
    from agritwin.sim.weed_models import WeedModelParams, weed_patch

    gen = WeedModelParams() if generator is None else generator
    patches, labels = [], []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        for i in range(PATCHES_PER_SEED):
            label = i % 2
            patches.append(weed_patch("narrow" if label else "broad", rng=rng, params=gen))
            labels.append(label)
    return patches, np.array(labels, dtype=int)


def rendered_set(seeds, *, params, generator=None) -> LabelledSet:
    """Features of the procedural weed patches of the given seeds (params: WeedParams; generator:
    WeedModelParams or None)."""
    patches, y = rendered_patches(seeds, generator=generator)
    return LabelledSet(patch_matrix(patches, params=params), y, np.array(RENDERED_GROUPS)[y])


def group_weights(y: np.ndarray, group: np.ndarray, *, rendered_share: float) -> np.ndarray:
    """Weights: every group the same total (rendered groups rendered_share of it), then each class half of all."""
    names, inv, counts = np.unique(group, return_inverse=True, return_counts=True)
    share = np.array([rendered_share if n in RENDERED_GROUPS else 1.0 for n in names])
    w = (share / counts)[inv]
    for c in (0, 1):
        sel = y == c
        w[sel] *= 0.5 * len(y) / w[sel].sum()
    return w


def fit(data: LabelledSet, *, l2: float, names: tuple[str, ...], params: PhotoTrainParams) -> LinearClassifier:
    lp = LogisticParams(l2_penalty=l2, max_iterations=params.logistic.max_iterations,
                        tolerance=params.logistic.tolerance)
    w = group_weights(data.y, data.group, rendered_share=params.rendered_share)
    return fit_logistic(data.x, data.y, feature_names=names, params=lp, sample_weight=w)


def _subset(data: LabelledSet, idx: np.ndarray) -> LabelledSet:
    return LabelledSet(data.x[idx], data.y[idx], data.group[idx])


def _join(a: LabelledSet | None, b: LabelledSet) -> LabelledSet:
    if a is None:
        return b
    return LabelledSet(np.concatenate([a.x, b.x]), np.concatenate([a.y, b.y]), np.concatenate([a.group, b.group]))


def _strata(data: LabelledSet) -> np.ndarray:
    """Folds stratified by group (species), so each fold holds every species."""
    return np.unique(data.group, return_inverse=True)[1]


def choose_l2(data: LabelledSet, *, names, params: PhotoTrainParams, rng: np.random.Generator,
              always: LabelledSet | None = None) -> float:
    """The penalty of l2_grid with the best inner-CV balanced accuracy on `data` (`always` joins every inner
    training side and is never tested on)."""
    folds = stratified_folds(_strata(data), k=params.inner_folds, rng=rng)
    best, best_score = params.l2_grid[0], -1.0
    for l2 in params.l2_grid:
        pred = np.empty(len(data.y), dtype=int)
        for test in folds:
            train = np.setdiff1d(np.arange(len(data.y)), test)
            clf = fit(_join(always, _subset(data, train)), l2=l2, names=names, params=params)
            pred[test] = clf.predict(data.x[test])
        score = balanced_accuracy(data.y, pred)
        if score > best_score + 1e-12:
            best, best_score = l2, score
    return best


def nested_cv(photos: LabelledSet, *, names, params: PhotoTrainParams,
              always: LabelledSet | None = None) -> dict:
    """Held-out predictions on the photos by outer stratified k-fold, the penalty chosen inside each training fold;
    `always` (rendered weeds, for `both`) joins every training side."""
    rng = np.random.default_rng(params.seed)
    outer_rng, inner_rng = rng.spawn(2)
    pred = np.empty(len(photos.y), dtype=int)
    chosen = []
    for test in stratified_folds(_strata(photos), k=params.folds, rng=outer_rng):
        train = _subset(photos, np.setdiff1d(np.arange(len(photos.y)), test))
        l2 = choose_l2(train, names=names, params=params, rng=inner_rng, always=always)
        chosen.append(l2)
        pred[test] = fit(_join(always, train), l2=l2, names=names, params=params).predict(photos.x[test])
    return {"balanced_accuracy": balanced_accuracy(photos.y, pred), "per_species": per_species(photos, pred),
            "l2_per_fold": chosen, "folds": params.folds, "inner_folds": params.inner_folds, "seed": params.seed,
            "predictions": pred}


def per_species(data: LabelledSet, pred: np.ndarray) -> dict:
    return {str(s): float(np.mean(pred[data.group == s] == data.y[data.group == s]))
            for s in dict.fromkeys(data.group.tolist())}


def _seed_groups(seeds) -> list[tuple[int, ...]]:
    seeds = tuple(seeds)
    k = min(4, len(seeds))
    return [seeds[i::k] for i in range(k)]


def choose_l2_rendered(seeds, *, params: PhotoTrainParams, weed_params, names,
                       generator=None) -> tuple[float, LabelledSet]:
    """The penalty for a rendered-only model by CV with folds by field seed; and all the seeds' data."""
    parts = [rendered_set(g, params=weed_params, generator=generator) for g in _seed_groups(seeds)]
    best, best_score = params.l2_grid[0], -1.0
    for l2 in params.l2_grid:
        ys, ps = [], []
        for i, test in enumerate(parts):
            train = None
            for j, p in enumerate(parts):
                if j != i:
                    train = _join(train, p)
            ys.append(test.y)
            ps.append(fit(train, l2=l2, names=names, params=params).predict(test.x))
        score = balanced_accuracy(np.concatenate(ys), np.concatenate(ps))
        if score > best_score + 1e-12:
            best, best_score = l2, score
    everything = None
    for p in parts:
        everything = _join(everything, p)
    return best, everything


def _settings(params: PhotoTrainParams, l2: float) -> dict:
    return {"classifier": "logistic regression, species-balanced weights", "l2_penalty": l2,
            "l2_grid": list(params.l2_grid), "folds": params.folds, "inner_folds": params.inner_folds,
            "cv_seed": params.seed, "rendered_share": params.rendered_share}


def train_model(source: str, *, weed_params, params: PhotoTrainParams, photos_root: Path | None):
    """A patch WeedModel trained on `source` ("rendered", "real" or "both"), its meta holding the data, the
    settings and the held-out scores (photos: nested CV for real/both, every photo for rendered; rendered: the
    test seeds)."""
    from agritwin.perception.weeds.model import WeedModel

    if source not in SOURCES:
        raise ValueError(f"source must be one of {', '.join(SOURCES)}, got {source!r}")
    names = feature_names(weed_params.features)
    have_photos = photos_root is not None and photos_root.is_dir()
    if source in ("real", "both") and not have_photos:
        raise FileNotFoundError(f"{photos_root}: no seedlings photos (set AGRITWIN_DATASETS)")
    photos = photo_set(photos_root, params=weed_params) if have_photos else None
    data: dict = {}
    held: dict = {}
    rendered = None
    if source in ("rendered", "both"):
        data["rendered_train_seeds"] = [min(params.train_seeds), max(params.train_seeds)]
        data["rendered_test_seeds"] = [min(params.test_seeds), max(params.test_seeds)]
    if source == "rendered":
        l2, rendered = choose_l2_rendered(params.train_seeds, params=params, weed_params=weed_params, names=names)
        train = rendered
    else:
        if source == "both":
            rendered = rendered_set(params.train_seeds, params=weed_params)
        cv = nested_cv(photos, names=names, params=params, always=rendered)
        held["photos_nested_cv"] = {k: v for k, v in cv.items() if k != "predictions"}
        l2 = choose_l2(photos, names=names, params=params, rng=np.random.default_rng(params.seed), always=rendered)
        train = _join(rendered, photos)
    clf = fit(train, l2=l2, names=names, params=params)
    if rendered is not None:
        data["rendered_train_patches"] = int(len(rendered.y))
        data["rendered_train_narrow"] = int(rendered.y.sum())
        test = rendered_set(params.test_seeds, params=weed_params)
        held["rendered_test_seeds"] = {"patches": int(len(test.y)), "narrow": int(test.y.sum()),
                                       "balanced_accuracy": balanced_accuracy(test.y, clf.predict(test.x))}
    if photos is not None:
        data["photos"] = {"folder": photos_root.name, "count": int(len(photos.y)), "narrow": int(photos.y.sum()),
                          "species": sorted(set(photos.group.tolist()))}
        if source == "rendered":
            pred = clf.predict(photos.x)
            held["photos_all_unseen"] = {"balanced_accuracy": balanced_accuracy(photos.y, pred),
                                         "per_species": per_species(photos, pred)}
    meta = {"source": source, "data": data, "settings": _settings(params, l2), "held_out": held}
    return WeedModel("patch", clf, meta)
