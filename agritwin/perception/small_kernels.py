"""Helpers of the row stages' numba kernels, for the few values a frame has (tens of points, a dozen rows).

Dense solves of tiny systems (3×3, 6×6 normal equations): LAPACK's call overhead would dominate, and numba's own
np.linalg needs SciPy; Gaussian elimination with partial pivoting (LAPACK's pivot choice: the largest magnitude,
the first on ties). Sorting by insertion (stable, as numpy's mergesort): on a dozen values it is as fast as
numpy's sorts and compiles in a fraction of their time.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def solve_in_place(a: np.ndarray, b: np.ndarray) -> None:
    """Solve a·x = b for x (n×n a, n b); a is destroyed and b becomes x."""
    n = a.shape[0]
    for col in range(n):
        piv = col
        big = abs(a[col, col])
        for r in range(col + 1, n):
            if abs(a[r, col]) > big:
                big = abs(a[r, col])
                piv = r
        if piv != col:
            for c in range(col, n):
                a[col, c], a[piv, c] = a[piv, c], a[col, c]
            b[col], b[piv] = b[piv], b[col]
        inv = 1.0 / a[col, col]
        for r in range(col + 1, n):
            f = a[r, col] * inv
            if f != 0.0:
                for c in range(col + 1, n):
                    a[r, c] -= f * a[col, c]
                b[r] -= f * b[col]
    for r in range(n - 1, -1, -1):
        s = b[r]
        for c in range(r + 1, n):
            s -= a[r, c] * b[c]
        b[r] = s / a[r, r]


@njit(cache=True, nogil=True)
def stable_argsort(values: np.ndarray) -> np.ndarray:
    """Indices that sort values ascending, equal values in their original order (np.argsort(kind="stable"))."""
    order = np.arange(len(values))
    for i in range(1, len(values)):
        j, o = i, order[i]
        while j > 0 and values[o] < values[order[j - 1]]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = o
    return order


@njit(cache=True, nogil=True)
def sorted_copy(values: np.ndarray) -> np.ndarray:
    """values ascending (np.sort for values without NaN)."""
    return values[stable_argsort(values)]


@njit(cache=True, nogil=True)
def distinct_sorted(values: np.ndarray) -> np.ndarray:
    """The distinct values ascending (np.unique for values without NaN)."""
    v = sorted_copy(values)
    n = min(len(v), 1)
    for i in range(1, len(v)):
        if v[i] != v[n - 1]:
            v[n] = v[i]
            n += 1
    return v[:n]


@njit(cache=True, nogil=True)
def median_of_sorted(v: np.ndarray) -> float:
    m = len(v) // 2
    return v[m] if len(v) % 2 else 0.5 * (v[m - 1] + v[m])


@njit(cache=True, nogil=True)
def power_of(r, p):
    """r**p, by multiplication for whole p (the settings used: a float power costs more than the rest of a pixel's
    arithmetic)."""
    n = int(p)
    if n == p and 0 <= n <= 8:
        out = 1.0
        for _ in range(n):
            out *= r
        return out
    return r**p
