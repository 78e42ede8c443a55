"""Neighbour search giving CSR neighbour lists: cell-linked for any cloud
(:func:`build_neighbor_list`), and over the lattice's own neighbours for the nodes of a
lattice (:func:`build_lattice_neighbor_list`, the same lists, faster).

Rows are the first ``n_rows`` particles (a rank's owned particles); columns run over
every local particle, owned and ghost. A pair ``(i, j)``, ``j != i``, is a neighbour
pair when ``r_ij < radius (1 - PAIR_MARGIN)``, with ``r_ij^2`` computed as
``dx*dx + dy*dy + dz*dz`` from the coordinate differences. Pairs at the support radius
are left out, also those that rounding puts a few ulps inside it: both kernels and
their first derivatives vanish there, so no scheme loses anything, and every bulk row
of a lattice has the same neighbour pattern wherever it lies (which
:meth:`psph.numerics.operator.LaplacianOperator.use_template` relies on).

Within a row the columns are sorted by global id. Every sum over a row therefore runs
in the same order on any number of ranks, which makes the assembled weights, and the
results, bitwise independent of the rank count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


CELL_MARGIN = 1e-6
"""Relative margin by which a search cell is wider than the radius."""

PAIR_MARGIN = 1e-9
"""Relative margin inside the radius below which a pair counts (lattice pairs at the
radius come out of the coordinate arithmetic up to ~1e-14 either side of it)."""


@dataclass(frozen=True)
class NeighborList:
    """CSR neighbour lists: row ``i``'s neighbours are ``col[ptr[i]:ptr[i+1]]``."""

    ptr: np.ndarray  # int64, n_rows + 1
    col: np.ndarray  # int32, local particle indices (owned and ghost)
    radius: float

    @property
    def n_rows(self) -> int:
        return self.ptr.shape[0] - 1

    @property
    def nnz(self) -> int:
        return int(self.ptr[-1])

    def row(self, i: int) -> np.ndarray:
        return self.col[self.ptr[i] : self.ptr[i + 1]]


def build_neighbor_list(positions, n_rows, radius, gid=None) -> NeighborList:
    """Neighbour lists of the first ``n_rows`` particles among all ``positions``.

    ``gid`` (defaults to the local index) fixes the order of the columns in a row.
    """
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    if gid is None:
        gid = np.arange(positions.shape[0], dtype=np.int64)
    if positions.shape[0] == 0:
        return NeighborList(np.zeros(n_rows + 1, np.int64), np.zeros(0, np.int32), radius)
    lo = positions.min(axis=0)
    hi = positions.max(axis=0)
    # Cells a little wider than the radius: a pair just inside the radius must never land
    # two cells apart through the rounding of (p - lo) / cell, or the pair would be
    # found or missed depending on lo, i.e. on the rank layout.
    cell = radius * (1.0 + CELL_MARGIN)
    ncell = np.maximum(1, np.floor((hi - lo) / cell).astype(np.int64) + 1)
    cell_start, cell_members = _bin(positions, lo, cell, ncell)
    gid = np.ascontiguousarray(gid, dtype=np.int64)
    ptr = np.zeros(n_rows + 1, dtype=np.int64)
    col = np.empty(0, dtype=np.int32)
    args = (positions, n_rows, lo, cell, radius, ncell, cell_start, cell_members, ptr)
    _scan(*args, col, gid, False)
    np.cumsum(ptr, out=ptr)
    col = np.empty(ptr[-1], dtype=np.int32)
    _scan(*args, col, gid, True)
    return NeighborList(ptr, col, float(radius))


