"""The linear classifier y = w·x + c (a linear discriminant or a logistic regression) and evaluation helpers
(balanced accuracy, stratified k-fold) in plain numpy. Its file format is model.py's."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CLASSES = ("broad", "narrow")  # label 0, label 1


@dataclass(frozen=True)
class LdaParams:
    """shrinkage: share of the mean feature variance added to the covariance's diagonal, so that strongly
    correlated CE values (neighbouring scales) do not blow the weights up."""

    shrinkage: float = 0.05


@dataclass(frozen=True)
class LinearClassifier:
    """Standardise with mean/scale, then y = weights·x + bias; y > 0 is "narrow"."""

    feature_names: tuple[str, ...]
    mean: np.ndarray
    scale: np.ndarray
    weights: np.ndarray
    bias: float

    def decision(self, x: np.ndarray) -> np.ndarray:
        """Signed distance-like score per row of x (N×F, or one F-vector → a float array of shape ())."""
        z = (np.asarray(x, dtype=float) - self.mean) / self.scale
        return z @ self.weights + self.bias

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Labels (0 broad, 1 narrow) per row of x."""
        return (self.decision(x) > 0).astype(int)


def fit_lda(x: np.ndarray, y: np.ndarray, *, feature_names: tuple[str, ...], params: LdaParams) -> LinearClassifier:
    """Fisher's linear discriminant with equal class priors (the threshold halfway between the projected class
    means), so that the balanced accuracy, not the majority class, is what it optimises."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=int)
    if x.ndim != 2 or len(x) != len(y) or x.shape[1] != len(feature_names):
        raise ValueError(f"fit_lda needs N×{len(feature_names)} features and N labels, got {x.shape} and {y.shape}")
    if not (np.any(y == 0) and np.any(y == 1)):
        raise ValueError("fit_lda needs examples of both classes")
    mean = x.mean(axis=0)
    scale = x.std(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    z = (x - mean) / scale
    m0, m1 = z[y == 0].mean(axis=0), z[y == 1].mean(axis=0)
    within = np.concatenate([z[y == 0] - m0, z[y == 1] - m1])
    cov = within.T @ within / max(len(z) - 2, 1)
    cov += params.shrinkage * max(float(np.trace(cov)) / len(cov), 1e-12) * np.eye(len(cov))
    w = np.linalg.solve(cov, m1 - m0)
    bias = -float(w @ (m0 + m1)) / 2
    return LinearClassifier(tuple(feature_names), mean, scale, w, bias)


@dataclass(frozen=True)
class LogisticParams:
    """l2_penalty: ridge weight on the standardised weights (not the bias); iterations / tolerance of Newton's
    method."""

    l2_penalty: float = 1.0
    max_iterations: int = 50
    tolerance: float = 1e-7


def fit_logistic(x: np.ndarray, y: np.ndarray, *, feature_names: tuple[str, ...], params: LogisticParams,
                 sample_weight: np.ndarray | None = None) -> LinearClassifier:
    """L2-regularised logistic regression by Newton's method on standardised features. sample_weight (default:
    equal class totals) lets the caller give every species the same say, so a rare hard species (maize among the
    grasses) is not outvoted by the easy ones."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=int)
    if x.ndim != 2 or len(x) != len(y) or x.shape[1] != len(feature_names):
        raise ValueError(f"fit_logistic needs N×{len(feature_names)} features and N labels, got {x.shape} and {y.shape}")
    if not (np.any(y == 0) and np.any(y == 1)):
        raise ValueError("fit_logistic needs examples of both classes")
    if sample_weight is None:
        sample_weight = np.where(y == 1, 0.5 / np.mean(y == 1), 0.5 / np.mean(y == 0))
    w_s = np.asarray(sample_weight, dtype=float)
    mean = x.mean(axis=0)
    scale = x.std(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    z = np.c_[(x - mean) / scale, np.ones(len(x))]
    reg = params.l2_penalty * np.eye(z.shape[1])
    reg[-1, -1] = 0.0
    w = np.zeros(z.shape[1])
    for _ in range(params.max_iterations):
        p = 1.0 / (1.0 + np.exp(-np.clip(z @ w, -50, 50)))
        grad = z.T @ (w_s * (p - y)) + reg @ w
        hess = (z * (w_s * p * (1 - p))[:, None]).T @ z + reg + 1e-9 * np.eye(z.shape[1])
        step = np.linalg.solve(hess, grad)
        w -= step
        if float(np.abs(step).max()) < params.tolerance:
            break
    return LinearClassifier(tuple(feature_names), mean, scale, w[:-1], float(w[-1]))


def balanced_accuracy(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    """Mean of the per-class recalls over the classes present in y_true."""
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    recalls = [float(np.mean(y_pred[y_true == c] == c)) for c in np.unique(y_true)]
    return float(np.mean(recalls)) if recalls else float("nan")


def stratified_folds(y: np.ndarray, *, k: int, rng: np.random.Generator) -> list[np.ndarray]:
    """k disjoint test-index arrays covering every example once; each class is dealt round-robin after a shuffle,
    so every fold holds the same share of each class (± 1)."""
    y = np.asarray(y)
    if k < 2:
        raise ValueError(f"stratified_folds needs k >= 2, got {k}")
    folds: list[list[int]] = [[] for _ in range(k)]
    offset = 0
    for c in np.unique(y):
        idx = rng.permutation(np.flatnonzero(y == c))
        for j, i in enumerate(idx):
            folds[(j + offset) % k].append(int(i))
        offset += len(idx)
    return [np.sort(np.array(f, dtype=int)) for f in folds]


def cross_validate(x: np.ndarray, y: np.ndarray, *, feature_names: tuple[str, ...], k: int,
                   rng: np.random.Generator, params: LdaParams) -> tuple[float, np.ndarray]:
    """Balanced accuracy of out-of-fold predictions of stratified k-fold LDA, and those predictions."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=int)
    pred = np.empty(len(y), dtype=int)
    for test in stratified_folds(y, k=k, rng=rng):
        train = np.setdiff1d(np.arange(len(y)), test)
        clf = fit_lda(x[train], y[train], feature_names=feature_names, params=params)
        pred[test] = clf.predict(x[test])
    return balanced_accuracy(y, pred), pred
