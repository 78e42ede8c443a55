"""Brookshaw's Laplacian (BSH; Brookshaw 1985; seed eq. 9).

``lap T_i = sum_j w_ij (T_j - T_i)`` with ``w_ij = -2 V_j (dW/dr)(r_ij) / r_ij > 0``.
The weights are symmetric for equal volumes, so the heat exchanged between two
particles is antisymmetric and the scheme conserves energy exactly.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.numerics import kernels
from psph.numerics.schemes._pairs import mirror_vectors, near_faces, pair


@njit(cache=True)
def assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, mirror, lo, hi):
    """BSH weights; with ``mirror`` the box faces reflect, as in
    :func:`psph.numerics.schemes.pse.assemble`."""
    radius = 2.0 * h
    near = np.zeros((3, 2), dtype=np.bool_)
    images = np.empty((26, 3))
    for n in range(rows.shape[0]):
        i = rows[n]
        use = mirror and near_faces(pos, i, lo, hi, radius, near)
        for k in range(ptr[i], ptr[i + 1]):
            j = col[k]
            _, _, dwr, _ = pair(pos, i, j, h, kernel)
            if use:
                for m in range(mirror_vectors(pos, i, j, lo, hi, near, radius * radius, images)):
                    r = np.sqrt(images[m, 0] ** 2 + images[m, 1] ** 2 + images[m, 2] ** 2)
                    dwr += kernels.dw_over_r(r, h, kernel)
            w[k] = -2.0 * vol[j] * dwr
        cond[i] = 1.0
