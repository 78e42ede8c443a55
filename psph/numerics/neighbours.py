"""The neighbour search: CSR neighbour lists of the nodes of a lattice, regular or
jittered (:func:`build_neighbor_list`), found among each node's lattice neighbours.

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

    @property
    def nbytes(self) -> int:
        return self.ptr.nbytes + self.col.nbytes

    def row(self, i: int) -> np.ndarray:
        return self.col[self.ptr[i] : self.ptr[i + 1]]


def build_neighbor_list(positions, n_rows, radius, gid, lattice) -> NeighborList:
    """Neighbour lists of the first ``n_rows`` particles among all ``positions``, for
    particles that are nodes of ``lattice`` (``gid`` their node numbers, in any order;
    positions moved by at most its jitter): the candidates of a row are its lattice
    neighbours within the radius (plus the jitter's reach), looked up in a grid of the
    local nodes in gid order, so the columns come sorted by gid with no sort."""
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
    """The pair test on each row's lattice candidates (already in gid order), the lists
    written one after the other into ``col``, their ends into ``ptr[1:]``."""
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
