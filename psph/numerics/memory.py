"""How much memory a scene will take, measured before anything is allocated.

:func:`estimate` predicts the peak resident memory of one rank from the particle count
of its slab (owned and ghost) and the neighbours per particle:

    peak = PROCESS_BASE + n_local (PER_PARTICLE + PER_NEIGHBOUR * neighbours)

``PROCESS_BASE`` is a Python process with numpy, numba and mpi4py loaded and the
kernels compiled; the per-particle terms cover the lattice, the neighbour lists, the
assembled weights and the set-up's scratch. ``benchmarks/memory_model.py`` measures the peaks
that runs report (27k to 672k particles, h/dx from 1 to 1.5, 1 and 2 ranks; the
figures are in ``docs/performance.md``) and fits the model. With template rows (the
sheet's default), which store no weights of their own and are never assembled into an
array of every slot's weights (:mod:`psph.numerics.template_rows`), the fit is 0.20 GB, 259 B
and 3.9 B; the coefficients here (:data:`PER_NEIGHBOUR`) lie above every measured
peak (by 1.27 to 1.69 times). Without them (``numerics.template = false``, the
averaged conductances, the Gaussian pulse) every slot keeps its weight and the
assembly's scratch: :data:`PER_NEIGHBOUR_STORED`, fitted before the template rows
gave up their weights (0.16 GB, 864 B and 25.5 B, measured peaks 1.02 to 1.48 times
below). The estimate is for refusing what cannot fit, so it errs on the large side.

:func:`refuse_if_too_large` compares the sum over the ranks of one node with the
node's memory and refuses the scene, on every rank, before the set-up allocates; the
scene key ``parallel.check_memory = false`` skips the check.
"""

from __future__ import annotations

import math
import os

import numpy as np

from psph.errors import SetupError
from psph.numerics.kernels import SUPPORT_FACTOR

PROCESS_BASE = 0.25e9
PER_PARTICLE = 400.0
PER_NEIGHBOUR = 8.0
"""Bytes a neighbour with template rows: the 4 B column, the weights of the rows near
faces and removed material, the assembly's chunks."""
PER_NEIGHBOUR_STORED = 40.0
"""Bytes a neighbour when every row stores its weights."""


def neighbours(h_over_dx: float) -> float:
    """Neighbours of a bulk lattice particle: the lattice points inside ``2h``."""
    return 4.0 / 3.0 * math.pi * (SUPPORT_FACTOR * h_over_dx) ** 3


def slab_particles(lattice, ranks: int, axis: int, h_over_dx: float, per_plane=None) -> int:
    """The most particles (owned and ghost) one of ``ranks`` slabs along ``axis`` holds;
    ``per_plane``: the particles in each lattice plane along ``axis`` (a part; None: the
    full lattice)."""
    counts = lattice.counts
    planes = counts[axis]
    ghost = math.ceil(SUPPORT_FACTOR * h_over_dx) if ranks > 1 else 0
    if per_plane is None:
        own = -(-planes // ranks)
        return lattice.size // planes * min(planes, own + 2 * ghost)
    total = np.concatenate([[0], np.cumsum(per_plane)])
    begin = [(r * planes) // ranks for r in range(ranks)] + [planes]
    return int(max(total[min(planes, begin[r + 1] + ghost)] - total[max(0, begin[r] - ghost)]
                   for r in range(ranks)))


def per_neighbour(numerics) -> float:
    """:data:`PER_NEIGHBOUR` where the bulk rows are template rows (``numerics.template``
    without the averaged conductances, whose rows all keep their own weights), else
    :data:`PER_NEIGHBOUR_STORED`."""
    from psph.numerics.coupling import resolve

    template = getattr(numerics, "template", False)
    if template and resolve(getattr(numerics, "coupling", "rows"), numerics) != "average":
        return PER_NEIGHBOUR
    return PER_NEIGHBOUR_STORED


def estimate(lattice, numerics, ranks: int, axis: int, per_plane=None) -> float:
    """Predicted peak resident memory of the busiest rank, in bytes."""
    n_local = slab_particles(lattice, ranks, axis, numerics.h_over_dx, per_plane)
    return PROCESS_BASE + n_local * (PER_PARTICLE
                                     + per_neighbour(numerics) * neighbours(numerics.h_over_dx))


def machine_memory() -> float:
    """This node's memory in bytes: the smaller of the physical memory and a cgroup
    limit, if one is set."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            text = f.read().strip()
        if text != "max":
            total = min(total, int(text))
    except (OSError, ValueError):
        pass
    return float(total)


def refuse_if_too_large(lattice, numerics, comm, axis: int = 0, dx_key="domain.dx",
                        per_plane=None) -> None:
    """Raise :class:`SetupError` on every rank if the ranks of one node would need more
    memory than the node has (collective)."""
    per_rank = estimate(lattice, numerics, comm.size, axis, per_plane)
    particles = lattice.size if per_plane is None else int(np.sum(per_plane))
    per_node = per_rank * comm.ranks_per_node()
    limit = comm.min(machine_memory())
    if per_node > limit:
        raise SetupError(
            f"this scene needs about {per_node / 1e9:.1f} GB on one node "
            f"({particles:,} particles, about {neighbours(numerics.h_over_dx):.0f} "
            f"neighbours each, {comm.size} rank(s); {per_rank / 1e9:.2f} GB on the busiest "
            f"rank), more than the node's {limit / 1e9:.1f} GB; use a coarser {dx_key}, a "
            f"smaller numerics.h_over_dx or more nodes, or set parallel.check_memory = "
            f"false to run anyway"
        )
