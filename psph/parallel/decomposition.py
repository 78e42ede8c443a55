"""Slab decomposition along one axis, and the distribution of a lattice over ranks.

The lattice planes along the slab axis are split into ``size`` contiguous ranges, as
evenly as possible. The cut between two ranks lies half-way between two planes, and a
particle belongs to the rank whose slab contains its **position**. Jitter is below
``dx/2``, so no particle crosses a cut, and the owned set of every particle is the same
whatever the number of ranks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from psph.numerics.particles import Particles
from psph.parallel.halo import Halo

_AXES = "xyz"


@dataclass(frozen=True)
class SlabDecomposition:
    """Slabs ``[lower[r], upper[r])`` along ``axis``; the outer bounds are infinite."""

    axis: int
    lower: np.ndarray
    upper: np.ndarray
    plane_begin: np.ndarray  # first lattice plane of each rank
    plane_end: np.ndarray  # one past the last

    @property
    def size(self) -> int:
        return self.lower.shape[0]

    @classmethod
    def for_lattice(cls, lattice, size: int, axis: int = 0) -> "SlabDecomposition":
        if axis not in (0, 1, 2):
            raise ValueError(f"slab axis must be 0, 1 or 2 (x, y, z), got {axis!r}")
        planes = lattice.counts[axis]
        if size > planes:
            raise ValueError(
                f"cannot split {planes} lattice planes along {_AXES[axis]} among {size} ranks; "
                f"use at most {planes} ranks or another slab axis"
            )
        begin = np.array([(r * planes) // size for r in range(size)], dtype=np.int64)
        end = np.append(begin[1:], planes)
        cuts = lattice.node(axis, begin[1:]) - 0.5 * lattice.dx
        lower = np.concatenate([[-np.inf], cuts])
        upper = np.concatenate([cuts, [np.inf]])
        return cls(axis, lower, upper, begin, end)

    def owner(self, coordinate) -> np.ndarray:
        """Rank owning each coordinate along the slab axis."""
        return np.searchsorted(self.lower[1:], coordinate, side="right")

    def peers(self, rank: int, width: float) -> list[int]:
        """Ranks whose slabs widened by ``width`` overlap the slab of ``rank`` (symmetric)."""
        lo = self.lower - width
        hi = self.upper + width
        return [
            r
            for r in range(self.size)
            if r != rank and lo[r] < self.upper[rank] and hi[r] > self.lower[rank]
        ]


VOLUMES = ("full", "cell")


def distribute_lattice(lattice, comm, axis: int = 0, ghost_width: float = 0.0, volumes="full",
                       keep=None):
    """This rank's particles of ``lattice``: owned by position, plus ghosts.

    Ghosts are every other rank's particles within ``ghost_width`` of this rank's slab
    along the slab axis, received through the halo. ``volumes`` is ``"full"`` (every
    particle ``dx^3``) or ``"cell"`` (the part of its cell inside the box, see
    :meth:`psph.numerics.lattice.Lattice.cell_volumes`). ``keep`` (a bool per lattice node, in gid
    order) keeps only those nodes: a part inside its bounding lattice. Returns
    ``(particles, halo, decomposition)``.
    """
    if volumes not in VOLUMES:
        raise ValueError(f"unknown volumes {volumes!r}; choose one of {', '.join(VOLUMES)}")
    decomposition = SlabDecomposition.for_lattice(lattice, comm.size, axis)
    k0 = int(decomposition.plane_begin[comm.rank])
    k1 = int(decomposition.plane_end[comm.rank])
    # one extra plane each side: jittered particles are owned by position, not by plane
    positions, gid, on_face = lattice.generate(axis, k0 - 1, k1 + 1)
    mine = decomposition.owner(positions[:, axis]) == comm.rank
    if keep is not None:
        mine &= keep[gid]
    positions, gid, on_face = positions[mine], gid[mine], on_face[mine]
    halo = Halo.build(comm, decomposition, positions, ghost_width)
    if volumes == "cell":
        volume = lattice.cell_volumes(gid)
    else:
        volume = np.full(positions.shape[0], lattice.particle_volume)
    particles = Particles(
        positions=np.concatenate([positions, halo.ghosts_of(positions)]),
        gid=np.concatenate([gid, halo.ghosts_of(gid)]),
        volume=np.concatenate([volume, halo.ghosts_of(volume)]),
        on_face=np.concatenate([on_face, halo.ghosts_of(on_face)]),
        n_owned=positions.shape[0],
    )
    return particles, halo, decomposition
