"""Small dense linear algebra (n <= 6) inside Numba loops, without LAPACK calls.

The correction matrices of the corrected schemes are 3x3, 4x4 and 6x6 per particle.
Calling LAPACK for each of a million particles costs more than the arithmetic, so they
are inverted here by Gauss-Jordan elimination with partial pivoting. The inverse also
gives the 1-norm condition number ``||A||_1 ||A^-1||_1`` that decides the fallback.
"""

from __future__ import annotations

import numpy as np
from numba import njit

@njit(cache=True)
def invert(a, out, work):
    """Invert the square matrix ``a`` into ``out``; return its 1-norm condition number.

    ``work`` is scratch of the same shape as ``a``. ``a`` is left unchanged. Returns
    ``inf`` (and leaves ``out`` undefined) when a pivot vanishes relative to the
    matrix norm.
    """
    n = a.shape[0]
    norm_a = 0.0
    for c in range(n):
        s = 0.0
        for r in range(n):
            s += abs(a[r, c])
        norm_a = max(norm_a, s)
    if not norm_a > 0.0 or not np.isfinite(norm_a):
        return np.inf
    for r in range(n):
        for c in range(n):
            work[r, c] = a[r, c]
            out[r, c] = 1.0 if r == c else 0.0
    tiny = 1e-14 * norm_a
    for c in range(n):
        p = c
        best = abs(work[c, c])
        for r in range(c + 1, n):
            v = abs(work[r, c])
            if v > best:
                best = v
                p = r
        if not best > tiny:
            return np.inf
        if p != c:
            for k in range(n):
                t = work[c, k]
                work[c, k] = work[p, k]
                work[p, k] = t
                t = out[c, k]
                out[c, k] = out[p, k]
                out[p, k] = t
        inv_pivot = 1.0 / work[c, c]
        for k in range(n):
            work[c, k] *= inv_pivot
            out[c, k] *= inv_pivot
        for r in range(n):
            if r != c:
                f = work[r, c]
                if f != 0.0:
                    for k in range(n):
                        work[r, k] -= f * work[c, k]
                        out[r, k] -= f * out[c, k]
    norm_inv = 0.0
    for c in range(n):
        s = 0.0
        for r in range(n):
            s += abs(out[r, c])
        norm_inv = max(norm_inv, s)
    return norm_a * norm_inv


@njit(cache=True, inline="always")
def matmul(a, b):
    """``a @ b`` for small matrices, without a BLAS call."""
    n, m = a.shape
    p = b.shape[1]
    out = np.zeros((n, p))
    for i in range(n):
        for k in range(m):
            f = a[i, k]
            for j in range(p):
                out[i, j] += f * b[k, j]
    return out


@njit(cache=True, inline="always")
def tmatvec(a, v):
    """``a.T @ v`` for a small matrix, without a BLAS call."""
    n, m = a.shape
    out = np.zeros(m)
    for i in range(n):
        f = v[i]
        for j in range(m):
            out[j] += a[i, j] * f
    return out
