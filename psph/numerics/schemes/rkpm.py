"""First-order RKPM (Liu et al. 1995; seed eq. 11), assembled into pair weights.

Corrected shape functions ``Psi_j(x) = C(x) . p(x - x_j) W(x - x_j) V_j`` with the
linear basis ``p(y) = [1, y/h]`` (scaled by ``h`` so that the moment matrix is
dimensionless and its condition number meaningful). The moment matrix
``M(x) = sum_j V_j p p^T W`` **includes the self term** ``j = i`` (where ``p = e_1``),
as usual for RKPM, and ``M C = e_1`` enforces the reproduction of linear fields.

Differentiating ``M C = e_1`` gives ``dC_a = -M^-1 (d_a M) C`` and
``lap C = -M^-1 (lap M C + 2 sum_a d_a M dC_a)``. The Laplacian of the corrected shape
function is ``lap Psi_j = lap C . phi_j + 2 sum_a dC_a . d_a phi_j + C . lap phi_j``
with ``phi_j = p W V_j``, and the scheme is used in the antisymmetric form
``lap T_i = sum_j lap Psi_j(x_i) (T_j - T_i)``.

Exact for linear fields on any cloud; not exact for quadratics, even on a lattice.
``cond`` receives the 1-norm condition number of ``M``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.numerics import kernels
from psph.numerics.schemes._pairs import pair_x, point_buffers, row_points
from psph.numerics.smalllinalg import invert


def assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, mirror, lo, hi):
    """RKPM weights; with ``mirror`` the points include the images in the box faces."""
    _assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, mirror, lo, hi,
              *point_buffers(ptr, rows))


@njit(cache=True)
def _assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, mirror, lo, hi, disp, pvol, slot):
    inv_h = 1.0 / h
    w0 = kernels.w(0.0, h, kernel)
    lap_w0 = 3.0 * kernels.d2w(0.0, h, kernel)
    for n in range(rows.shape[0]):
        i = rows[n]
        M = np.zeros((4, 4))
        dM = np.zeros((3, 4, 4))
        LM = np.zeros((4, 4))
        p = np.empty(4)
        g = np.zeros(4)
        # self term: y = 0, p = e_1, grad W = 0
        Vi = vol[i]
        M[0, 0] += Vi * w0
        LM[0, 0] += Vi * lap_w0
        for a in range(3):
            dM[a, a + 1, 0] += Vi * w0 * inv_h
            dM[a, 0, a + 1] += Vi * w0 * inv_h
            LM[a + 1, a + 1] += 2.0 * Vi * w0 * inv_h * inv_h
        npts = row_points(pos, vol, i, ptr, col, mirror, lo, hi, 2.0 * h, disp, pvol, slot)
        for pt in range(npts):
            y, r, dwr, d2w_ = pair_x(disp, pt, h, kernel)
            V = pvol[pt]
            W = kernels.w(r, h, kernel)
            lap_w = d2w_ + 2.0 * dwr
            p[0] = 1.0
            for a in range(3):
                p[a + 1] = y[a] * inv_h
                g[a + 1] = dwr * y[a]
            for s in range(4):
                for t in range(4):
                    pp = p[s] * p[t]
                    M[s, t] += V * pp * W
                    LM[s, t] += V * (2.0 * (g[s] * p[t] + p[s] * g[t]) * inv_h + pp * lap_w)
                    for a in range(3):
                        dM[a, s, t] += V * pp * g[a + 1]
            for a in range(3):
                LM[a + 1, a + 1] += 2.0 * V * W * inv_h * inv_h
                for t in range(4):
                    dM[a, a + 1, t] += V * W * inv_h * p[t]
                    dM[a, t, a + 1] += V * W * inv_h * p[t]
        Minv = np.empty((4, 4))
        c_m = invert(M, Minv, np.empty((4, 4)))
        cond[i] = c_m
        if not np.isfinite(c_m):
            continue
        C = Minv[:, 0].copy()
        dC = np.zeros((3, 4))
        rhs = np.zeros(4)
        for s in range(4):
            for t in range(4):
                rhs[s] += LM[s, t] * C[t]
        for a in range(3):
            tmp = np.zeros(4)
            for s in range(4):
                for t in range(4):
                    tmp[s] += dM[a, s, t] * C[t]
            for s in range(4):
                for t in range(4):
                    dC[a, s] -= Minv[s, t] * tmp[t]
            for s in range(4):
                for t in range(4):
                    rhs[s] += 2.0 * dM[a, s, t] * dC[a, t]
        LC = np.zeros(4)
        for s in range(4):
            for t in range(4):
                LC[s] -= Minv[s, t] * rhs[t]
        for k in range(ptr[i], ptr[i + 1]):
            w[k] = 0.0
        for pt in range(npts):
            k = slot[pt]
            if k < 0:
                continue
            y, r, dwr, d2w_ = pair_x(disp, pt, h, kernel)
            W = kernels.w(r, h, kernel)
            lap_w = d2w_ + 2.0 * dwr
            p[0] = 1.0
            for a in range(3):
                p[a + 1] = y[a] * inv_h
            lc_p = 0.0
            c_p = 0.0
            for s in range(4):
                lc_p += LC[s] * p[s]
                c_p += C[s] * p[s]
            total = lc_p * W + c_p * lap_w
            for a in range(3):
                grad_a = dwr * y[a]
                dca_p = 0.0
                for s in range(4):
                    dca_p += dC[a, s] * p[s]
                total += 2.0 * (dC[a, a + 1] * W * inv_h + dca_p * grad_a)
                total += 2.0 * C[a + 1] * grad_a * inv_h
            w[k] += pvol[pt] * total
