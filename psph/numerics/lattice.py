"""Node-centred particle lattices in a box, regular or jittered.

A box ``[lo, hi]`` with spacing ``dx`` holds ``L/dx + 1`` particles per axis, the
outermost ones lying on the faces. Each particle has a *global id*
``gid = ix + nx * (iy + ny * iz)``: a pure function of its lattice index, so it is the
same on any number of ranks. Lattice (gid) order is lexicographic, hence spatial.

Jitter (the seed's "random arrangement") moves every particle that is not on an outer
face by an independent uniform offset in ``[-a dx, a dx)`` per axis (``a = 0.25`` for the
seed's "50% inhomogeneity"). The offsets come from a counter-based hash of
``(seed, gid, axis)``, so a particle gets the same offset whichever rank makes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

_AXES = "xyz"


@dataclass(frozen=True)
class Lattice:
    """A node-centred lattice in the box ``[lo, hi]`` with spacing ``dx``.

    Parameters
    ----------
    lo, hi:
        Box corners, length 3.
    dx:
        Particle spacing; it must divide every side of the box.
    jitter:
        Offset amplitude as a fraction of ``dx`` (0 for the regular lattice, 0.25 for
        the seed's random arrangement). Must be below 0.5 so that a particle stays
        closer to its own lattice node than to any other.
    seed:
        Seed of the jitter hash.
    """

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    dx: float
    jitter: float = 0.0
    seed: int = 12345

    def __post_init__(self):
        if not self.dx > 0:
            raise ValueError(f"dx must be positive, got {self.dx!r}")
        if not 0.0 <= self.jitter < 0.5:
            raise ValueError(f"jitter must lie in [0, 0.5) (a fraction of dx), got {self.jitter!r}")
        for a in range(3):
            length = self.hi[a] - self.lo[a]
            if not length > 0:
                raise ValueError(
                    f"box side {_AXES[a]} has non-positive length: lo={self.lo[a]!r}, hi={self.hi[a]!r}"
                )
            n = length / self.dx
            if n < 1.0 - 1e-9:
                raise ValueError(
                    f"dx = {self.dx!r} is larger than the box side {_AXES[a]} (length "
                    f"{length!r}): a lattice needs at least two particles per axis"
                )
            if abs(n - round(n)) > 1e-9 * max(1.0, n):
                raise ValueError(
                    f"dx = {self.dx!r} does not divide the box side {_AXES[a]} "
                    f"(length {length!r}: {length!r}/{self.dx!r} = {n:.6g}); "
                    f"choose dx = {length!r}/n for a whole number n, e.g. "
                    f"{length / max(1, round(n)):.6g}"
                )

    @property
    def counts(self) -> tuple[int, int, int]:
        """Particles per axis, ``L/dx + 1``."""
        return tuple(int(round((self.hi[a] - self.lo[a]) / self.dx)) + 1 for a in range(3))

    @property
    def size(self) -> int:
        nx, ny, nz = self.counts
        return nx * ny * nz

    @property
    def particle_volume(self) -> float:
        return self.dx**3

    def indices(self, gid) -> np.ndarray:
        """Lattice indices ``(ix, iy, iz)`` of each global id, shape ``(n, 3)``."""
        gid = np.asarray(gid, dtype=np.int64)
        nx, ny, _ = self.counts
        return np.stack([gid % nx, (gid // nx) % ny, gid // (nx * ny)], axis=1)

    def boundary_fractions(self, gid) -> np.ndarray:
        """Per axis, the part of a particle's cell that lies inside the box, ``(n, 3)``.

        1 inside, 1/2 on a face along that axis. A node-centred lattice puts its outer
        particles on the faces, so their cells (``dx`` wide, centred on the node) stick
        out of the box by half.
        """
        index = self.indices(gid)
        counts = np.array(self.counts)
        on = (index == 0) | (index == counts - 1)
        return np.where(on, 0.5, 1.0)

    def cell_volumes(self, gid) -> np.ndarray:
        """The volume of each particle's cell inside the box: ``dx^3`` in the interior,
        ``dx^3/2`` on a face, ``/4`` on an edge, ``/8`` at a corner. They add up to the
        box volume exactly."""
        return self.dx**3 * np.prod(self.boundary_fractions(gid), axis=1)

    def face_areas(self, gid) -> np.ndarray:
        """The area of the box's surface each particle represents (0 inside).

        A face particle stands for ``dx^2`` of its face, reduced by half along each
        other axis on which it also sits on a face, so an edge particle gets
        ``dx^2/2`` on each of its two faces and a corner ``dx^2/4`` on each of three.
        They add up to the box's surface area exactly.
        """
        fractions = self.boundary_fractions(gid)
        on = fractions < 1.0
        area = np.zeros(fractions.shape[0])
        for a in range(3):
            others = np.prod(np.delete(fractions, a, axis=1), axis=1)
            area += np.where(on[:, a], self.dx**2 * others, 0.0)
        return area

    def node(self, axis: int, k):
        """Coordinate of lattice plane ``k`` along ``axis`` (unjittered)."""
        return self.lo[axis] + np.asarray(k) * self.dx

    def generate(self, axis: int = 0, k_begin: int = 0, k_end: int | None = None):
        """Particles of the lattice planes ``k_begin <= k < k_end`` along ``axis``.

        Returns ``(positions (n, 3), gid (n,), on_face (n,))`` in gid order.
        """
        counts = self.counts
        if k_end is None:
            k_end = counts[axis]
        k_begin = max(0, k_begin)
        k_end = min(counts[axis], k_end)
        ranges = [np.arange(c) for c in counts]
        ranges[axis] = np.arange(k_begin, max(k_begin, k_end))
        iz, iy, ix = np.meshgrid(ranges[2], ranges[1], ranges[0], indexing="ij")
        index = np.stack([ix.ravel(), iy.ravel(), iz.ravel()], axis=1)
        nx, ny, nz = counts
        gid = index[:, 0] + nx * (index[:, 1] + ny * index[:, 2])
        gid = gid.astype(np.int64)
        on_face = np.zeros(len(gid), dtype=np.bool_)
        for a in range(3):
            on_face |= (index[:, a] == 0) | (index[:, a] == counts[a] - 1)
        positions = np.empty((len(gid), 3))
        for a in range(3):
            positions[:, a] = self.lo[a] + index[:, a] * self.dx
        if self.jitter > 0.0:
            offsets = _hash_offsets(gid, np.uint64(self.seed), self.jitter * self.dx)
            offsets[on_face] = 0.0
            positions += offsets
        return positions, gid, on_face


@njit(cache=True, inline="always")
def _splitmix64(z):
    z = z + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def _hash_offsets(gid, seed, amplitude):
    """Uniform offsets in [-amplitude, amplitude) per axis, a pure function of (seed, gid)."""
    out = np.empty((gid.shape[0], 3))
    base = _splitmix64(seed)
    for i in range(gid.shape[0]):
        for a in range(3):
            key = base ^ (np.uint64(gid[i]) * np.uint64(3) + np.uint64(a))
            u = (_splitmix64(key) >> np.uint64(11)) * (1.0 / 9007199254740992.0)
            out[i, a] = (2.0 * u - 1.0) * amplitude
    return out


def hash_uniform(gid, seed: int) -> np.ndarray:
    """One uniform number in [-1, 1) per global id, a pure function of ``(seed, gid)``
    (the same on any rank layout)."""
    return _hash_offsets(np.ascontiguousarray(gid, dtype=np.int64), np.uint64(seed), 1.0)[:, 0]


def centre_row(ijk, counts):
    """Local index of the particle at the lattice centre ``counts // 2`` among the lattice
    indices ``ijk`` of a rank's particles, or None if this rank does not hold it."""
    hit = np.flatnonzero((np.asarray(ijk) == np.asarray(counts) // 2).all(axis=1))
    return int(hit[0]) if hit.size else None


def lattice_offsets(radius_over_dx: float) -> np.ndarray:
    """Integer lattice offsets ``o != 0`` with ``|o| < radius/dx`` (the kernel support)."""
    m = int(math.ceil(radius_over_dx))
    k = np.arange(-m, m + 1)
    o = np.stack(np.meshgrid(k, k, k, indexing="ij"), axis=-1).reshape(-1, 3)
    r2 = np.sum(o * o, axis=1)
    keep = (r2 > 0) & (r2 < radius_over_dx**2 * (1 - 1e-12))
    return np.ascontiguousarray(o[keep].astype(np.int32))
