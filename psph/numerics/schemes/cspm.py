"""CSPM (Chen et al. 1999; seed eqs. 12-15) and ICSPM (Korzilius et al. 2017; seed
eqs. 16-17), assembled into pair weights.

Gradient (first order, both schemes)::

    K grad T_i = g_i = sum_j V_j (T_j - T_i) grad_i W_ij,
    K_ab = sum_j V_j (grad_i W_ij)_a (x_ji)_b.

Hessian: the second-order Taylor expansion of ``T_j - T_i``, multiplied by each kernel
Hessian component and summed, gives a 6x6 system for ``H`` (Voigt order
``xx yy zz xy xz yz``)::

    B H = sum_j V_j (T_j - T_i) hess W_ij - R grad T_i,
    B_pq = sum_j V_j hess_p W_ij s_q (x_ji)_c (x_ji)_d,   s_q = 1/2 (c = d), 1 (c != d),
    R_pm = sum_j V_j hess_p W_ij (x_ji)_m.

ICSPM keeps the second-order term in the gradient, ``grad T = K^-1 (g - G H)`` with
``G_mq = sum_j V_j (grad_i W_ij)_m s_q (x_ji)_c (x_ji)_d``; substituting it replaces
``B`` by ``D = B - R K^-1 G`` (seed eq. 17). On a regular lattice ``G = R = 0`` by
symmetry, so ICSPM equals CSPM there.

The Laplacian is ``t . H`` with ``t = [1,1,1,0,0,0]``. Solving the transposed systems
once per particle, ``lambda = B^-T t`` (or ``D^-T t``) and ``nu = K^-T R^T lambda``,
makes it linear in ``T_j - T_i`` with weights
``w_ij = V_j (lambda . hess W_ij - nu . grad_i W_ij)``.

``cond`` receives the larger 1-norm condition number of ``K`` and ``B`` (or ``D``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.numerics.schemes._pairs import (
    TRACE,
    VOIGT_A,
    VOIGT_B,
    hessian_voigt,
    pair_x,
    point_buffers,
    row_points,
)
from psph.numerics.smalllinalg import invert, matmul, tmatvec


def assemble(pos, vol, ptr, col, rows, h, kernel, improved, w, cond, mirror, lo, hi):
    """CSPM/ICSPM weights; with ``mirror`` the points include the box-face images."""
    _assemble(pos, vol, ptr, col, rows, h, kernel, improved, w, cond, mirror, lo, hi,
              *point_buffers(ptr, rows))


@njit(cache=True)
def _assemble(pos, vol, ptr, col, rows, h, kernel, improved, w, cond, mirror, lo, hi, disp,
              pvol, slot):
    for n in range(rows.shape[0]):
        i = rows[n]
        K = np.zeros((3, 3))
        B = np.zeros((6, 6))
        R = np.zeros((6, 3))
        G = np.zeros((3, 6))
        hess = np.empty(6)
        cv = np.empty(6)
        npts = row_points(pos, vol, i, ptr, col, mirror, lo, hi, 2.0 * h, disp, pvol, slot)
        for pt in range(npts):
            x, r, dwr, d2w_ = pair_x(disp, pt, h, kernel)  # x = x_ij = -x_ji
            if r == 0.0:
                continue  # a face particle's own image
            V = pvol[pt]
            hessian_voigt(x, r, dwr, d2w_, hess)
            for q in range(6):
                c = VOIGT_A[q]
                d = VOIGT_B[q]
                cv[q] = (0.5 if c == d else 1.0) * x[c] * x[d]
            for a in range(3):
                ga = V * dwr * x[a]  # V (grad_i W)_a
                for b in range(3):
                    K[a, b] -= ga * x[b]
                if improved:
                    for q in range(6):
                        G[a, q] += ga * cv[q]
            for p in range(6):
                Vh = V * hess[p]
                for q in range(6):
                    B[p, q] += Vh * cv[q]
                for m in range(3):
                    R[p, m] -= Vh * x[m]
        Kinv = np.empty((3, 3))
        c_k = invert(K, Kinv, np.empty((3, 3)))
        if not np.isfinite(c_k):
            cond[i] = np.inf
            continue
        if improved:
            B = B - matmul(matmul(R, Kinv), G)
        Binv = np.empty((6, 6))
        c_b = invert(B, Binv, np.empty((6, 6)))
        cond[i] = max(c_k, c_b)
        if not np.isfinite(c_b):
            continue
        lam = tmatvec(Binv, TRACE)
        nu = tmatvec(Kinv, tmatvec(R, lam))
        for k in range(ptr[i], ptr[i + 1]):
            w[k] = 0.0
        for pt in range(npts):
            k = slot[pt]
            if k < 0:
                continue
            x, r, dwr, d2w_ = pair_x(disp, pt, h, kernel)
            hessian_voigt(x, r, dwr, d2w_, hess)
            s = 0.0
            for p in range(6):
                s += lam[p] * hess[p]
            for a in range(3):
                s -= nu[a] * dwr * x[a]
            w[k] += pvol[pt] * s
