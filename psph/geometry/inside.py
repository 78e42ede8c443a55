"""Which nodes of a lattice lie inside a closed triangle surface: ray crossings along
every lattice column (x, y), upward.

Each column's ray is tested against the triangles whose projection on the x-y plane
covers it. Every edge function is evaluated with the edge's endpoints in one canonical
order, so the two triangles that share an edge see exactly opposite values and a ray
through the edge is counted by exactly one of them: the test is watertight without
random jitter. A ray exactly through an edge or vertex (a mesh aligned with the lattice)
is moved by a tiny fixed offset; the eight offsets (45 degrees apart) are each
watertight, and a node is inside if it is inside for any of them, so nodes *on* the
surface (the faces, edges and corners of an aligned box, an apex) are kept, as on the
box lattice. Along a ray, crossings of
faces that point down enter the part and those that point up leave it; a node is
inside where that winding number is positive (the nonzero rule), within ``TOLERANCE``
of a crossing included.
"""

from __future__ import annotations

import numpy as np
from numba import njit

OFFSETS = 1e-8 * np.stack([np.cos(0.1 + np.arange(8) * np.pi / 4),
                           np.sin(0.1 + np.arange(8) * np.pi / 4)], axis=1)
"""The rays' offsets from the column, in lattice spacings: eight directions 45 degrees
apart, none along an axis, so every convex vertical edge's wedge holds one."""

TOLERANCE = 1e-6
"""A node within this many lattice spacings of a crossing counts as on the surface
(far above the offsets, so a ray beside an apex still reaches the apex's node)."""


@njit(cache=True, inline="always")
def _edge(au, av, bu, bv, pu, pv):
    """``orient(a, b, p)``, computed with ``a``, ``b`` in lexicographic order."""
    if au < bu or (au == bu and av < bv):
        return (bu - au) * (pv - av) - (bv - av) * (pu - au)
    return -((au - bu) * (pv - bv) - (av - bv) * (pu - bu))


@njit(cache=True)
def _crossings(uv, z, nx, ny, offsets, fill, col, pert, zc, sign):
    """Crossings of every column ray with every triangle (``uv``: ``(m, 3, 2)`` corners
    in lattice units, ``z``: ``(m, 3)``). With ``fill`` false only counts them."""
    count = 0
    for t in range(uv.shape[0]):
        u0, v0 = uv[t, 0, 0], uv[t, 0, 1]
        u1, v1 = uv[t, 1, 0], uv[t, 1, 1]
        u2, v2 = uv[t, 2, 0], uv[t, 2, 1]
        if _edge(u0, v0, u1, v1, u2, v2) == 0.0:
            continue  # a vertical triangle: no ray crosses it
        i0 = max(0, int(np.ceil(min(u0, u1, u2) - 1e-6)))
        i1 = min(nx - 1, int(np.floor(max(u0, u1, u2) + 1e-6)))
        j0 = max(0, int(np.ceil(min(v0, v1, v2) - 1e-6)))
        j1 = min(ny - 1, int(np.floor(max(v0, v1, v2) + 1e-6)))
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                for k in range(offsets.shape[0]):
                    pu = i + offsets[k, 0]
                    pv = j + offsets[k, 1]
                    w0 = _edge(u1, v1, u2, v2, pu, pv)
                    w1 = _edge(u2, v2, u0, v0, pu, pv)
                    w2 = _edge(u0, v0, u1, v1, pu, pv)
                    # inside: the three of one sign (its edges' own values, so a ray through
                    # a shared edge is counted by exactly one of its two triangles)
                    if w0 > 0.0 and w1 > 0.0 and w2 > 0.0:
                        s = 1.0  # counter-clockwise seen from above: the face points up
                    elif w0 < 0.0 and w1 < 0.0 and w2 < 0.0:
                        s = -1.0
                    else:
                        continue
                    if fill:
                        col[count] = i + nx * j
                        pert[count] = k
                        zc[count] = (w0 * z[t, 0] + w1 * z[t, 1] + w2 * z[t, 2]) / (w0 + w1 + w2)
                        sign[count] = -s  # +1: a face pointing down, the ray enters
                    count += 1
    return count


@njit(cache=True)
def _fill(col, pert, zc, sign, nx, ny, nz, lo_z, dx, tolerance, mask):
    """Mark the nodes where the winding number is positive; returns the number of rays
    whose crossings do not pair up (an open or self-intersecting surface), and of the
    stretches where two shells overlap (winding number 2)."""
    bad = 0
    deep = 0
    m = 0
    plane = nx * ny
    while m < col.shape[0]:
        e = m
        while e < col.shape[0] and col[e] == col[m] and pert[e] == pert[m]:
            e += 1
        winding = 0
        start = 0.0
        double = 0.0
        for q in range(m, e):
            before = winding
            winding += sign[q]
            if winding == 2 and before == 1:
                double = zc[q]
            elif winding == 1 and before == 2 and zc[q] - double > tolerance * dx:
                deep += 1  # longer than round-off: not two shells that touch
            if before <= 0 < winding:
                start = zc[q]
            elif winding <= 0 < before:
                k0 = max(0, int(np.ceil((start - lo_z) / dx - tolerance)))
                k1 = min(nz - 1, int(np.floor((zc[q] - lo_z) / dx + tolerance)))
                for k in range(k0, k1 + 1):
                    mask[col[m] + plane * k] = True
        if winding != 0:
            bad += 1
        m = e
    return bad, deep


def node_mask(corners, lattice) -> tuple[np.ndarray, int]:
    """``(mask, bad, overlaps)``: a bool per lattice node in gid order, true inside the
    closed surface whose triangles have the corners ``corners`` ``(m, 3, 3)`` (m), the
    number of rays whose crossings did not pair up (0 for a valid surface), and of the
    stretches of rays inside two shells at once (0 unless shells overlap)."""
    lo = np.asarray(lattice.lo, dtype=np.float64)
    nx, ny, nz = lattice.counts
    uv = np.ascontiguousarray((corners[:, :, :2] - lo[:2]) / lattice.dx)
    z = np.ascontiguousarray(corners[:, :, 2])
    empty_i, empty_f = np.zeros(0, np.int64), np.zeros(0)
    n = _crossings(uv, z, nx, ny, OFFSETS, False, empty_i, empty_i, empty_f, empty_i)
    col, pert, sign = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    zc = np.empty(n)
    _crossings(uv, z, nx, ny, OFFSETS, True, col, pert, zc, sign)
    order = np.lexsort((sign, zc, pert, col))  # at one z, leaving before entering
    mask = np.zeros(nx * ny * nz, dtype=np.bool_)
    bad, deep = _fill(col[order], pert[order], zc[order], sign[order], nx, ny, nz, lo[2],
                lattice.dx, TOLERANCE, mask)
    return mask, int(bad), int(deep)
