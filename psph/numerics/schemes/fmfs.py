"""Fatehi and Manzari's scheme (FMFS; Fatehi & Manzari 2011; seed eqs. 18-21),
assembled into pair weights.

With ``e = x_ij / r``, ``grad_i W_ij = W' e`` and the first-order gradient
``grad~ T_i = K^-1 sum_j V_j (T_j - T_i) grad_i W_ij`` (as in CSPM), the Laplacian is::

    lap T_i = G : sum_j 2 V_j (e ⊗ grad_i W_ij) [ (T_i - T_j)/r - e . grad~ T_i ],

with the symmetric renormalisation tensor ``G`` chosen so that the operator is exact
for every quadratic field. A Taylor expansion of the bracket gives ``G : Lambda = I``
(6 equations for the 6 components of ``G``) with::

    Lambda_abcd = -( E_abcd + A_abm (K^-1)_mn C_ncd ),
    E_abcd = sum_j V_j r W' e_a e_b e_c e_d,
    A_abm  = sum_j V_j W' e_a e_b e_m,
    C_ncd  = sum_j V_j r^2 W' e_n e_c e_d.

(The seed prints both eq. 20 and eq. 21 as ``E``; the second is ``C``.) Our sign
convention, with ``T_i - T_j`` in the bracket, gives ``G = I`` and BSH in the continuum
limit, and makes ``x^2 + y^2 + z^2`` come out as ``+6``.

Linear in ``T_j - T_i``: with ``beta_j = W'_j e^T G e`` and
``rho = sum_j 2 V_j beta_j e_j``, the weights are
``w_ij = V_j ( -2 beta_j / r_j - grad_i W_ij . K^-T rho )``.

``cond`` receives the larger 1-norm condition number of ``K`` and of the 6x6 system.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.numerics.schemes._pairs import TRACE, VOIGT_A, VOIGT_B, pair_x, point_buffers, row_points
from psph.numerics.smalllinalg import invert, matmul, tmatvec

_MULT = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0])


def assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, mirror, lo, hi):
    """FMFS weights; with ``mirror`` the points include the images in the box faces."""
    _assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, mirror, lo, hi,
              *point_buffers(ptr, rows))


@njit(cache=True)
def _assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, mirror, lo, hi, disp, pvol, slot):
    for n in range(rows.shape[0]):
        i = rows[n]
        K = np.zeros((3, 3))
        E = np.zeros((6, 6))
        A = np.zeros((6, 3))
        C = np.zeros((3, 6))
        ee = np.empty(6)
        npts = row_points(pos, vol, i, ptr, col, mirror, lo, hi, 2.0 * h, disp, pvol, slot)
        for pt in range(npts):
            x, r, dwr, _ = pair_x(disp, pt, h, kernel)
            if r == 0.0:
                continue  # a face particle's own image
            V = pvol[pt]
            wp = dwr * r  # W'
            inv_r = 1.0 / r
            e0 = x[0] * inv_r
            e1 = x[1] * inv_r
            e2 = x[2] * inv_r
            e = (e0, e1, e2)
            for p in range(6):
                ee[p] = e[VOIGT_A[p]] * e[VOIGT_B[p]]
            vw = V * wp
            for a in range(3):
                for b in range(3):
                    K[a, b] -= vw * r * e[a] * e[b]
            for p in range(6):
                f = vw * ee[p]
                for q in range(6):
                    E[p, q] += f * r * ee[q]
                for m in range(3):
                    A[p, m] += f * e[m]
                    C[m, p] += f * r * r * e[m]
        Kinv = np.empty((3, 3))
        c_k = invert(K, Kinv, np.empty((3, 3)))
        if not np.isfinite(c_k):
            cond[i] = np.inf
            continue
        lam = -(E + matmul(matmul(A, Kinv), C))  # Lambda[(ab), (cd)]
        # sum_ab G_ab Lambda_abcd = t_cd, with G symmetric: M[q, p] = mult_p Lambda[p, q]
        M = np.empty((6, 6))
        for p in range(6):
            for q in range(6):
                M[q, p] = _MULT[p] * lam[p, q]
        Minv = np.empty((6, 6))
        c_m = invert(M, Minv, np.empty((6, 6)))
        cond[i] = max(c_k, c_m)
        if not np.isfinite(c_m):
            continue
        g = tmatvec(Minv.T, TRACE)
        G = np.empty((3, 3))
        for p in range(6):
            G[VOIGT_A[p], VOIGT_B[p]] = g[p]
            G[VOIGT_B[p], VOIGT_A[p]] = g[p]
        rho = np.zeros(3)
        for k in range(ptr[i], ptr[i + 1]):
            w[k] = 0.0
        for pt in range(npts):
            x, r, dwr, _ = pair_x(disp, pt, h, kernel)
            if r == 0.0:
                continue
            # beta = W' e^T G e = (W'/r) x^T G x / r
            xgx = 0.0
            for a in range(3):
                for b in range(3):
                    xgx += x[a] * G[a, b] * x[b]
            beta = dwr * xgx / r
            if slot[pt] >= 0:
                w[slot[pt]] -= 2.0 * pvol[pt] * beta / r
            for a in range(3):
                rho[a] += 2.0 * pvol[pt] * beta * x[a] / r
        nu = tmatvec(Kinv, rho)
        for pt in range(npts):
            k = slot[pt]
            if k < 0:
                continue
            x, r, dwr, _ = pair_x(disp, pt, h, kernel)
            w[k] -= pvol[pt] * dwr * (nu[0] * x[0] + nu[1] * x[1] + nu[2] * x[2])
