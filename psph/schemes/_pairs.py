"""Pair geometry and kernel values shared by the scheme assemblers (Numba helpers)."""

from __future__ import annotations

import numpy as np
from numba import njit

from psph import kernels

# Voigt order of the 6 independent components of a symmetric 3x3 tensor.
VOIGT_A = np.array([0, 1, 2, 0, 0, 1])
VOIGT_B = np.array([0, 1, 2, 1, 2, 2])
# t = [1, 1, 1, 0, 0, 0]: picks the trace (the Laplacian) out of a Voigt Hessian.
TRACE = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])


@njit(cache=True, inline="always")
def pair(pos, i, j, h, kernel):
    """Return ``(x_ij, r, dW/dr / r, d2W/dr2)`` for the pair (i, j); ``x_ij`` is a 3-tuple.

    A tuple, not an array, so that the inner loops allocate nothing.
    """
    x = (pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2])
    r = np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
    return x, r, kernels.dw_over_r(r, h, kernel), kernels.d2w(r, h, kernel)


@njit(cache=True, inline="always")
def hessian_voigt(x, r, dwr, d2w_, out):
    """Kernel Hessian ``d_a d_b W = W'' e_a e_b + (W'/r)(delta_ab - e_a e_b)`` in Voigt order."""
    for p in range(6):
        a = VOIGT_A[p]
        b = VOIGT_B[p]
        ee = x[a] * x[b] / (r * r)
        out[p] = d2w_ * ee + dwr * ((1.0 if a == b else 0.0) - ee)


@njit(cache=True, inline="always")
def near_faces(pos, i, lo, hi, radius, near):
    """``near[a, 0]`` / ``near[a, 1]``: particle ``i`` lies within ``radius`` of the box
    face ``lo[a]`` / ``hi[a]``. Returns True if it is near any face."""
    any_near = False
    for a in range(3):
        near[a, 0] = pos[i, a] - lo[a] < radius
        near[a, 1] = hi[a] - pos[i, a] < radius
        any_near = any_near or near[a, 0] or near[a, 1]
    return any_near


@njit(cache=True, inline="always")
def mirror_distances(pos, i, j, lo, hi, near, r2max, out):
    """Distances from ``i`` to the mirror images of ``j`` in the box faces near ``i``.

    Images are ``S x_j`` for every combination ``S`` of reflections in the near faces
    (one per axis at most; the identity is left out); only those closer than
    ``sqrt(r2max)`` are written to ``out``. Returns their number. The distance
    ``|x_i - S x_j| = |S x_i - x_j|`` is symmetric in ``i`` and ``j``.
    """
    d = np.empty((3, 3))
    count = np.zeros(3, dtype=np.int64)
    for a in range(3):
        d[a, 0] = pos[i, a] - pos[j, a]
        count[a] = 1
        if near[a, 0]:
            d[a, count[a]] = (pos[i, a] - lo[a]) + (pos[j, a] - lo[a])
            count[a] += 1
        if near[a, 1]:
            d[a, count[a]] = (pos[i, a] - hi[a]) + (pos[j, a] - hi[a])
            count[a] += 1
    n = 0
    for p in range(count[0]):
        for q in range(count[1]):
            for s in range(count[2]):
                if p == 0 and q == 0 and s == 0:
                    continue
                r2 = d[0, p] * d[0, p] + d[1, q] * d[1, q] + d[2, s] * d[2, s]
                if r2 < r2max:
                    out[n] = np.sqrt(r2)
                    n += 1
    return n
