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


def test_distinct_sorted_matches_unique():
    from agritwin.perception.small_kernels import distinct_sorted

    rng = np.random.default_rng(2)
    for n in (0, 1, 2, 9, 40):
        v = rng.integers(0, 6, n).astype(float) * 7.5
        np.testing.assert_array_equal(distinct_sorted(v), np.unique(v))
        np.testing.assert_array_equal(distinct_sorted(np.stack([v, v], axis=1)[:, 1]), np.unique(v))  # a strided view


def test_integral_rows_are_cv2_integral_rows():
    import cv2

    from agritwin.perception.strips import _integral_rows

    rng = np.random.default_rng(3)
    for h, w in ((1, 1), (7, 5), (30, 41)):
        mask = (rng.random((h, w)) < 0.4).astype(np.uint8)
        rows = np.unique(rng.integers(0, h + 1, 4))
        np.testing.assert_array_equal(_integral_rows(mask, rows), cv2.integral(mask)[rows])


def _random_rows(rng, n, width):
    from agritwin.perception.rows import CropRow

    rows = []
    for _ in range(n):
        degree = int(rng.integers(1, 4))
        coeffs = np.concatenate([rng.normal(0, 1e-3, degree - 1), [rng.normal(0, 0.5), rng.uniform(-50, width + 50)]])
        lo = float(rng.uniform(0, 150))
        rows.append(CropRow(coeffs, (lo, float(rng.uniform(lo, 300))), 0.0, 0.0, np.zeros((0, 2)), np.zeros((0, 2))))
    return rows


def test_mask_contrast_matches_the_numpy_formula():
    from agritwin.perception.row_columns import mask_contrast

    def reference(mask, rows, y):  # row_contrast as it was written in numpy
        h, w = mask.shape
        xs = np.stack([np.asarray(r.x_at(y), float) for r in rows], axis=1)
        mids = (xs[:, 1:] + xs[:, :-1]) / 2
        yi = np.repeat(np.round(y).astype(np.int64)[:, None], xs.shape[1], axis=1)

        def share(x, yy):
            xi = np.round(x).astype(np.int64)
            ok = (xi >= 0) & (xi < w)
            return float(mask[yy[ok], xi[ok]].mean()) if ok.any() else 0.0

        return share(xs, yi) - share(mids, yi[:, 1:])

    rng = np.random.default_rng(5)
    mask = (rng.random((300, 400)) < 0.3).astype(np.uint8)
    y = np.linspace(299, 89.7, 24)
    for n in (2, 3, 8):
        for _ in range(20):
            rows = _random_rows(rng, n, 400)
            assert mask_contrast(mask, rows, y) == reference(mask, rows, y)
