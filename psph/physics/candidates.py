"""The seed's four-step removal update: which particles become surface particles when
their neighbours melt.

The removal update runs after every time step, in the seed's order:

1. a particle with ``T >= T_m`` is marked molten;
2. the neighbours of every molten particle are flagged as candidates;
3. a candidate that is neither molten nor already a surface particle (WALL or
   SURFACE) becomes SURFACE;
4. the molten particles are deleted (REMOVED).

"Neighbour" in step 2 is a scene choice (``effects.removal.candidates``):
``"nearest"`` (the default) takes the 26 nearest lattice neighbours, the particles
whose lattice indices differ by at most one along every axis; ``"support"`` takes the
whole kernel support (every particle within ``2h``). Either way, every row that had
a molten particle in its support is re-assembled over its live neighbours
(:meth:`psph.numerics.operator.LaplacianOperator.rebuild_rows`), so no weight reads a
removed particle.
"""

from __future__ import annotations

from numba import njit

from psph.geometry.labels import INTERIOR, REMOVED, SURFACE


@njit(cache=True)
def mark_candidates(ptr, end, col, rows, molten, label, ijk, nearest, affected):
    """Steps 2 and 3 over the owned ``rows`` (those that can see a molten particle).

    ``molten`` (uint8, owned and ghost, halo-current) marks this step's molten
    particles. Every live, non-molten owned row with a molten neighbour is flagged in
    ``affected``; it becomes SURFACE if it is a candidate (a nearest lattice neighbour
    with ``nearest``, any neighbour otherwise) and was INTERIOR. Returns the number of
    new SURFACE particles. The neighbour relation is symmetric, so "the neighbours of
    a molten particle" are exactly the rows that see it, on any rank.
    """
    new = 0
    for m in range(rows.shape[0]):
        i = rows[m]
        if label[i] == REMOVED or molten[i]:
            continue
        for k in range(ptr[i], end[i]):
            j = col[k]
            if not molten[j]:
                continue
            affected[i] = True
            if label[i] != INTERIOR:
                continue
            if nearest and (abs(ijk[i, 0] - ijk[j, 0]) > 1 or abs(ijk[i, 1] - ijk[j, 1]) > 1
                            or abs(ijk[i, 2] - ijk[j, 2]) > 1):
                continue
            label[i] = SURFACE
            new += 1
    return new
