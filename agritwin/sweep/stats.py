"""Statistics for sweeps and comparisons, in numpy: percentile summaries, bootstrap intervals, Wilcoxon signed-rank.

Bootstrap resampling is seeded (BootstrapParams.seed), so a summary is the same file every time it is written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BootstrapParams:
    resamples: int = 2000
    confidence: float = 0.95
    seed: int = 0


@dataclass(frozen=True)
class Interval:
    low: float
    high: float


def bootstrap_interval(x: np.ndarray, statistic, *, params: BootstrapParams = BootstrapParams()) -> Interval:
    """Percentile bootstrap interval of `statistic` (a numpy reducer taking axis=1) over resamples of x."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return Interval(math.nan, math.nan)
    rng = np.random.default_rng(params.seed)
    idx = rng.integers(0, len(x), size=(params.resamples, len(x)))
    stats = statistic(x[idx], axis=1)
    tail = (1 - params.confidence) / 2 * 100
    lo, hi = np.percentile(stats, [tail, 100 - tail])
    return Interval(float(lo), float(hi))


@dataclass(frozen=True)
class Summary:
    n: int
    median: float
    p95: float
    ci_low: float  # bootstrap interval of the median
    ci_high: float


def summarise(x: np.ndarray, *, params: BootstrapParams = BootstrapParams()) -> Summary:
    x = np.asarray(x, dtype=float)
    x = x[~np.isnan(x)]
    if len(x) == 0:
        return Summary(0, math.nan, math.nan, math.nan, math.nan)
    ci = bootstrap_interval(x, np.median, params=params)
    return Summary(len(x), float(np.median(x)), float(np.percentile(x, 95)), ci.low, ci.high)


def wilcoxon_signed_rank_p(d: np.ndarray) -> float:
    """Two-sided p of the Wilcoxon signed-rank test that the paired differences d are centred on 0.

    Zero differences are dropped (Wilcoxon's convention); ties get mid-ranks. The null distribution of the
    positive-rank sum is exact (counted over all 2^n sign patterns by dynamic programming on doubled ranks) up to
    EXACT_MAX_N pairs, then the normal approximation with the tie correction.
    """
    d = np.asarray(d, dtype=float)
    d = d[~np.isnan(d)]
    d = d[d != 0]
    n = len(d)
    if n == 0:
        return 1.0
    ranks = _midranks(np.abs(d))
    w_plus = float(ranks[d > 0].sum())
    if n <= EXACT_MAX_N:
        doubled = np.rint(2 * ranks).astype(int)
        total = int(doubled.sum())
        counts = np.zeros(total + 1)
        counts[0] = 1.0
        for r in doubled:  # every rank is >= 1, so r >= 2
            grown = counts.copy()
            grown[r:] += counts[:-r]
            counts = grown
        probs = counts / counts.sum()
        k = int(round(2 * w_plus))
        mean2 = total / 2
        # Two-sided: the probability of a sum at least as far from the mean as the one seen.
        far = np.abs(np.arange(total + 1) - mean2) >= abs(k - mean2) - 1e-9
        return float(min(1.0, probs[far].sum()))
    mean = n * (n + 1) / 4
    _, tie_counts = np.unique(np.abs(d), return_counts=True)
    var = n * (n + 1) * (2 * n + 1) / 24 - float((tie_counts**3 - tie_counts).sum()) / 48
    if var <= 0:
        return 1.0
    z = (abs(w_plus - mean) - 0.5) / math.sqrt(var)
    return float(min(1.0, math.erfc(max(z, 0.0) / math.sqrt(2))))


EXACT_MAX_N = 60


def _midranks(a: np.ndarray) -> np.ndarray:
    order = np.argsort(a, kind="stable")
    ranks = np.empty(len(a))
    sorted_a = a[order]
    i = 0
    while i < len(a):
        j = i
        while j + 1 < len(a) and sorted_a[j + 1] == sorted_a[i]:
            j += 1
        ranks[order[i:j + 1]] = (i + j) / 2 + 1
        i = j + 1
    return ranks
