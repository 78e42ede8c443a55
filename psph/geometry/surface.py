"""The boundary of a node mask, and the surface each boundary node stands for.

A *boundary node* is a node of the mask with a 6-neighbour outside it (or outside the
lattice). The area and the outward normal of the part's surface are sampled from its
triangles: each triangle is halved across its longest side until no side exceeds
``dx/2``, and each piece's centroid gives its area, with the triangle's normal, to the
nearest boundary node (ties to the smaller gid). The areas
add up to the surface's area, except what finds no boundary node within two lattice
steps (features thinner than the lattice), which is reported. Everything here reads the
whole mask, so every rank finds the same values, on any number of ranks.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SUBDIVISION = 0.5
"""Longest side of a sampled sub-triangle, in lattice spacings."""


@njit(cache=True, inline="always")
def _present(mask, nx, ny, nz, a, b, c):
    if a < 0 or b < 0 or c < 0 or a >= nx or b >= ny or c >= nz:
        return False
    return mask[a + nx * (b + ny * c)]


@njit(cache=True, inline="always")
def _node(g, nx, ny):
    return g % nx, (g // nx) % ny, g // (nx * ny)


@njit(cache=True)
def _misses(mask, nx, ny, nz, a, b, c, offsets):
    """Whether the support ``offsets`` of node ``(a, b, c)`` misses a node of the mask."""
    for q in range(offsets.shape[0]):
        if not _present(mask, nx, ny, nz, a + offsets[q, 0], b + offsets[q, 1], c + offsets[q, 2]):
            return True
    return False


def boundary_nodes(mask, nx, ny, nz) -> np.ndarray:
    """Sorted gids of the mask's nodes that have a 6-neighbour outside it."""
    return np.flatnonzero(depth_layers(mask, nx, ny, nz, 1) == 1)


@njit(cache=True)
def cut_supports(ijk, mask, nx, ny, nz, offsets):
    """True for each node ``ijk`` whose support (the lattice ``offsets``) misses a node."""
    out = np.zeros(ijk.shape[0], dtype=np.bool_)
    for i in range(ijk.shape[0]):
        out[i] = _misses(mask, nx, ny, nz, ijk[i, 0], ijk[i, 1], ijk[i, 2], offsets)
    return out


@njit(cache=True)
def first_full_support(mask, nx, ny, nz, offsets):
    """The smallest gid of the mask whose whole support lies in the mask, or -1."""
    for g in range(mask.shape[0]):
        if mask[g]:
            a, b, c = _node(g, nx, ny)
            if not _misses(mask, nx, ny, nz, a, b, c, offsets):
                return g
    return -1


@njit(cache=True)
def depth_layers(mask, nx, ny, nz, layers):
    """Per node: 1 on the boundary, 2 one 6-step further in, ... up to ``layers``; 0
    deeper or outside."""
    depth = np.zeros(mask.shape[0], dtype=np.int8)
    for k in range(1, layers + 1):
        for g in range(mask.shape[0]):
            if not mask[g] or depth[g] != 0:
                continue
            a, b, c = _node(g, nx, ny)
            hit = False
            for d in range(6):
                aa = a + (d == 0) - (d == 1)
                bb = b + (d == 2) - (d == 3)
                cc = c + (d == 4) - (d == 5)
                if not _present(mask, nx, ny, nz, aa, bb, cc):
                    hit = k == 1
                elif 0 < depth[aa + nx * (bb + ny * cc)] < k:
                    hit = True
                if hit:
                    break
            if hit:
                depth[g] = k
    return depth


@njit(cache=True)
def _split(corners, spacing, fill, points, weights, triangle):
    """Halve every triangle across its longest side until no side exceeds ``spacing``;
    the pieces' centroids and areas are the samples (about one per ``spacing^2 / 4``,
    whatever the triangle's shape). With ``fill`` false only counts them."""
    n = 0
    limit = spacing * spacing
    stack = np.empty((64, 9))
    for t in range(corners.shape[0]):
        for v in range(3):
            for q in range(3):
                stack[0, 3 * v + q] = corners[t, v, q]
        top = 1
        while top > 0:
            top -= 1
            p = stack[top]
            longest = -1.0
            k = 0
            for e in range(3):
                f = (e + 1) % 3
                d = ((p[3 * f] - p[3 * e]) ** 2 + (p[3 * f + 1] - p[3 * e + 1]) ** 2
                     + (p[3 * f + 2] - p[3 * e + 2]) ** 2)
                if d > longest:
                    longest = d
                    k = e
            if longest <= limit or top >= 62:
                if fill:
                    for q in range(3):
                        points[n, q] = (p[q] + p[3 + q] + p[6 + q]) / 3.0
                    u0, u1, u2 = p[3] - p[0], p[4] - p[1], p[5] - p[2]
                    v0, v1, v2 = p[6] - p[0], p[7] - p[1], p[8] - p[2]
                    cx = u1 * v2 - u2 * v1
                    cy = u2 * v0 - u0 * v2
                    cz = u0 * v1 - u1 * v0
                    weights[n] = 0.5 * math.sqrt(cx * cx + cy * cy + cz * cz)
                    triangle[n] = t
                n += 1
                continue
            a = 3 * k
            b = 3 * ((k + 1) % 3)
            c = 3 * ((k + 2) % 3)
            old = p.copy()
            for q in range(3):  # (a, m, c) stays at top, (m, b, c) goes above it
                m = 0.5 * (old[a + q] + old[b + q])
                stack[top, q] = old[a + q]
                stack[top, 3 + q] = m
                stack[top, 6 + q] = old[c + q]
                stack[top + 1, q] = m
                stack[top + 1, 3 + q] = old[b + q]
                stack[top + 1, 6 + q] = old[c + q]
            top += 2
    return n


