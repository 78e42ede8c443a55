"""Removal at the melting point, with the label update of :mod:`psph.labels`.

After every step: particles with ``T >= T_m`` melt and are deleted; their neighbours
become surface particles (seed section 3.2). Under MPI every rank marks its ghosts
molten too, from their current fields and labels (the same test on the same values as
their owners), so a particle next to a molten particle on another rank becomes surface
in the same step, and every rank rebuilds the rows that saw a molten particle; the new
labels then go through the halo (the step exchanges them: ``writes`` and ``halo``).
Each removed particle carries its energy ``rho c_p V (T - T_0)`` out of the stored
energy into the ledger's "removed" account; the time it went is kept
(``removed_time``, an output field).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from psph import checks, labels
from psph.csr import concatenated_ranges
from psph.effects.base import Update, register
from psph.labels import REMOVED


@dataclass(frozen=True)
class RemovalParams:
    """``[effects.removal]``; the melting temperature is ``material.melting_temperature``."""

    candidates: str = "nearest"  # "nearest" (26 lattice neighbours) or "support" (2h)

    def __post_init__(self):
        checks.choice("effects.removal", "candidates", self.candidates, labels.CANDIDATE_RULES)


@register
class Removal(Update):
    name = "removal"
    Params = RemovalParams
    reads = ("temperature", "label")
    writes = ("label", "operator")
    halo = ("temperature", "label")  # ghosts are marked molten from their own values

    def __init__(self, params: RemovalParams, context):
        super().__init__(params, context)
        ctx = context
        n, n_local = ctx.n_owned, ctx.particles.n_local
        self.molten = np.zeros(n_local, dtype=np.uint8)
        self.nearest = params.candidates == "nearest"
        self.removed_time = np.full(n, np.nan)
        self._ghost_rows = self._ghost_to_rows(ctx.operator, n, n_local)
        self._affected = np.zeros(n, dtype=np.bool_)
        self.alive = ctx.label != labels.REMOVED

    def state(self) -> dict:
        return {"removed_time": self.removed_time}

    def restore(self, state: dict) -> None:
        self.removed_time[:] = state["removed_time"]
        self.alive = self.context.label != labels.REMOVED  # the labels were restored first

    def output_fields(self) -> dict:
        return {"removed_time": self.removed_time}

    def _rows_to_check(self, gone, ghosts):
        """Owned rows that may see a molten particle: the neighbours of the owned molten
        ones ``gone`` (neighbour lists are symmetric), plus the owned rows that list one
        of the molten ``ghosts`` (numbered from 0 at the first ghost; from the set-up's
        ghost-to-row map, a superset of the current lists)."""
        op = self.context.operator
        rows = labels.neighbours_of(op.ptr, op.end, op.col, gone, self.context.n_owned)
        if ghosts.size == 0:
            return rows
        ptr, owners = self._ghost_rows
        slots, _ = concatenated_ranges(ptr[ghosts], ptr[ghosts + 1])
        return np.union1d(rows, owners[slots])

    @staticmethod
    def _ghost_to_rows(op, n_owned, n_local):
        """For each ghost, the owned rows whose neighbour list contains it (CSR)."""
        slots, owner = op.entries()
        cols = op.col[slots].astype(np.int64)
        is_ghost = cols >= n_owned
        g, o = cols[is_ghost] - n_owned, owner[is_ghost]
        order = np.argsort(g, kind="stable")
        ptr = np.zeros(n_local - n_owned + 1, dtype=np.int64)
        np.cumsum(np.bincount(g, minlength=n_local - n_owned), out=ptr[1:])
        return ptr, o[order]

    def local_figures(self, field) -> list:
        """Step 1 on this rank: mark the molten particles, owned and ghost (the ghosts'
        fields and labels are current, so every rank sees the same flags without an
        exchange); return the owned ones' count and energy, for the step's sum."""
        ctx = self.context
        material = ctx.material
        self.gone = _mark_molten(field, ctx.label, material.melting_temperature, ctx.n_owned,
                                 self.molten)
        gone = self.gone
        energy = float(np.dot(ctx.heat_capacity[gone],
                              field[gone] - material.initial_temperature))
        return [float(gone.size), energy]

    def after_step(self, field, t, totals) -> int:
        """Steps 2 to 4 at time ``t`` (end of the step), given the sums over ranks of
        :meth:`local_figures`; return the global number of particles removed."""
        count, energy = totals
        if count == 0:
            return 0
        ctx = self.context
        n = ctx.n_owned
        label = ctx.label
        molten = self.molten
        gone = self.gone
        ctx.ledger.removed += float(energy)
        op = ctx.operator
        ghosts = np.flatnonzero(molten[n:])
        check = self._rows_to_check(gone, ghosts)
        affected = self._affected  # all False between calls
        labels.mark_candidates(op.ptr, op.end, op.col, check, molten, label, ctx.ijk,
                               self.nearest, affected)
        hit = check[affected[check]]
        affected[hit] = False
        label[gone] = labels.REMOVED
        self.removed_time[gone] = t
        self.alive[gone] = False
        self.alive[n + ghosts] = False
        rows = np.union1d(hit, gone)
        ctx.changed[rows] = True  # for the sources' refresh
        ctx.rebuild_rows(rows, self.alive, cut=hit)
        return int(count)


@njit(cache=True)
def _mark_molten(field, label, melting, n_owned, molten):
    """``molten[i] = T_i >= T_m`` for the live particles (owned and ghost), 0 otherwise;
    returns the owned molten indices."""
    gone = np.empty(n_owned, dtype=np.int64)
    count = 0
    for i in range(field.shape[0]):
        m = field[i] >= melting and label[i] != REMOVED
        molten[i] = m
        if m and i < n_owned:
            gone[count] = i
            count += 1
    return gone[:count]

