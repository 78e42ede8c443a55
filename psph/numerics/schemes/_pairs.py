"""Pair geometry and kernel values shared by the scheme assemblers (Numba helpers)."""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.numerics import kernels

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
def _axis_vector(pi, pj, lo, hi, near_lo, near_hi, which):
    """Candidate ``which`` of one axis's component of ``x_i - S x_j``: 0 the direct one,
    then the image in the low face if ``i`` is near it, then the one in the high face."""
    if which == 0:
        return pi - pj
    if which == 1 and near_lo:
        return (pi - lo) + (pj - lo)
    return (pi - hi) + (pj - hi)


@njit(cache=True, inline="always")
def mirror_vectors(pos, i, j, lo, hi, near, r2max, out):
    """``x_i - S x_j`` for the mirror images ``S x_j`` of ``j`` in the box faces near ``i``.

    ``S`` runs over every combination of reflections in the near faces (one per axis
    at most; the identity is left out); only images closer than ``sqrt(r2max)`` are
    written to ``out`` (rows of 3). Returns their number. ``|x_i - S x_j|`` is symmetric
    in ``i`` and ``j``; with ``j = i`` these are the images of ``i`` itself. (Scalars
    only: a call is made for every neighbour of a row near a face, and two small arrays
    a call took half its time.)
    """
    c0 = 1 + near[0, 0] + near[0, 1]
    c1 = 1 + near[1, 0] + near[1, 1]
    c2 = 1 + near[2, 0] + near[2, 1]
    n = 0
    for p in range(c0):
        d0 = _axis_vector(pos[i, 0], pos[j, 0], lo[0], hi[0], near[0, 0], near[0, 1], p)
        for q in range(c1):
            d1 = _axis_vector(pos[i, 1], pos[j, 1], lo[1], hi[1], near[1, 0], near[1, 1], q)
            for s in range(c2):
                if p == 0 and q == 0 and s == 0:
                    continue
                d2 = _axis_vector(pos[i, 2], pos[j, 2], lo[2], hi[2], near[2, 0], near[2, 1],
                                  s)
                r2 = d0 * d0 + d1 * d1 + d2 * d2
                if r2 < r2max:
                    out[n, 0] = d0
                    out[n, 1] = d1
                    out[n, 2] = d2
                    n += 1
    return n


@njit(cache=True, inline="always")
def pair_x(disp, q, h, kernel):
    """``(x, r, dW/dr / r, d2W/dr2)`` for the point displacement ``disp[q] = x_i - x_q``."""
    x = (disp[q, 0], disp[q, 1], disp[q, 2])
    r = np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
    return x, r, kernels.dw_over_r(r, h, kernel), kernels.d2w(r, h, kernel)


def point_buffers(ptr, rows):
    """Buffers for :func:`row_points`: room for every neighbour and its images."""
    longest = int(np.max(ptr[1:][rows] - ptr[:-1][rows])) if len(rows) else 0
    # each neighbour, and the particle itself, has at most 26 images (27 points with it)
    size = 27 * (longest + 1)
    return np.empty((size, 3)), np.empty(size), np.empty(size, dtype=np.int64)


@njit(cache=True)
def row_points(pos, vol, i, ptr, col, mirror, lo, hi, radius, disp, pvol, slot):
    """The points of row ``i``: each neighbour ``j`` (``slot`` = its position ``k`` in
    ``col``) and, with ``mirror``, its images in the box faces near ``i`` (same slot: an
    image carries ``T_j``), plus the images of ``i`` itself (slot -1: they carry
    ``T_i`` and so give no weight, but they do enter the moment matrices).
    Fills ``disp`` (``x_i - x_point``) and ``pvol``; returns the number of points.

    A particle on a face is its own image there, at distance 0, so ``disp`` can hold
    zeros: RKPM counts such a point as a second self term (the mirrored cloud has the
    whole cell there); the schemes that divide by ``r`` skip it (it adds nothing to
    their moments)."""
    near = np.zeros((3, 2), dtype=np.bool_)
    use = mirror and near_faces(pos, i, lo, hi, radius, near)
    images = np.empty((26, 3))
    r2max = radius * radius
    n = 0
    for k in range(ptr[i], ptr[i + 1]):
        j = col[k]
        for a in range(3):
            disp[n, a] = pos[i, a] - pos[j, a]
        pvol[n] = vol[j]
        slot[n] = k
        n += 1
        if use:
            for m in range(mirror_vectors(pos, i, j, lo, hi, near, r2max, images)):
                for a in range(3):
                    disp[n, a] = images[m, a]
                pvol[n] = vol[j]
                slot[n] = k
                n += 1
    if use:
        for m in range(mirror_vectors(pos, i, i, lo, hi, near, r2max, images)):
            for a in range(3):
                disp[n, a] = images[m, a]
            pvol[n] = vol[i]
            slot[n] = -1
            n += 1
    return n
