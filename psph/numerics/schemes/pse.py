"""Particle Strength Exchange (PSE; seed eq. 10), with its truncation fixed.

``lap T_i = sum_j w_ij (T_j - T_i)``, ``w_ij = c V_j eta(r_ij)``, with the Gaussian
``eta(r) = 4 / (pi^1.5 h^5) exp(-(r/h)^2)``.

The Gaussian has infinite support, but the neighbour lists stop at ``2h``: there the
truncated kernel keeps only about 80% of its second moment, so the Laplacian would come
out about 20% low and the error would stop falling with dx. psph fixes the truncation
in two steps:

1. The Gaussian is shifted down by its value at the cut-off, ``eta(r) - eta(2h)``, so
   that it reaches zero continuously at ``r = 2h``. A kernel with a jump at the cut-off
   makes the operator depend on floating-point rounding of lattice pairs that sit
   exactly at ``2h`` (h = 1.5 dx puts 30 lattice neighbours there): one of a mirrored
   pair falls inside, the other outside, and linear fields are no longer reproduced
   on the regular lattice (an error of order 1/dx).
2. The shifted kernel is renormalised with one constant ``c``, chosen so that its
   discrete second moment on the regular lattice of spacing ``dx`` is exact in the
   interior: ``sum_j w_ij |x_ij|^2 = 2 d`` with ``d = 3``.

A single constant keeps ``w_ij`` symmetric, so PSE still conserves energy exactly; on
the regular lattice the interior Laplacian becomes exact for quadratic fields.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from psph.numerics.schemes._pairs import mirror_vectors, near_faces


def eta(r, h, radius):
    """The second-order PSE kernel of seed eq. (10), shifted to vanish at ``radius``."""
    return 4.0 / (math.pi**1.5 * h**5) * (np.exp(-((r / h) ** 2)) - math.exp(-((radius / h) ** 2)))


def lattice_normalisation(h: float, dx: float, radius: float) -> float:
    """The constant ``c`` that makes ``sum_j c dx^3 eta |x_j|^2 = 6`` on the lattice."""
    m = int(math.ceil(radius / dx))
    k = np.arange(-m, m + 1)
    gx, gy, gz = np.meshgrid(k, k, k, indexing="ij")
    r2 = (gx**2 + gy**2 + gz**2).ravel() * dx * dx
    inside = (r2 > 0) & (r2 < radius * radius)
    moment = np.sum(dx**3 * eta(np.sqrt(r2[inside]), h, radius) * r2[inside])
    return 6.0 / moment


@njit(cache=True)
def assemble(pos, vol, ptr, col, rows, h, scale, w, cond, mirror, lo, hi):
    """PSE weights over neighbour lists of radius ``2h``; ``scale`` is the constant ``c``.

    With ``mirror``, the box ``[lo, hi]`` reflects: each neighbour also counts through
    its mirror images in the faces near the row
    (:func:`psph.numerics.schemes._pairs.mirror_vectors`), as if the field
    were extended evenly across every face. That is an insulated (zero-flux)
    face, reproduced to the order of the interior scheme, and the weights stay
    symmetric (``V_i w_ij = V_j w_ji``), so energy is still conserved. It needs the
    cell volumes (a face particle carries half its cell: the other half is its image).
    """
    pref = scale * 4.0 / (math.pi**1.5 * h**5)
    inv_h2 = 1.0 / (h * h)
    floor = math.exp(-4.0)
    radius = 2.0 * h
    near = np.zeros((3, 2), dtype=np.bool_)
    images = np.empty((26, 3))
    for n in range(rows.shape[0]):
        i = rows[n]
        use = mirror and near_faces(pos, i, lo, hi, radius, near)
        for k in range(ptr[i], ptr[i + 1]):
            j = col[k]
            dx = pos[i, 0] - pos[j, 0]
            dy = pos[i, 1] - pos[j, 1]
            dz = pos[i, 2] - pos[j, 2]
            e = math.exp(-(dx * dx + dy * dy + dz * dz) * inv_h2) - floor
            if use:
                for m in range(mirror_vectors(pos, i, j, lo, hi, near, radius * radius, images)):
                    r2 = images[m, 0] ** 2 + images[m, 1] ** 2 + images[m, 2] ** 2
                    e += math.exp(-r2 * inv_h2) - floor
            w[k] = pref * vol[j] * e
        cond[i] = 1.0
