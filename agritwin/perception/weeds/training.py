"""The paper's experiment on rendered (PyBullet) weeds: the single-feature classification rates per filter scale ×
line angle (the paper's Tables 1–2). The shipped patch model is trained by photo_training.py."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from agritwin.perception.weeds.classifier import LdaParams, balanced_accuracy, fit_lda
from agritwin.perception.weeds.continuity import ANGLES_DEG
from agritwin.perception.weeds.dataset import DatasetParams, render_patches
from agritwin.perception.weeds.features import feature_names, region_features
from agritwin.perception.weeds.filters import SCALES
from agritwin.perception.weeds.regions import vegetation_mask
from agritwin.perception.weeds.unit import WeedParams


@dataclass(frozen=True)
class TrainParams:
    """Field seeds for training and for the held-out test (disjoint ranges)."""

    train_seeds: tuple[int, ...] = tuple(range(0, 40))
    test_seeds: tuple[int, ...] = tuple(range(1000, 1020))
    dataset: DatasetParams = field(default_factory=DatasetParams)
    lda: LdaParams = field(default_factory=LdaParams)


def patch_features(patches, *, params: WeedParams) -> np.ndarray:
    """Feature matrix (N×F) of labelled patches, each masked as classify_patch masks it."""
    names = feature_names(params.features)
    rows = [region_features(p, vegetation_mask(p, params=params.regions), params=params.features) for p in patches]
    return np.array(rows).reshape(len(rows), len(names))


def rendered_features(seeds, *, params: WeedParams, dataset: DatasetParams) -> tuple[np.ndarray, np.ndarray]:
    data = render_patches(seeds, params=dataset)
    return patch_features(data.patches, params=params), data.labels


def scale_angle_table(params: WeedParams, train: TrainParams) -> tuple[np.ndarray, dict]:
    """Held-out classification rate (balanced accuracy) of one CE feature at a time, scale × angle (5×4), each a
    1-D linear classifier y = m·x + c fitted on the training seeds; and the counts."""
    names = feature_names(params.features)
    x_tr, y_tr = rendered_features(train.train_seeds, params=params, dataset=train.dataset)
    x_te, y_te = rendered_features(train.test_seeds, params=params, dataset=train.dataset)
    table = np.full((len(SCALES), len(ANGLES_DEG)), np.nan)
    for i, s in enumerate(SCALES):
        for j, a in enumerate(ANGLES_DEG):
            name = f"ce_{s}_{a}"
            if name not in names:
                continue
            k = names.index(name)
            clf = fit_lda(x_tr[:, k:k + 1], y_tr, feature_names=(name,), params=train.lda)
            table[i, j] = balanced_accuracy(y_te, clf.predict(x_te[:, k:k + 1]))
    best = fit_lda(x_tr, y_tr, feature_names=names, params=train.lda)
    info = {"train_patches": int(len(y_tr)), "test_patches": int(len(y_te)), "test_narrow": int(y_te.sum()),
            "all_features": balanced_accuracy(y_te, best.predict(x_te))}
    return table, info


def table_markdown(table: np.ndarray, info: dict) -> str:
    head = "| scale | " + " | ".join(f"{a}°" for a in ANGLES_DEG) + " |"
    lines = [head, "|---|" + "---|" * len(ANGLES_DEG)]
    for i, s in enumerate(SCALES):
        cells = " | ".join("—" if np.isnan(v) else f"{100 * v:.1f} %" for v in table[i])
        lines.append(f"| {s} ({i + 2}) | {cells} |")
    lines.append("")
    lines.append(f"Rendered weeds: {info['train_patches']} training patches, {info['test_patches']} held-out test "
                 f"patches ({info['test_narrow']} narrow). Each cell: balanced accuracy on the test patches of one "
                 f"CE feature with a fitted y = m·x + c. All features together (CE of every scale and angle + "
                 f"blob shape): {100 * info['all_features']:.1f} %.")
    return "\n".join(lines) + "\n"
