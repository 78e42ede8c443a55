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