def build_lattice_neighbor_list(positions, n_rows, radius, gid, lattice) -> NeighborList:
    """The lists of :func:`build_neighbor_list`, the same pairs in the same order, for
    particles that are nodes of ``lattice`` (``gid`` its node numbers; positions moved
    by at most its jitter): the candidates of a row are its lattice neighbours within
    the radius (plus the jitter's reach), looked up in a grid of the local nodes, in gid
    order, so no cells, no sort, and about a fifth of the distance tests."""
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    gid = np.ascontiguousarray(gid, dtype=np.int64)
    if positions.shape[0] == 0:
        return NeighborList(np.zeros(n_rows + 1, np.int64), np.zeros(0, np.int32), radius)
    nx, ny, _ = lattice.counts
    ijk = np.stack([gid % nx, (gid // nx) % ny, gid // (nx * ny)], axis=1)
    first = ijk.min(axis=0)
    shape = ijk.max(axis=0) - first + 1
    grid = np.full(int(np.prod(shape)), -1, dtype=np.int64)
    local = ijk - first
    grid[local[:, 0] + shape[0] * (local[:, 1] + shape[1] * local[:, 2])] = np.arange(
        positions.shape[0])
    reach = radius / lattice.dx + 2.0 * math.sqrt(3.0) * lattice.jitter + 1e-6
    span = int(math.ceil(reach))
    d = np.arange(-span, span + 1)
    offsets = np.stack(np.meshgrid(d, d, d, indexing="ij"), axis=-1).reshape(-1, 3)
    offsets = offsets[(offsets**2).sum(axis=1) < reach * reach]
    offsets = offsets[np.argsort(offsets[:, 0] + nx * (offsets[:, 1] + ny * offsets[:, 2]))]
    offsets = np.ascontiguousarray(offsets)
    ptr = np.zeros(n_rows + 1, dtype=np.int64)
    # one pass, into room for every candidate: the pages past the lists are never
    # touched (so never resident), and the array shrinks in place to the lists
    col = np.empty(n_rows * offsets.shape[0], dtype=np.int32)
    _scan_lattice(positions, n_rows, radius, local, np.asarray(shape, np.int64), grid, offsets,
                  ptr, col)
    col.resize(int(ptr[-1]), refcheck=False)
    return NeighborList(ptr, col, float(radius))


@njit(cache=True)
def _scan_lattice(positions, n_rows, radius, local, shape, grid, offsets, ptr, col):
    """:func:`_scan`'s test on each row's lattice candidates (already in gid order), the
    lists written one after the other into ``col``, their ends into ``ptr[1:]``."""
    r2max = (radius * (1.0 - PAIR_MARGIN)) ** 2
    k = 0
    for i in range(n_rows):
        px = positions[i, 0]
        py = positions[i, 1]
        pz = positions[i, 2]
        for o in range(offsets.shape[0]):
            a = local[i, 0] + offsets[o, 0]
            b = local[i, 1] + offsets[o, 1]
            c = local[i, 2] + offsets[o, 2]
            if a < 0 or b < 0 or c < 0 or a >= shape[0] or b >= shape[1] or c >= shape[2]:
                continue
            j = grid[a + shape[0] * (b + shape[1] * c)]
            if j < 0 or j == i:
                continue
            dx = positions[j, 0] - px
            dy = positions[j, 1] - py
            dz = positions[j, 2] - pz
            if dx * dx + dy * dy + dz * dz < r2max:
                col[k] = j
                k += 1
        ptr[i + 1] = k


@njit(cache=True, inline="always")
def _cell_of(p, lo, inv, ncell):
    cx = min(int((p[0] - lo[0]) * inv), ncell[0] - 1)
    cy = min(int((p[1] - lo[1]) * inv), ncell[1] - 1)
    cz = min(int((p[2] - lo[2]) * inv), ncell[2] - 1)
    return cx, cy, cz


@njit(cache=True)
def _bin(positions, lo, cell, ncell):
    """Counting sort of the particles into cells (x fastest); members keep index order."""
    n = positions.shape[0]
    inv = 1.0 / cell
    total = ncell[0] * ncell[1] * ncell[2]
    cell_of = np.empty(n, dtype=np.int64)
    cell_start = np.zeros(total + 1, dtype=np.int64)
    for i in range(n):
        cx, cy, cz = _cell_of(positions[i], lo, inv, ncell)
        c = cx + ncell[0] * (cy + ncell[1] * cz)
        cell_of[i] = c
        cell_start[c + 1] += 1
    for c in range(total):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cell_of[i]
        members[fill[c]] = i
        fill[c] += 1
    return cell_start, members


@njit(cache=True)
def _scan(positions, n_rows, lo, cell, radius, ncell, cell_start, members, ptr, col, gid, fill):
    """Visit every pair within ``radius (1 - PAIR_MARGIN)``: count them into ``ptr[i + 1]``
    (``fill`` false), or write them into ``col`` from ``ptr[i]`` on and sort each row by
    gid (``fill`` true)."""
    inv = 1.0 / cell
    r2max = (radius * (1.0 - PAIR_MARGIN)) ** 2
    for i in range(n_rows):
        px = positions[i, 0]
        py = positions[i, 1]
        pz = positions[i, 2]
        cx, cy, cz = _cell_of(positions[i], lo, inv, ncell)
        k = ptr[i] if fill else 0
        for z in range(max(cz - 1, 0), min(cz + 2, ncell[2])):
            for y in range(max(cy - 1, 0), min(cy + 2, ncell[1])):
                base = ncell[0] * (y + ncell[1] * z)
                for c in range(base + max(cx - 1, 0), base + min(cx + 2, ncell[0])):
                    for m in range(cell_start[c], cell_start[c + 1]):
                        j = members[m]
                        dx = positions[j, 0] - px
                        dy = positions[j, 1] - py
                        dz = positions[j, 2] - pz
                        if dx * dx + dy * dy + dz * dz < r2max and j != i:
                            if fill:
                                col[k] = j
                            k += 1
        if not fill:
            ptr[i + 1] = k
            continue
        # insertion sort by gid: rows arrive partly sorted (cells and members in lattice order)
        start = ptr[i]
        for a in range(start + 1, k):
            v = col[a]
            key = gid[v]
            b = a - 1
            while b >= start and gid[col[b]] > key:
                col[b + 1] = col[b]
                b -= 1
            col[b + 1] = v
