"""The small helpers of the row stages' compiled kernels against numpy's own routines."""

import numpy as np

from agritwin.perception.small_kernels import median_of_sorted, solve_in_place, sorted_copy, stable_argsort


def test_solve_matches_numpy_on_normal_equations():
    rng = np.random.default_rng(0)
    for n in (3, 6):
        for _ in range(50):
            a = rng.normal(size=(20, n))
            normal, rhs = a.T @ a, rng.normal(size=n)
            expected = np.linalg.solve(normal, rhs)
            work, x = normal.copy(), rhs.copy()
            solve_in_place(work, x)
            np.testing.assert_allclose(x, expected, rtol=1e-9, atol=1e-12)


def test_pivoting_handles_a_zero_leading_entry():
    a = np.array([[0.0, 2.0, 1.0], [1.0, 0.0, 0.0], [3.0, 1.0, 5.0]])
    b = np.array([1.0, 2.0, 3.0])
    x = b.copy()
    solve_in_place(a.copy(), x)
    np.testing.assert_allclose(x, np.linalg.solve(a, b))


def test_sorting_is_stable_and_matches_numpy():
    rng = np.random.default_rng(1)
    for n in (0, 1, 2, 7, 30):
        v = rng.integers(0, 5, n).astype(float)  # many ties
        np.testing.assert_array_equal(stable_argsort(v), np.argsort(v, kind="stable"))
        np.testing.assert_array_equal(sorted_copy(v), np.sort(v))
        if n:
            assert median_of_sorted(np.sort(v)) == np.median(v)