@njit(cache=True)
def _split_counts(corners, spacing):
    """The number of samples of each triangle."""
    out = np.empty(corners.shape[0], dtype=np.int64)
    points, weights, triangle = np.empty((0, 3)), np.empty(0), np.empty(0, dtype=np.int64)
    for t in range(corners.shape[0]):
        out[t] = _split(corners[t:t + 1], spacing, False, points, weights, triangle)
    return out


@njit(cache=True)
def _assign(points, weights, normals, lo, dx, mask, nx, ny, nz, slot, area, normal):
    """Give every sample's weight (and weighted normal) to its nearest boundary node
    within two lattice steps; returns the weight that found none."""
    lost = 0.0
    for s in range(points.shape[0]):
        best = -1
        best_d = np.inf
        ca = int(round((points[s, 0] - lo[0]) / dx))
        cb = int(round((points[s, 1] - lo[1]) / dx))
        cc = int(round((points[s, 2] - lo[2]) / dx))
        for c in range(cc - 2, cc + 3):
            for b in range(cb - 2, cb + 3):
                for a in range(ca - 2, ca + 3):
                    if not _present(mask, nx, ny, nz, a, b, c):
                        continue
                    k = slot[a + nx * (b + ny * c)]
                    if k < 0:
                        continue
                    d = ((lo[0] + a * dx - points[s, 0]) ** 2
                         + (lo[1] + b * dx - points[s, 1]) ** 2
                         + (lo[2] + c * dx - points[s, 2]) ** 2)
                    if d < best_d:  # gid order: ties go to the smaller gid
                        best_d = d
                        best = k
        if best < 0:
            lost += weights[s]
            continue
        area[best] += weights[s]
        for q in range(3):
            normal[best, q] += weights[s] * normals[s, q]
    return lost


CHUNK = 1_000_000
"""About the most surface samples held at once (a chunk holds whole triangles)."""


def boundary_surface(corners, lattice, mask, select=None):
    """``(gid, area, normal, lost)`` of the boundary nodes: the sorted gids, the area
    (m^2) and unit outward normal of the surface each stands for, and the area that
    found no boundary node. ``corners``: outward triangles ``(m, 3, 3)``; ``select(points,
    normals, triangles) -> (keep, sign)``, if given, keeps the samples on the part's
    surface and orients their normals (a union or difference of primitives)."""
    nx, ny, nz = lattice.counts
    gid = boundary_nodes(mask, nx, ny, nz)
    slot = np.full(mask.shape[0], -1, dtype=np.int32)
    slot[gid] = np.arange(gid.size, dtype=np.int32)
    corners = np.ascontiguousarray(corners, dtype=np.float64)
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    unit = cross / np.maximum(np.linalg.norm(cross, axis=1), 1e-300)[:, None]
    spacing = SUBDIVISION * lattice.dx
    area = np.zeros(gid.size)
    normal = np.zeros((gid.size, 3))
    lo = np.asarray(lattice.lo, dtype=np.float64)
    lost = 0.0
    counts = _split_counts(corners, spacing)
    chunk = (np.cumsum(counts) - counts) // CHUNK
    starts = np.r_[0, np.flatnonzero(np.diff(chunk)) + 1, corners.shape[0]]
    for begin, stop in zip(starts[:-1], starts[1:]):
        part = corners[begin:stop]
        n = int(counts[begin:stop].sum())
        points, weights = np.empty((n, 3)), np.empty(n)
        triangle = np.empty(n, dtype=np.int64)
        _split(part, spacing, True, points, weights, triangle)
        normals = unit[begin + triangle]
        if select is not None:
            keep, sign = select(points, normals, begin + triangle)
            points, weights = points[keep], weights[keep]
            normals = normals[keep] * sign[keep, None]
        lost += _assign(points, weights, np.ascontiguousarray(normals), lo, lattice.dx, mask,
                        nx, ny, nz, slot, area, normal)
    norm = np.linalg.norm(normal, axis=1)
    normal = np.where(norm[:, None] > 0, normal / np.maximum(norm, 1e-300)[:, None], 0.0)
    return gid, area, normal, float(lost)
