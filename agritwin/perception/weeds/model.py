"""Weed model files: a linear classifier plus what it reads (its kind and feature names) and where it came from.

Two kinds: "patch" (classify_patch: one plant photo, per-patch features) and "frame" (detect_weeds: every blob
of a camera frame, whole-frame features). The file records its source (rendered / real / both), the data, the
settings and the held-out scores. Loading checks everything a caller relies on, so a corrupt or foreign file is
one clear WeedModelError, never a traceback deep inside the classifier.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from agritwin.errors import AgritwinError
from agritwin.perception.weeds.classifier import CLASSES, LinearClassifier

MODEL_FORMAT = "agritwin-weed-model"
MODEL_VERSION = 2
KINDS = ("patch", "frame")


class WeedModelError(AgritwinError, ValueError):
    """A weed model file that cannot be used (names the file and the problem)."""


@dataclass(frozen=True)
class WeedModel:
    kind: str
    classifier: LinearClassifier
    meta: dict = field(default_factory=dict)


def model_to_json(model: WeedModel) -> str:
    clf = model.classifier
    data = {"format": MODEL_FORMAT, "version": MODEL_VERSION, "kind": model.kind, "classes": list(CLASSES),
            "feature_names": list(clf.feature_names), "mean": clf.mean.tolist(), "scale": clf.scale.tolist(),
            "weights": clf.weights.tolist(), "bias": clf.bias, "meta": model.meta}
    return json.dumps(data, indent=1) + "\n"


def save_model(model: WeedModel, path: Path) -> None:
    """Write atomically (a temporary file renamed over the target), so a failed write never leaves half a file
    where a working model was."""
    path = Path(path)
    text = model_to_json(model)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent if str(path.parent) else ".")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _vector(data: dict, key: str, n: int, path: Path) -> np.ndarray:
    try:
        v = np.array(data[key], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise WeedModelError(f"{path}: '{key}' is missing or not a list of numbers") from exc
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise WeedModelError(f"{path}: '{key}' must hold {n} finite numbers, one per feature")
    return v


def parse_model(text: str, *, path: Path) -> WeedModel:
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise WeedModelError(f"{path}: not JSON ({exc})") from exc
    if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
        raise WeedModelError(f"{path}: not an agritwin weed model (no \"format\": \"{MODEL_FORMAT}\")")
    if data.get("version") != MODEL_VERSION:
        raise WeedModelError(f"{path}: weed model version {data.get('version')!r}, this agritwin reads "
                             f"version {MODEL_VERSION} (retrain it with `agritwin weeds train`)")
    if data.get("kind") not in KINDS:
        raise WeedModelError(f"{path}: model kind must be one of {', '.join(KINDS)}, got {data.get('kind')!r}")
    if data.get("classes") != list(CLASSES):
        raise WeedModelError(f"{path}: classes must be {list(CLASSES)}, got {data.get('classes')!r}")
    names = data.get("feature_names")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise WeedModelError(f"{path}: 'feature_names' must be a non-empty list of names")
    n = len(names)
    mean, scale, weights = (_vector(data, k, n, path) for k in ("mean", "scale", "weights"))
    if np.any(scale <= 0):
        raise WeedModelError(f"{path}: 'scale' must be positive")
    bias = data.get("bias")
    if not isinstance(bias, (int, float)) or isinstance(bias, bool) or not np.isfinite(bias):
        raise WeedModelError(f"{path}: 'bias' must be a finite number")
    meta = data.get("meta", {})
    if not isinstance(meta, dict):
        raise WeedModelError(f"{path}: 'meta' must be an object")
    return WeedModel(data["kind"], LinearClassifier(tuple(names), mean, scale, weights, float(bias)), meta)


def load_model(path: Path) -> WeedModel:
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise WeedModelError(f"{path}: cannot read the weed model ({reason})") from exc
    return parse_model(text, path=path)


def resolve(model, *, kind: str, default, feature_names: tuple[str, ...]) -> LinearClassifier:
    """The classifier of `model` (None → default(), a path, a WeedModel or a LinearClassifier), checked to be of
    this kind and to read exactly these features."""
    if model is None:
        model = default()
    if isinstance(model, (str, os.PathLike)):
        model = load_model(Path(model))
    if isinstance(model, WeedModel):
        if model.kind != kind:
            raise WeedModelError(f"a {model.kind!r} weed model cannot be used here: this needs a {kind!r} model")
        clf = model.classifier
    elif isinstance(model, LinearClassifier):
        clf = model
    else:
        raise WeedModelError(f"a weed model must be a path, WeedModel or LinearClassifier, got {type(model).__name__}")
    if clf.feature_names != tuple(feature_names):
        raise WeedModelError(f"the weed model reads other features than this agritwin computes "
                             f"({len(clf.feature_names)} vs {len(feature_names)}; retrain it with `agritwin weeds train`)")
    return clf
