import itertools

import numpy as np

from agritwin.sweep.stats import _midranks, bootstrap_interval, summarise, wilcoxon_signed_rank_p


def _brute_force_p(d):
    d = d[d != 0]
    r = _midranks(np.abs(d))
    mean, seen = r.sum() / 2, r[d > 0].sum()
    hits = [abs((r * np.array(s)).sum() - mean) >= abs(seen - mean) - 1e-9
            for s in itertools.product([0, 1], repeat=len(d))]
    return float(np.mean(hits))


def test_wilcoxon_exact_matches_enumeration_with_ties_and_zeros():
    rng = np.random.default_rng(3)
    for n in (1, 3, 6, 9):
        d = np.round(rng.normal(0.3, 1.0, n), 1)
        d[0] = 0.0
        d[-1] = d[1] if n > 2 else d[-1]
        assert abs(wilcoxon_signed_rank_p(d) - (_brute_force_p(d) if np.any(d) else 1.0)) < 1e-12
    assert wilcoxon_signed_rank_p(np.arange(1.0, 6.0)) == 2 / 32
    assert wilcoxon_signed_rank_p(np.zeros(4)) == 1.0


def test_wilcoxon_normal_approximation_is_close_to_exact():
    rng = np.random.default_rng(0)
    d = rng.normal(0.2, 1.0, 61)
    p_normal = wilcoxon_signed_rank_p(d)
    assert 0.0 < p_normal < 1.0
    from agritwin.sweep import stats
    exact = stats.EXACT_MAX_N
    stats.EXACT_MAX_N = 100
    try:
        assert abs(wilcoxon_signed_rank_p(d) - p_normal) < 0.01
    finally:
        stats.EXACT_MAX_N = exact


def test_bootstrap_is_seeded_and_brackets_the_statistic():
    x = np.random.default_rng(1).normal(5.0, 1.0, 40)
    a, b = bootstrap_interval(x, np.median), bootstrap_interval(x, np.median)
    assert a == b and a.low < np.median(x) < a.high
    s = summarise(np.array([1.0, 2.0, np.nan, 3.0]))
    assert (s.n, s.median) == (3, 2.0) and s.ci_low <= 2.0 <= s.ci_high
