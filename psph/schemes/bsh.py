"""Brookshaw's Laplacian (BSH; Brookshaw 1985; seed eq. 9).

``lap T_i = sum_j w_ij (T_j - T_i)`` with ``w_ij = -2 V_j (dW/dr)(r_ij) / r_ij > 0``.
The weights are symmetric for equal volumes, so the heat exchanged between two
particles is antisymmetric and the scheme conserves energy exactly.
"""

from __future__ import annotations

from numba import njit

from psph.schemes._pairs import pair


@njit(cache=True)
def assemble(pos, vol, ptr, col, rows, h, kernel, w, cond):
    for n in range(rows.shape[0]):
        i = rows[n]
        for k in range(ptr[i], ptr[i + 1]):
            j = col[k]
            _, _, dwr, _ = pair(pos, i, j, h, kernel)
            w[k] = -2.0 * vol[j] * dwr
        cond[i] = 1.0
